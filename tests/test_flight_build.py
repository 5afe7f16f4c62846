"""The exported flight code builds under the autopilots' own flags and runs correctly there.

Every registered exportable design (``codegen.from_case.exportable_cases``; designs with the same
content hash are one design) is exported in double and in float, and all of them -- both
precisions and every design -- go into *one* translation unit (a unity build) with their check
programs. That unit is compiled with each flag set of ``codegen.flags`` (strict C99, PX4's C
flags, ArduPilot's C flags with ``-fsingle-precision-constant``) by gcc and clang and run: each
check program replays its design's Python test vectors, within 1e-9 in double (the export's
rule) and within its measured float tolerance. ``arm-none-eabi-gcc`` compiles it for the
Cortex-M4F and M7. Sources of the flags: the docstring of ``adaptflight.codegen.flags``.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from compilers import REQUIRE, need

from adaptflight.codegen import export_c
from adaptflight.codegen.flags import FLAG_SETS, PX4_VISIBILITY_H

pytestmark = pytest.mark.skipif(
    shutil.which("gcc") is None and not REQUIRE, reason="no C compiler (CI installs gcc)"
)


@pytest.fixture(scope="module")
def designs(tmp_path_factory):
    """``[(name, dir)]``: each distinct exportable design, double and float (suffix ``_f``),
    with a finite input envelope so the guard's envelope test is compiled and run too."""
    import dataclasses

    from adaptflight.codegen.c_module import augmentation_of as unit_of
    from adaptflight.codegen.from_case import exportable_cases
    from adaptflight.controllers import InputGuard, augmentation_of
    from adaptflight.scenarios.cases import case_controller, get_case

    root = tmp_path_factory.mktemp("designs")
    seen, out = set(), []
    for cid in exportable_cases():
        flown = case_controller(get_case(cid))
        aug = augmentation_of(flown)
        ctrl = flown if aug is None else dataclasses.replace(
            aug, guard=InputGuard(u_b_max=1e6, x_max=1e6, reset_after=5, origin="test")
        )  # fmt: skip
        digest = unit_of(ctrl).digest()
        if digest in seen:
            continue
        seen.add(digest)
        name = re.sub(r"[^a-z0-9_]", "_", cid)
        for real, suffix in (("double", ""), ("float", "_f")):
            res = export_c(ctrl, root / (name + suffix), name=name + suffix, real=real)
            out.append((res.name, res.files[0].parent))
    (root / "visibility.h").write_text(PX4_VISIBILITY_H)
    return root, out


def _unity(root, designs, with_checks: bool):
    lines, calls = [], []
    for name, d in designs:
        lines.append(f'#include "{d}/{name}.c"')
        if with_checks:
            lines += [f"int check_{name}(void);", f"#define {name.upper()}_CHECK_MAIN check_{name}",
                      f'#include "{d}/check_{name}.c"']  # fmt: skip
            calls.append(f"  bad += check_{name}();")
    if with_checks:
        lines += ["int main(void)", "{", "  int bad = 0;", *calls, "  return bad != 0;", "}"]
    else:
        lines.append("int adaptflight_unity_anchor(void);")
        lines.append("int adaptflight_unity_anchor(void) { return 0; }")
    path = root / ("unity_run.c" if with_checks else "unity_obj.c")
    path.write_text("\n".join(lines) + "\n")
    return path


def _flags(comp, fs, root):
    extra = ("-include", str(root / "visibility.h")) if fs.name.startswith("px4") else ()
    return [*comp.target, *fs.for_compiler(comp.family), "-O2", *extra]


def test_every_design_is_in_the_matrix(designs):
    # the matrix covers the registered exportable designs: at least the thesis pitch, DC-8,
    # 3-axis, PX4, ArduPilot and standalone designs, each in both precisions
    _, ds = designs
    names = {n for n, _ in ds}
    for prefix in ("pitch_", "aircraft_", "quad_", "px4_", "ardupilot_", "law_drift_"):
        assert any(n.startswith(prefix) for n in names), prefix
    assert sum(n.endswith("_f") for n in names) * 2 == len(names)


HOST_RUNS = [(c, f) for c in ("gcc", "clang") for f in ("strict-c99", "px4-c", "ardupilot-c")]


