"""``export_c``: write the C module of a built augmentation, its test vectors, the replay program
``check_<name>.c``, the integrator's README and the PX4 / ArduPilot templates."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adaptflight import __version__
from adaptflight.codegen.blocks import ExportError
from adaptflight.codegen.c_module import (
    Augmentation,
    augmentation_of,
    c_literal,
    c_number,
    render,
)
from adaptflight.codegen.templates import ardupilot_backend, px4_module, readme

__all__ = [
    "ExportResult",
    "check_name",
    "export_c",
    "float_check_tolerance",
    "python_replay",
    "replay_inputs",
]

_NAME = re.compile(r"[a-z_][a-z0-9_]{0,39}")
#: C keywords and the standard headers' names a module prefix would collide with (its header
#: and functions are named after it: ``{name}.h``, ``{name}_step``).
_RESERVED_NAMES = frozenset(
    """auto break case char const continue default do double else enum
extern float for goto if inline int long register restrict return short signed sizeof static
struct switch typedef union unsigned void volatile while assert complex ctype errno fenv float
inttypes iso646 limits locale math setjmp signal stdalign stdarg stdatomic stdbool stddef
stdint stdio stdlib stdnoreturn string tgmath threads time uchar wchar wctype""".split()
)
#: The Python extras that make up each block's estimate vector, in the C module's order.
ESTIMATE_KEYS = {
    "AugmentedMRAC": ("theta", "lambda"),
    "AugmentedMRACActuator": ("theta", "xi"),
    "AugmentedL1": ("omega", "lambda", "theta", "sigma"),
    "AugmentedL1PiecewiseConstant": ("zeta",),
    "DirectMRAC": ("theta", "k_r"),
    "L1PiecewiseConstant": ("sigma",),
}
#: The assurance's per-tick outputs the replay checks (``ra_gain`` to the tolerance, the rest
#: exactly).
RA_SIGNALS = ("gain", "mode", "event", "reason")
#: Tolerances of the replay check: |c - python| <= tol (1 + |python|), per value.
REPLAY_TOL = {"double": 1e-9, "float": 2e-3}


@dataclass
class ExportResult:
    """What :func:`export_c` wrote."""

    files: list[Path]
    name: str
    digest: str
    augmentation: Augmentation
    real: str


def _signals(aug: Augmentation, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic replay inputs: sums of sines per channel (u_b) and per state (x), with a
    step of the baseline command half-way so the laws and projections are exercised."""
    t = np.arange(n) * aug.ts
    span = n * aug.ts
    w = 2 * np.pi / span
    n_in = aug.n_r if aug.standalone else aug.n_ub
    ub = np.stack([0.2 * np.sin((3 + j) * w * t + j) + 0.05 * (t > span / 2)
                   for j in range(n_in)], 1)  # fmt: skip
    x = np.stack([0.3 * np.sin((5 + 2 * j) * w * t + 0.5 * j) + 0.1 * np.cos(11 * w * t)
                  for j in range(aug.n_x)], 1)  # fmt: skip
    # inside the design's envelope (half of it at most): the vectors test the laws, not the guard
    for sig, which in ((ub, "u_b"), (x, "x")):
        limit = 0.5 * aug.guard.bound(which, sig.shape[1])
        peak = np.max(np.abs(sig), axis=0)
        sig *= np.minimum(1.0, limit / np.maximum(peak, 1e-300))
    held = _stale_window(aug, n)
    if held is not None:  # a measurement that stops updating: the assurance trips, re-engages
        x[held] = x[held.start - 1]
    return ub, x


