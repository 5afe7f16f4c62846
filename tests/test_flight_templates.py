"""The PX4 module and the ArduPilot backend written beside an export compile against the
autopilots' APIs under their own C++ flags.

The APIs are stub headers written from the real signatures (``tests/autopilot_stubs``, each
file citing the header and version it stands for); the flags are PX4's and ArduPilot's C++ sets
of ``codegen.flags`` (their build files, cited there). The content checks are the review points
of the flight-code issue: PX4 -- ``DEPENDS px4_work_queue``, parameters in ``module.yaml``, the
design rate checked against ``IMU_GYRO_RATEMAX``, the baseline matched on ``timestamp_sample``,
faults sent as events, the VTOL topic, a reset when disarmed; ArduPilot -- the measured ``dt``,
the reset on the ground, the feed-forward in ``u_b``, ``var_info`` and the registration steps.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from compilers import REQUIRE, need

from adaptflight.codegen.flags import FLAG_SETS, PX4_VISIBILITY_H

STUBS = Path(__file__).resolve().parent / "autopilot_stubs"
pytestmark = pytest.mark.skipif(
    shutil.which("g++") is None and not REQUIRE, reason="no C++ compiler (CI installs g++)"
)


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """A 3-axis design on PX4's normalised loop (float), a single-axis one in N m (double) and
    ArduPilot's 3-axis design with its runtime assurance (double), exported through the case
    path (their signals, scales, envelopes and calibrated monitors)."""
    from adaptflight.codegen.from_case import export_case
    from adaptflight.scenarios.cases import get_case

    root = tmp_path_factory.mktemp("tpl")
    out = {}
    for cid, real in (("px4-motorloss-l1", "float"), ("pitch-load-l1pwc", "double"),
                      ("ardupilot-stuckgyro-l1-assured", "double")):  # fmt: skip
        name = cid.replace("-", "_")
        res, _ = export_case(get_case(cid), root / name, name=name, real=real,
                             measure_float=False)  # fmt: skip
        out[cid] = res
    return out


def _files(res, sub):
    return {p.name: p for p in res.files if sub in p.parts}


def _px4_params(module_yaml: str) -> str:
    names = re.findall(r"^      (AFA_\w+):", module_yaml, re.M)
    body = ",\n\t".join(names)
    return f"#pragma once\nnamespace px4\n{{\nenum class params : int {{\n\t{body}\n}};\n}}\n"


def _compile_cxx(comp, flagset: str, cpp, obj, *extra) -> None:
    """Compile ``cpp`` to ``obj`` under the autopilot's C++ flags for ``comp`` (-Werror)."""
    flags = [*comp.target, *FLAG_SETS[flagset].for_compiler(comp.family), "-O2", *extra]
    r = subprocess.run([comp.cxx, *flags, "-c", str(cpp), "-o", str(obj)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr[:4000]


@pytest.mark.parametrize("compiler", ["gcc", "clang", "arm-cortex-m4f"])
@pytest.mark.parametrize(
    "cid", ["px4-motorloss-l1", "pitch-load-l1pwc", "ardupilot-stuckgyro-l1-assured"]
)
def test_px4_module_compiles(exports, cid, compiler, tmp_path):
    comp = need(compiler)
    res = exports[cid]
    f = _files(res, "px4")
    gen = tmp_path / "gen"
    gen.mkdir()
    (gen / "px4_params_generated.hpp").write_text(_px4_params(f["module.yaml"].read_text()))
    (gen / "visibility.h").write_text(PX4_VISIBILITY_H)
    cpp = next(p for n, p in f.items() if n.endswith(".cpp"))
    _compile_cxx(comp, "px4-c++", cpp, tmp_path / "m.o", "-include", str(gen / "visibility.h"),
                 f"-I{gen}", f"-I{STUBS / 'px4'}", f"-I{res.files[0].parent}",
                 '-DMODULE_NAME="af_aug"')  # fmt: skip


@pytest.mark.parametrize("compiler", ["gcc", "clang", "arm-cortex-m4f"])
@pytest.mark.parametrize(
    "cid", ["px4-motorloss-l1", "pitch-load-l1pwc", "ardupilot-stuckgyro-l1-assured"]
)
def test_ardupilot_backend_compiles(exports, cid, compiler, tmp_path):
    comp = need(compiler)
    res = exports[cid]
    f = _files(res, "ardupilot")
    cpp = next(p for n, p in f.items() if n.endswith(".cpp"))
    _compile_cxx(comp, "ardupilot-c++", cpp, tmp_path / "b.o", f"-I{STUBS / 'ardupilot'}",
                 f"-I{STUBS / 'ardupilot' / 'AC_CustomControl'}", f"-I{res.files[0].parent}",
                 f"-I{cpp.parent}")  # fmt: skip


def test_px4_template_review_points(exports):
    f = _files(exports["px4-motorloss-l1"], "px4")
    cmake, yaml = f["CMakeLists.txt"].read_text(), f["module.yaml"].read_text()
    cpp = next(p for n, p in f.items() if n.endswith(".cpp")).read_text()
    hpp = next(p for n, p in f.items() if n.endswith(".hpp")).read_text()
    assert re.search(r"DEPENDS\s+px4_work_queue", cmake)
    for p in ("AFA_EN", "AFA_ENGAGE", "AFA_VTOL", "AFA_SC_R", "AFA_SC_P", "AFA_SC_Y"):
        assert f"      {p}:" in yaml and f"px4::params::{p}" in hpp
    assert 'param_find("IMU_GYRO_RATEMAX")' in cpp and "DESIGN_RATE_HZ = 1000.0f" in cpp
    assert "rates.timestamp_sample == baseline.timestamp_sample" in cpp
    assert "events::send<int32_t>" in cpp and "vehicle_torque_setpoint_virtual_mc" in hpp
    assert "_reset(&_state)" in cpp and "armed.armed" in cpp
    # the normalised design's scales default to 1; a design in N m must be given them (0)
    assert "default: 1\n" in yaml
    yaml_nm = _files(exports["pitch-load-l1pwc"], "px4")["module.yaml"].read_text()
    assert "default: 0\n        min: 0.0" in yaml_nm


def test_ardupilot_template_review_points(exports):
    f = _files(exports["px4-motorloss-l1"], "ardupilot")
    cpp = next(p for n, p in f.items() if n.endswith(".cpp")).read_text()
    reg = f["REGISTER.md"].read_text()
    assert "AP_HAL::micros64()" in cpp and "in.dt = static_cast" in cpp
    assert "SpoolState::GROUND_IDLE" in cpp and "SpoolState::SHUT_DOWN" in cpp
    assert "get_roll_ff()" in cpp and "return u - ff;" in cpp
    assert 'AP_GROUPINFO("SCL_R"' in cpp and "AP_GROUPEND" in cpp
    assert "CUSTOMCONTROL_MAX_TYPES" in reg and "AP_SUBGROUPVARPTR" in reg
    assert "set_integrator(0.0)" in reg  # the frontend's integrator reset is named


def test_assurance_status_is_published(exports):
    # issue 32: the templates report every transition of the module's assurance with its mode
    # and reason (PX4: an event and a trip counter, the mode in `status`; ArduPilot: a GCS
    # text); the README states where the thresholds come from and the policy
    res = exports["ardupilot-stuckgyro-l1-assured"]
    px4 = next(p for n, p in _files(res, "px4").items() if n.endswith(".cpp")).read_text()
    ap = next(p for n, p in _files(res, "ardupilot").items() if n.endswith(".cpp")).read_text()
    assert "report_assurance(out);" in px4 and "report_assurance(out);" in ap
    assert 'events::ID("adaptflight_aug_assurance")' in px4 and "_trip_perf" in px4
    assert "assurance mode %d" in px4
    assert '"adaptflight: assurance event %d, mode %d, reason %d"' in ap
    readme = next(p for p in res.files if p.name == "README.md").read_text()
    assert "**Thresholds: 2 x the peaks of the scenario's calibration flights" in readme
    assert "stale) | 0.03 s (12 ticks)" in readme  # ASSURANCE_POLICY's stale time at 400 Hz
    header = next(p for p in res.files if p.name.endswith(".h")).read_text()
    assert "RA_EVENT_TRIP 1" in header and "ra_reason;" in header
    # a design without assurance has none of it
    plain = exports["px4-motorloss-l1"]
    assert (
        "report_assurance"
        not in next(p for n, p in _files(plain, "px4").items() if n.endswith(".cpp")).read_text()
    )


def test_measured_float_bound_is_written_and_met(tmp_path):
    # export_case measures the float build (test vectors and closed loop), writes the figures
    # into the README and 10 x the replay figure as the float check program's tolerance, which
    # the float build then meets
    from adaptflight.codegen.from_case import export_case
    from adaptflight.scenarios.cases import get_case

    res, acc = export_case(get_case("pitch-load-l1pwc"), tmp_path, name="p", real="float")
    assert acc is not None and 0 < acc.replay < 1e-4 and acc.closed_loop is not None
    readme = (tmp_path / "README.md").read_text()
    assert f"{acc.replay:.2g}" in readme and f"{acc.closed_loop:.2g}" in readme
    check = (tmp_path / "check_p.c").read_text()
    assert f"tol {max(10 * acc.replay, 1e-6):.3g} (float: 10 x the measured" in check
    exe = tmp_path / "c"
    subprocess.run([shutil.which("gcc") or "cc", "-std=c99", "-O2", str(tmp_path / "check_p.c"),
                    str(tmp_path / "p.c"), "-o", str(exe), "-lm"], check=True)  # fmt: skip
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0 and ": ok" in run.stdout, run.stdout
    # the envelope came from the case's own flight and is in the module and the README
    g = res.augmentation.guard
    assert np.all(np.isfinite(g.u_b_max)) and "case pitch-load-l1pwc's own flight" in g.origin
    assert g.origin in readme


def test_cli_export_refusals_write_nothing(tmp_path, monkeypatch):
    # --out "" is refused (it wrote into the working directory); a refused export creates no
    # directory; the name is checked before any work; a standalone design exports
    from typer.testing import CliRunner

    from adaptflight.cli import app

    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["export", "pitch-loss-l1pwc", "--out", ""])
    assert r.exit_code == 2 and "empty path" in r.output and not list(tmp_path.iterdir())
    for args in (
        ["pitch-loss-baseline"],
        ["rig-steady-l1"],
        ["pitch-loss-l1", "--name", "int"],
        ["pitch-loss-l1", "--name", "math"],
        ["pitch-loss-l1", "--name", "__x"],
    ):
        r = CliRunner().invoke(app, ["export", *args, "--out", str(tmp_path / "o")])
        assert r.exit_code == 2, r.output
        assert not (tmp_path / "o").exists()
    r = CliRunner().invoke(app, ["export", "law-drift-g40", "--out", str(tmp_path / "d")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "d" / "law_drift_g40.c").exists()
    assert not (tmp_path / "d" / "px4").exists()  # a standalone controller has no templates


@pytest.mark.parametrize(("period_us", "idle_from", "expect"), [
    (None, 150, "tracks"),      # at the design rate: u - ff of the module, then the ground reset
    ("half", 999, "rate"),      # the loop at another rate: fault 2 on every measured tick
])  # fmt: skip
def test_ardupilot_backend_runs_its_loop(tmp_path, period_us, idle_from, expect):
    # the backend's glue run on the host against the module called directly (harness.cpp):
    # u_b = get_roll() + get_roll_ff() (and pitch, yaw), update() returns u - ff, dt is
    # measured (a loop at half the design period is fault 2, the baseline passed through and
    # reported once), and on the ground the backend resets and passes the baseline
    from adaptflight.codegen.from_case import export_case
    from adaptflight.scenarios.cases import get_case

    comp = need("gcc")
    res, _ = export_case(get_case("ardupilot-motorloss-l1"), tmp_path / "e", name="apm",
                         real="float", measure_float=False)  # fmt: skip
    d = res.files[0].parent
    cls = "AC_CustomControl_Apm"
    ts_us = round(res.augmentation.ts * 1e6)
    period = ts_us if period_us is None else ts_us // 2
    (tmp_path / "prelude.h").write_text(
        f'#define BACKEND_HEADER "{cls}.h"\n#define BACKEND {cls}\n'
        f"#define DESIGN_DT {res.augmentation.ts!r}f\n"
        "#define MODULE_state apm_state\n#define MODULE_inputs apm_inputs\n"
        "#define MODULE_outputs apm_outputs\n#define MODULE_real apm_real\n"
        "#define MODULE_init apm_init\n#define MODULE_step apm_step\n"
        "#define IN_FILL in.u_b[1] = r + rf; in.u_b[2] = p + pf; in.u_b[3] = y + yf; "
        "in.x[0] = g_gyro.x; in.x[1] = g_gyro.y; in.x[2] = g_gyro.z;\n"
        "#define OUT_EXPR Vector3f(static_cast<float>(out.u[1]) - rf, "
        "static_cast<float>(out.u[2]) - pf, static_cast<float>(out.u[3]) - yf)\n"
    )
    inc = [f"-I{STUBS / 'ardupilot'}", f"-I{STUBS / 'ardupilot' / 'AC_CustomControl'}", f"-I{d}",
           f"-I{d / 'ardupilot'}"]  # fmt: skip
    objs = []
    for src, cc, lang in ((d / "apm.c", comp.c, ["-std=c99"]),
                          (d / "ardupilot" / f"{cls}.cpp", comp.cxx, ["-std=gnu++11"]),
                          (STUBS / "ardupilot" / "harness.cpp", comp.cxx,
                           ["-std=gnu++11", "-include", str(tmp_path / "prelude.h")])):  # fmt: skip
        o = tmp_path / (src.stem + ".o")
        r = subprocess.run([cc, *lang, "-O1", *inc, "-c", str(src), "-o", str(o)],
                           capture_output=True, text=True)  # fmt: skip
        assert r.returncode == 0, r.stderr[:3000]
        objs.append(str(o))
    exe = tmp_path / "h"
    subprocess.run([comp.cxx, *objs, "-o", str(exe), "-lm"], check=True)
    out = subprocess.run([str(exe), str(period), str(idle_from)], capture_output=True, text=True,
                         check=True).stdout.splitlines()  # fmt: skip
    rows = [list(map(float, line.split())) for line in out[:-1]]
    texts = int(out[-1].split()[1])
    for k, _fault, *v in rows:
        assert v[:3] == v[3:], (k, v)  # the backend's output is the module's u - ff, exactly
    faults = [int(r[1]) for r in rows]
    if expect == "tracks":
        assert set(faults) == {0} and texts == 0
        moved = [abs(r[2] - 0.02 * np.sin(0.05 * r[0])) for r in rows[20:150]]
        assert max(moved) > 1e-6  # u_a is really added while flying
    else:
        assert faults[0] == 0 and set(faults[1:]) == {2} and texts == 1