@pytest.mark.parametrize(("compiler", "flagset"), HOST_RUNS)
def test_unity_build_runs_every_check(designs, compiler, flagset, tmp_path):
    # all designs, both precisions, one translation unit, the autopilot's flags: compiles with
    # -Werror and every check program passes (double within 1e-9 even under ArduPilot's
    # -fsingle-precision-constant: every constant of the module and its vectors is exact)
    comp = need(compiler)
    root, ds = designs
    src = _unity(root, ds, with_checks=True)
    exe = tmp_path / "unity"
    cmd = [comp.c, *_flags(comp, FLAG_SETS[flagset], root), str(src), "-o", str(exe), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[:4000]
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-4000:]
    oks = re.findall(r"^(\w+): \d+ ticks, .*: ok$", run.stdout, re.M)
    assert sorted(oks) == sorted(n for n, _ in ds)


ARM = [(c, f) for c in ("arm-cortex-m4f", "arm-cortex-m7") for f in
       ("strict-c99", "px4-c", "ardupilot-c")]  # fmt: skip


@pytest.mark.parametrize(("compiler", "flagset"), ARM)
def test_arm_builds(designs, compiler, flagset, tmp_path):
    # the flight controllers' compiler: every module, both precisions, one unit, -Werror
    comp = need(compiler)
    root, ds = designs
    src = _unity(root, ds, with_checks=False)
    cmd = [comp.c, *_flags(comp, FLAG_SETS[flagset], root), "-c", str(src), "-o",
           str(tmp_path / "u.o")]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[:4000]


@pytest.mark.parametrize("compiler", ["gcc", "clang", "arm-cortex-m4f"])
@pytest.mark.parametrize("flagset", ["px4-c++", "ardupilot-c++"])
def test_headers_compile_as_cxx(designs, compiler, flagset, tmp_path):
    # the headers are what the C++ templates include: every one, under the C++ flags
    comp = need(compiler)
    root, ds = designs
    src = tmp_path / "h.cpp"
    src.write_text(
        "".join(f'#include "{d}/{n}.h"\n' for n, d in ds) + "int f();\nint f() { return 0; }\n"
    )
    cmd = [comp.cxx, *_flags(comp, FLAG_SETS[flagset], root), "-c", str(src), "-o",
           str(tmp_path / "h.o")]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[:4000]