def _stale_window(aug: Augmentation, n: int) -> slice | None:
    """The ticks over which the replay holds ``x`` (the assurance's stale monitor must trip
    and, after its dwell, re-engage within the vectors), or None."""
    if aug.assurance is None or aug.assurance.ticks["stale"] is None:
        return None
    start = max(2, n // 8)
    return slice(start, min(n, start + aug.assurance.ticks["stale"] + 4))


def replay_length(aug: Augmentation, n_vectors: int) -> int:
    """Ticks of the test vectors: ``n_vectors``, longer for a module with runtime assurance
    so that the replay sees the trip, the ramp out, the dwell and the ramp in (at most
    100000)."""
    if aug.assurance is None or aug.assurance.ticks["stale"] is None:
        return n_vectors
    tk = aug.assurance.ticks
    cycle = tk["stale"] + 4 + 2 * tk["ramp"] + tk["reengage"] + 8
    return int(min(100_000, max(n_vectors, (max(2, n_vectors // 8) + cycle) * 8 // 7 + 1)))


class _Replay:
    """A 'baseline' that returns a recorded command (replays u_b by tick)."""

    def __init__(self, ub: np.ndarray, ts: float):
        self.ub, self.ts, self.n_outputs = ub, ts, ub.shape[1]

    def init(self, n_runs):
        return {}

    def step(self, state, t, r, y):
        k = int(round(t / self.ts))
        return state, self.ub[k][None, :].copy(), {}


def python_replay(aug: Augmentation, ub: np.ndarray, x: np.ndarray, engage: np.ndarray) -> dict:
    """The Python controller driven by recorded inputs: ``u``, ``u_a`` and the estimates per tick
    (the reference the C module is checked against)."""
    from adaptflight.controllers import Augmented

    src = aug.source
    if aug.standalone:  # r and x in, u out: the controller's own step
        st = src.init(1)
        out = {"u": [], "estimates": []}
        for k in range(ub.shape[0]):
            st, u, ex = src.step(st, k * aug.ts, ub[k][None, :], x[k][None, :])
            out["u"].append(u[0])
            out["estimates"].append(_estimates(aug, ex))
        return {k: np.asarray(v) for k, v in out.items()}
    adaptive = src.adaptive if isinstance(src, Augmented) else src
    input_model = src.input_model if isinstance(src, Augmented) else None
    n = ub.shape[0]
    on = np.flatnonzero(engage)
    window = (0.0, (on[-1] + 1) * aug.ts) if on.size else (0.0, 1e-9)
    rep = Augmented(
        baseline=_Replay(ub, aug.ts),
        adaptive=adaptive,
        input_model=input_model,
        channels=aug.channels,
        engage=window,
        guard=src.guard if isinstance(src, Augmented) else None,
        assurance=aug.assurance,
    )
    st = rep.init(1)
    out = {"u": [], "u_a": [], "estimates": []}
    if aug.assurance is not None:
        out["ra"] = []
    for k in range(n):
        st, u, ex = rep.step(st, k * aug.ts, None, x[k][None, :])
        out["u"].append(u[0])
        out["u_a"].append(ex["u_a"][0])
        out["estimates"].append(_estimates(aug, ex))
        if "ra" in out:
            out["ra"].append([float(ex[f"ra_{j}"][0, 0]) for j in RA_SIGNALS])
    return {k: np.asarray(v) for k, v in out.items()}


def _estimates(aug: Augmentation, ex: dict) -> np.ndarray:
    """The C module's estimate vector from the Python extras (same order per block)."""
    keys = ESTIMATE_KEYS[aug.blocks[0].kind]
    if len(aug.blocks) == 1:
        return np.concatenate([np.ravel(ex[k][0]) for k in keys])
    # AxisWise: extras are stacked by column in axis order; the C vector is axis-major
    per = [np.asarray(ex[k][0]).reshape(len(aug.blocks), -1) for k in keys]
    return np.concatenate([np.concatenate([p[i] for p in per]) for i in range(len(aug.blocks))])


def _c_rows(name: str, a: np.ndarray, ctype: str, macro: str, real: str) -> str:
    """A 2-D table of exact constants (``macro`` gives each its type, see ``_lit``)."""
    rows = []
    for r in np.atleast_2d(a):
        vals = ", ".join(c_literal(v, real, macro) for v in r)
        rows.append("{" + vals + "}")
    return (
        f"static const {ctype} {name}[{a.shape[0]}][{np.atleast_2d(a).shape[1]}] = {{\n  "
        + (",\n  ".join(rows))
        + "\n};\n"
    )


def replay_inputs(aug: Augmentation, n: int):
    """``(u_b, x, engage, reference)`` of the test vectors: the recorded inputs and the Python
    controller's outputs on them (engaged for the first three quarters)."""
    ub, x = _signals(aug, n)
    engage = (np.arange(n) < (3 * n) // 4).astype(int)
    ref = python_replay(aug, ub, x, engage)
    for k, v in ref.items():
        if not np.all(np.isfinite(v)):
            raise ExportError(f"the Python controller gave non-finite {k} on the replay inputs")
    return ub, x, engage, ref


def float_check_tolerance(accuracy) -> float:
    """The float check program's tolerance from a measured accuracy: 10 x the replay deviation,
    at least 1e-6 and at most the default :data:`REPLAY_TOL` (also used when nothing was
    measured): a float build further off than that fails its check, on purpose."""
    if accuracy is None:
        return REPLAY_TOL["float"]
    return min(max(10.0 * accuracy.replay, 1e-6), REPLAY_TOL["float"])


def _tolerance(real: str, accuracy) -> tuple[float, str]:
    if real == "double":
        return REPLAY_TOL["double"], "the double rule"
    if accuracy is None:
        return REPLAY_TOL["float"], "not measured at export: no C compiler"
    return float_check_tolerance(accuracy), f"10 x the measured {accuracy.replay:.2g}, capped"


def _vectors_header(aug: Augmentation, name: str, n: int, real: str) -> tuple[str, int]:
    ub, x, engage, ref = replay_inputs(aug, n)
    U = name.upper()
    VR, VD = f"{U}_VR", f"{U}_VD"
    exp = lambda key, a: _c_rows(f"{U}_VEC_{key}", a, "double", VD, "double")  # noqa: E731
    ua_rows = "" if aug.standalone else exp("UA", ref["u_a"])
    if "ra" in ref:
        ua_rows += exp("RA", ref["ra"])
    vr = "(x##f)" if real == "float" else "((double)(x##L))"
    text = f"""/* Test vectors of {name}: the Python controller (adaptflight {__version__}) driven by
 * recorded inputs; the expected values are double, every constant exact. Generated file. */
#ifndef {U}_VECTORS_H
#define {U}_VECTORS_H

#define {VR}(x) {vr}
#define {VD}(x) ((double)(x##L))

#define {U}_N_VEC {n}
static const {name}_real {U}_VEC_DT = {c_literal(aug.ts, real, VR)};
static const int {U}_VEC_ENGAGE[{n}] = {{{", ".join(str(int(v)) for v in engage)}}};
{_c_rows(f"{U}_VEC_UB", ub, f"{name}_real", VR, real)}{_c_rows(f"{U}_VEC_X", x, f"{name}_real", VR, real)}\
{exp("U", ref["u"])}{ua_rows}{exp("EST", ref["estimates"])}
#undef {VR}
#undef {VD}
#endif
"""
    return text, n


def _check_program(aug: Augmentation, name: str, real: str, tol: float, tol_origin: str) -> str:
    U = name.upper()
    if aug.standalone:
        loop_in = (
            f"    for (i = 0; i < {U}_N_R; ++i) in.r[i] = {U}_VEC_UB[k][i];\n"
            f"    for (i = 0; i < {U}_N_X; ++i) in.x[i] = {U}_VEC_X[k][i];\n"
            f"    (void){U}_VEC_ENGAGE;"
        )
        loop_out = f'    for (i = 0; i < {U}_N_U; ++i) {name}_cmp("u", k, i, (double)out.u[i], {U}_VEC_U[k][i]);'
    else:
        loop_in = (
            f"    for (i = 0; i < {U}_N_UB; ++i) in.u_b[i] = {U}_VEC_UB[k][i];\n"
            f"    for (i = 0; i < {U}_N_X; ++i) in.x[i] = {U}_VEC_X[k][i];\n"
            f"    in.engage = {U}_VEC_ENGAGE[k];"
        )
        loop_out = (
            f'    for (i = 0; i < {U}_N_UB; ++i) {name}_cmp("u", k, i, (double)out.u[i], {U}_VEC_U[k][i]);\n'
            f'    for (i = 0; i < {U}_N_UA; ++i) {name}_cmp("u_a", k, i, (double)out.u_a[i], {U}_VEC_UA[k][i]);'
        )
        if aug.assurance is not None:  # every transition on its tick, the gain to the tolerance
            loop_out += (
                f'\n    {name}_cmp("ra_gain", k, 0, (double)out.ra_gain, {U}_VEC_RA[k][0]);\n'
                f"    {name}_cmp_state(k, out.ra_mode, {U}_VEC_RA[k][1]);\n"
                f"    {name}_cmp_state(k, out.ra_event, {U}_VEC_RA[k][2]);\n"
                f"    {name}_cmp_state(k, out.ra_reason, {U}_VEC_RA[k][3]);"
            )
    return f"""/* check_{name}: replays the test vectors recorded from the Python controller and exits
 * non-zero on a mismatch. Build: cc -std=c99 -O2 check_{name}.c {name}.c -lm
 * Tolerance per value: |c - python| <= tol (1 + |python|), tol {tol:.3g} ({real}: {tol_origin}).
 * Generated file. */
#include <math.h>
#include <stdio.h>

#include "{name}.h"
#include "{name}_vectors.h"

#define {U}_TOL ((double)({c_number(tol, "double")}L))
/* a unity build with several check programs renames their main: -D{U}_CHECK_MAIN=... */
#ifndef {U}_CHECK_MAIN
#define {U}_CHECK_MAIN main
#endif

static double {name}_worst = 0;
static long {name}_bad = 0;

static void {name}_cmp(const char *what, int k, int i, double c, double py)
{{
  double d = fabs(c - py) / ((double)1 + fabs(py));
  if (d > {name}_worst) {name}_worst = d;
  if (!(d <= {U}_TOL)) {{
    if ({name}_bad < 10)
      printf("mismatch %s[%d][%d]: c %.17g python %.17g\\n", what, k, i, c, py);
    ++{name}_bad;
  }}
}}

{_same_helper(name) if aug.assurance is not None else ""}
int {U}_CHECK_MAIN(void)
{{
  {name}_state s;
  {name}_inputs in;
  {name}_outputs out;
  int k, i;
  {name}_init(&s);
  for (k = 0; k < {U}_N_VEC; ++k) {{
{loop_in}
    in.dt = {U}_VEC_DT;
    if ({name}_step(&s, &in, &out) != 0) {{
      printf("{name}: fault %d at tick %d\\n", out.fault, k);
      return 1;
    }}
{loop_out}
    for (i = 0; i < {U}_N_EST; ++i)
      {name}_cmp("estimates", k, i, (double)out.estimates[i], {U}_VEC_EST[k][i]);
  }}
  printf("{name}: %d ticks, worst relative deviation %.3g (tolerance %.3g): %s\\n",
         {U}_N_VEC, {name}_worst, {U}_TOL, {name}_bad ? "MISMATCH" : "ok");
  return {name}_bad ? 1 : 0;
}}
"""


def _same_helper(name: str) -> str:
    return f"""
static void {name}_cmp_state(int k, int c, double py)
{{
  if ((double)c < py || (double)c > py) {{
    if ({name}_bad < 10) printf("mismatch assurance state at tick %d: c %d python %g\\n", k, c, py);
    ++{name}_bad;
  }}
}}
"""


def check_name(name) -> str:
    """``name`` if it can prefix a module (header ``{name}.h``, functions ``{name}_step``...),
    else ExportError with the rule."""
    if (
        not (isinstance(name, str) and _NAME.fullmatch(name))
        or name.strip("_") == ""
        or (name in _RESERVED_NAMES or name.startswith("__"))
    ):
        raise ExportError(
            f"name: {name!r} must be a C identifier in lower case ([a-z_][a-z0-9_]*, <= 40), not "
            "only underscores, not starting with '__' (reserved to the compiler) and not a C "
            "keyword or a standard header's name"
        )
    return name


def export_c(
    controller,
    out_dir: str | Path,
    *,
    name: str = "adaptflight_aug",
    real: str = "double",
    n_vectors: int = 400,
    templates: bool = True,
    accuracy=None,
    signals: dict | None = None,
) -> ExportResult:
    """Write the C module of ``controller``'s augmentation into ``out_dir``.

    Parameters
    ----------
    controller : Augmented, AxisWise or an adaptive part
        A built controller (not a scenario); an ``Augmented``'s baseline is not exported.
    out_dir : path
        Created if missing.
    name : str
        C identifier prefix of everything generated (lower case, ``[a-z_][a-z0-9_]*``).
    real : {"double", "float"}
        Default build of the module (the other is one ``-D`` away).
    n_vectors : int
        Ticks of recorded test vectors.
    templates : bool
        Also write ``px4/`` and ``ardupilot/`` integration templates.
    accuracy : FloatAccuracy, optional
        The float build's measured accuracy (:func:`~adaptflight.codegen.from_case.
        float_accuracy`): written into the README, and the float check program's tolerance.
    signals : dict, optional
        What ``u_b``/``r`` and ``x`` are, in their order and units (a scenario kind's
        ``export_signals()``), for the README; ``normalised`` (the design is on the autopilot's
        normalised loop: the templates' scales default to 1, else to 0, refusing to start until
        set) and ``templates`` (False: no autopilot templates, e.g. the DC-8).

    Returns
    -------
    ExportResult
    """
    check_name(name)
    if real not in ("double", "float"):
        raise ExportError(f"real: {real!r} must be 'double' or 'float'")
    if not (isinstance(n_vectors, int) and 1 <= n_vectors <= 100_000):
        raise ExportError(f"n_vectors: {n_vectors!r} must be an integer in [1, 100000]")
    aug = augmentation_of(controller)
    header, source = render(aug, name, real)
    vectors, _ = _vectors_header(aug, name, replay_length(aug, n_vectors), real)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {
        f"{name}.h": header,
        f"{name}.c": source,
        f"{name}_vectors.h": vectors,
        f"check_{name}.c": _check_program(aug, name, real, *_tolerance(real, accuracy)),
        "README.md": readme(aug, name, real, accuracy, signals),
    }
    if templates and not aug.standalone:  # the templates augment an autopilot's controller
        sig = signals or {}
        if sig.get("templates", True):  # a multirotor's rate loop (not the DC-8's)
            scale = 1.0 if sig.get("normalised") else 0.0  # 0: the integrator must set it
            files.update(px4_module(aug, name, scale))
            files.update(ardupilot_backend(aug, name, scale))
    written = []
    for rel, text in files.items():
        p = out / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
        written.append(p)
    return ExportResult(written, name, aug.digest(), aug, real)