def test_mixed_precision_and_two_designs_under_sanitizers(designs, tmp_path):
    # float and double modules of several designs in one program, each in its own translation
    # unit, and the same in one unit: AddressSanitizer and UBSan report nothing (the issue's
    # stack-buffer-overflow came from a header read in the other precision)
    comp = need("gcc")
    root, ds = designs
    pick = [d for d in ds if d[0].startswith(("pitch_load_l1pwc", "quad_gust_l1"))]
    assert len(pick) == 4
    main = tmp_path / "main.c"
    main.write_text("".join(f"int check_{n}(void);\n" for n, _ in pick) + "int main(void)\n{\n"
                    "  int bad = 0;\n" + "".join(f"  bad += check_{n}();\n" for n, _ in pick)
                    + "  return bad != 0;\n}\n")  # fmt: skip
    san = ["-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
    srcs = []
    for n, d in pick:
        srcs += [str(d / f"{n}.c"), f"-D{n.upper()}_CHECK_MAIN=check_{n}", str(d / f"check_{n}.c")]
    # separate translation units: -D applies to all, harmlessly (each macro is one module's)
    defs = [s for s in srcs if s.startswith("-D")]
    files = [s for s in srcs if not s.startswith("-D")]
    exe = tmp_path / "sep"
    r = subprocess.run([comp.c, "-std=c99", *san, *defs, *files, str(main), "-o", str(exe), "-lm"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr[:3000]
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]
    src = _unity(tmp_path, pick, with_checks=True)
    exe2 = tmp_path / "one"
    r = subprocess.run([comp.c, "-std=c99", *san, str(src), "-o", str(exe2), "-lm"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr[:3000]
    run = subprocess.run([str(exe2)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]


def test_single_precision_constant_would_break_a_decimal_constant(designs, tmp_path):
    # the negative control of the unity test above: the same double module with one of its
    # constants written as plain decimal (as before) fails its check under gcc's
    # -fsingle-precision-constant -- the flag does shorten what is not written exactly
    comp = need("gcc")
    root, ds = designs
    name, d = next(x for x in ds if x[0] == "pitch_load_l1pwc")
    work = tmp_path / "m"
    shutil.copytree(d, work)
    src = (work / f"{name}.c").read_text()
    m = re.search(r"/\* a \*/ \{R_\((0x[0-9a-fp.+-]+)\)\}", src)
    assert m, "the filter pole's constant"
    value = float.fromhex(m.group(1))
    assert float(np.float32(value)) != value  # not representable in float: the flag matters
    (work / f"{name}.c").write_text(src.replace(m.group(0), f"/* a */ {{{value!r}}}"))
    exe = tmp_path / "c"
    r = subprocess.run([comp.c, "-std=c99", "-O2", "-fsingle-precision-constant",
                        str(work / f"check_{name}.c"), str(work / f"{name}.c"), "-o", str(exe),
                        "-lm"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 1 and "MISMATCH" in run.stdout


_FAST_MATH_DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "NAME.h"
/* each case: u_b, x, dt, expected fault; the state must be unchanged by a fault */
int main(void)
{
  static const double cases[][4] = {
    {0.1, 0.2, 0.01, 0}, {0.1, NAN, 0.01, 1}, {INFINITY, 0.2, 0.01, 1},
    {0.1, 0.2, INFINITY, 1}, {0.1, 0.2, NAN, 1}, {0.1, 2e6, 0.01, 8}, {0.1, 0.2, 0.02, 2}};
  NAME_state s, before;
  NAME_inputs in;
  NAME_outputs out;
  unsigned k;
  int bad = 0;
  NAME_init(&s);
  for (k = 0; k < sizeof(cases) / sizeof(cases[0]); ++k) {
    memset(&in, 0, sizeof(in));
    in.u_b[0] = (NAME_real)cases[k][0];
    in.x[0] = (NAME_real)cases[k][1];
    in.dt = (NAME_real)cases[k][2];
    in.engage = 1;
    before = s;
    NAME_step(&s, &in, &out);
    if (out.fault != (int)cases[k][3]) { printf("case %u: fault %d\n", k, out.fault); bad = 1; }
    if (out.fault && (memcmp(&s, &before, sizeof(s)) != 0 || out.u_a[0] != 0)) {
      printf("case %u: state or u_a changed\n", k); bad = 1;
    }
  }
  printf(bad ? "FAIL\n" : "ok\n");
  return bad;
}
"""


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("flags", [("-ffast-math",), ("-ffinite-math-only",),
                                   ("-Ofast",)])  # fmt: skip
def test_fast_math_keeps_the_guard(designs, compiler, flags, tmp_path):
    # -ffast-math / -ffinite-math-only let the compiler assume no NaN or inf: the guard's
    # exponent-bit test survives them (issue: a NaN x returned fault 0 and poisoned the state).
    # A program of its own: a fast-math library loaded here would set flush-to-zero for the
    # whole test process
    comp = need(compiler)
    root, ds = designs
    for name in ("pitch_load_l1", "pitch_load_l1_f"):
        d = dict(ds)[name]
        drv = tmp_path / f"drv_{name}.c"
        drv.write_text(_FAST_MATH_DRIVER.replace("NAME", name))
        exe = tmp_path / f"drv_{name}"
        r = subprocess.run([comp.c, "-std=c99", "-O2", *flags, f"-I{d}", str(drv),
                            str(d / f"{name}.c"), "-o", str(exe), "-lm"],
                           capture_output=True, text=True)  # fmt: skip
        assert r.returncode == 0, r.stderr
        run = subprocess.run([str(exe)], capture_output=True, text=True)
        assert run.returncode == 0 and run.stdout.strip().endswith("ok"), (name, run.stdout)


def test_every_flag_set_is_documented():
    # docs/flight-code.md lists the flag sets the tests build with, by name
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "flight-code.md").read_text()
    missing = [name for name in FLAG_SETS if f"`{name}`" not in doc]
    assert missing == []
