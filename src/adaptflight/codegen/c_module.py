"""C99 module of a built augmentation: ``<name>.h`` / ``<name>.c``.

The exported unit is everything of an :class:`~adaptflight.controllers.Augmented` except its
baseline: the channel selection, the software actuator model (:class:`ActuatorModel`), the
adaptive part(s) (one block, or one per axis for :class:`AxisWise`) and the engage switch. Its
inputs are what the Python controller's augmentation sees (the baseline's command ``u_b``, the
state ``x`` the adaptive part uses, the time step and the engage flag); its outputs the command
``u = u_b + u_a`` (engaged channels), ``u_a`` and the diagnostics.

Embedded rules: no heap, no recursion, no global mutable state (all of it is in the state struct,
so several instances may run), only ``sqrt`` and ``fabs``/``fmin``/``fmax`` from libm. The input
guard of :mod:`~adaptflight.controllers.augment.input_guard` (non-finite or out-of-envelope input,
non-finite state, reset after ``reset_after`` state faults in a row) is the Python controller's.

Each module is self-contained: its real type is fixed by its own header (float and double modules
link into one program, and into one translation unit), every file-scope name and macro carries its
prefix or is ``#undef``-ed at the end of the ``.c`` (unity builds), its literals are exact
hexadecimal constants that ``-fsingle-precision-constant`` cannot shorten, and its non-finite test
reads the exponent bits, so ``-ffast-math`` / ``-ffinite-math-only`` cannot remove it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from adaptflight import __version__
from adaptflight.codegen.assurance_c import (
    assurance_code,
    assurance_macros,
    assurance_params,
    assurance_state,
    estimate_mask,
)
from adaptflight.codegen.blocks import Block, ExportError, Field, block_of
from adaptflight.controllers.augment.assurance import Assurance
from adaptflight.controllers.augment.input_guard import (
    FAULT_ENVELOPE,
    FAULT_INPUT,
    FAULT_RATE,
    FAULT_RESET,
    FAULT_STATE,
    InputGuard,
)

__all__ = ["Augmentation", "augmentation_of", "c_literal", "c_number", "render"]

#: The guard of a design exported without one: finiteness only, recovery after 10 state faults.
NO_ENVELOPE = InputGuard(reset_after=10, origin="none given: only finiteness is checked")


@dataclass
class Augmentation:
    """The exportable unit: blocks in channel order, the actuator model, the channel map."""

    blocks: list[Block]
    actuator: object | None
    channels: tuple[int, ...]
    n_ub: int
    ts: float
    source: object
    guard: InputGuard = NO_ENVELOPE
    assurance: Assurance | None = None
    est_mask: np.ndarray | None = None  # estimates whose rate the assurance watches

    @property
    def n_ua(self) -> int:
        return sum(b.n_out for b in self.blocks)

    @property
    def standalone(self) -> bool:
        """A controller of its own (DirectMRAC, L1PiecewiseConstant): inputs r and x, output u."""
        return self.blocks[0].standalone

    @property
    def n_r(self) -> int:
        return sum(b.n_r for b in self.blocks)

    @property
    def n_x(self) -> int:
        return sum(b.n_x for b in self.blocks)

    @property
    def n_est(self) -> int:
        return sum(b.n_est for b in self.blocks)

    @property
    def est_names(self) -> list[str]:
        if len(self.blocks) == 1:
            return list(self.blocks[0].est_names)
        return [f"axis{i}.{n}" for i, b in enumerate(self.blocks) for n in b.est_names]

    def digest(self) -> str:
        """SHA-256 of the design: component kinds and their step code (two laws with the same
        numbers but another modification differ), channels, rate, guard and every parameter."""
        h = hashlib.sha256()
        h.update(repr((self.channels, self.n_ub, float(self.ts))).encode())
        for f in self.params():
            h.update(f.name.encode())
            h.update(np.ascontiguousarray(np.asarray(f.values, float)).tobytes())
        for b in self.blocks:
            h.update(b.kind.encode())
            h.update(b.code.encode())
        return h.hexdigest()

    def params(self):
        n_in = self.n_r if self.standalone else self.n_ub
        out = [
            Field("ts", np.array([self.ts]), "controller period, s"),
            Field("dt_tol", np.array([0.05]), "accepted relative deviation of dt from ts"),
            Field("env_in", self.guard.bound("u_b", n_in),
                  f"envelope: largest accepted |{'r' if self.standalone else 'u_b'}[i]|"),
            Field("env_x", self.guard.bound("x", self.n_x), "envelope: largest accepted |x[j]|"),
            Field("reset_after", np.array([self.guard.reset_after]),
                  "state faults in a row that re-initialise the state", integer=True),
        ]  # fmt: skip
        if self.actuator is not None:
            out += [Field("act_a", np.array([self.actuator.lag_factor]), "exp(-ts/tau) of the lag")]
        for b in self.blocks:
            out += b.params
        if self.assurance is not None:
            out += assurance_params(self.assurance, self.n_x, self.n_ua, self.est_mask)
        return out  # fmt: skip

    def state(self):
        out = self.core_state()
        if self.assurance is not None:
            out += assurance_state(self.assurance, self.n_x, self.n_ua, self.n_est)
        return out

    def core_state(self):
        """The state but the assurance's: the guard, the actuator model and the blocks."""
        out = [Field("faults_in_a_row", np.array([0]), "consecutive state faults", integer=True)]
        if self.actuator is not None:
            d = int(self.actuator.delay_samples)
            w = self.n_ua
            out += [
                Field("act_buf", np.zeros((d + 1) * w), "delay line of the actuator model"),
                Field("act_idx", np.array([0]), "ring index", integer=True),
                Field("act_m", np.zeros(w), "lag state of the actuator model"),
            ]
        for b in self.blocks:
            out += b.state
        return out

    def adaptive_state(self) -> list[Field]:
        """The adaptive blocks' state (what the policy re-initialises or holds)."""
        return [f for b in self.blocks for f in b.state]


def augmentation_of(ctrl) -> Augmentation:
    """The exportable unit of ``ctrl``: an ``Augmented`` (its baseline is not exported), an
    ``AxisWise`` or a single adaptive part. ExportError names anything not covered."""
    from adaptflight.controllers import ActuatorModel, Augmented, AxisWise

    actuator, channels, n_ub, adaptive, guard = None, None, None, ctrl, NO_ENVELOPE
    if isinstance(ctrl, Augmented):
        adaptive = ctrl.adaptive
        guard = ctrl.guard if ctrl.guard is not None else NO_ENVELOPE
        if ctrl.deficiency_of is not None:
            raise ExportError(
                "Augmented.deficiency_of: the measured-deficiency hedge is not covered by the "
                "export (feed the module's u_b input with u_b minus the allocator's deficiency)"
            )
        if ctrl.input_model is not None:
            if not isinstance(ctrl.input_model, ActuatorModel):
                raise ExportError(
                    f"Augmented.input_model: {type(ctrl.input_model).__name__} is not covered "
                    "(ActuatorModel is)"
                )
            actuator = ctrl.input_model
        channels = ctrl.channels
        n_ub = int(ctrl.n_outputs)
    if not isinstance(ctrl, Augmented) and not isinstance(ctrl, AxisWise):
        b = block_of(ctrl, "")
        if b.standalone:
            return Augmentation([b], None, tuple(range(b.n_out)), 0, float(ctrl.ts), ctrl)
    if isinstance(adaptive, AxisWise):
        blocks = []
        for i, part in enumerate(adaptive.parts):
            b = block_of(part, f"a{i}_")
            if (b.n_in, b.n_x, b.n_out) != (1, 1, 1):
                raise ExportError(
                    f"AxisWise part {i} ({b.kind}): only single-input, single-state parts are "
                    "covered"
                )
            blocks.append(b)
        parts = list(adaptive.parts)
    else:
        blocks = [block_of(adaptive, "")]
        parts = [adaptive]
        if blocks[0].standalone:
            raise ExportError(
                f"{blocks[0].kind}: a standalone controller, not an augmentation; export it "
                "on its own"
            )
    n_ua = sum(b.n_out for b in blocks)
    if channels is None:
        channels = tuple(range(n_ua))
        n_ub = n_ua if n_ub is None else n_ub
    channels = tuple(int(c) for c in channels)
    if len(channels) != n_ua or max(channels) >= n_ub:
        raise ExportError(
            f"channels: {channels} must select {n_ua} of the baseline's {n_ub} outputs"
        )
    ts = {float(p.ts) for p in parts}
    if actuator is not None:
        ts.add(float(actuator.ts))
        if actuator.width != n_ua:
            raise ExportError(f"ActuatorModel.width: {actuator.width} must be {n_ua}")
    if len(ts) != 1:
        raise ExportError(f"ts: the parts run at different periods {sorted(ts)}")
    aug = Augmentation(blocks, actuator, channels, n_ub, ts.pop(), ctrl, guard)
    asr = ctrl.assurance if isinstance(ctrl, Augmented) else None
    if asr is not None:
        if abs(asr.ts - aug.ts) > 1e-9 * aug.ts:
            raise ExportError(f"Assurance.ts: {asr.ts!r} must be the augmentation's period "
                              f"{aug.ts!r} s")  # fmt: skip
        aug.assurance = asr
        aug.est_mask = estimate_mask(blocks, parts)
        aug.params()  # every bound sized to the module, or a clear error
    guard.bound("u_b", n_ub)  # one bound per baseline output and per state, or a clear error
    guard.bound("x", aug.n_x)
    return aug


# -- rendering ----------------------------------------------------------------------------------

#: Largest finite value of each real type: an infinite bound is written as it (``|v| <= max``
#: then only says ``v`` is finite, which the guard has already checked).
_MAX = {"double": float(np.finfo(np.float64).max), "float": float(np.finfo(np.float32).max)}


def c_literal(v: float, real: str, macro: str = "R_") -> str:
    """:func:`c_number` of ``v`` wrapped in ``macro`` (``R_`` gives it the module's type)."""
    return f"{macro}({c_number(v, real)})"


def c_number(v: float, real: str) -> str:
    """An exact constant, without a type: integers and halves in decimal, the rest as the
    hexadecimal value of the double (written with a suffix by the caller's macro, so that
    ``-fsingle-precision-constant`` cannot shorten it); an infinite value as the type's largest."""
    v = float(v)
    if v != v:
        raise ExportError(f"parameter value {v!r} is not finite")
    if abs(v) == np.inf:
        v = float(np.copysign(_MAX[real], v))
    if abs(v) < 2**20 and (2 * v) == int(2 * v):  # exact in float and double alike
        s = repr(v)
        return s if ("." in s or "e" in s) else s + ".0"
    if real == "float":  # the float the compiler would round the double to, exactly
        with np.errstate(over="ignore"):
            v = float(np.float32(v))
        if abs(v) == np.inf:
            raise ExportError(f"parameter value {v!r} does not fit a float (export as double)")
    return v.hex().replace("0x1.0000000000000p", "0x1p")


def _array(values, integer: bool, real: str) -> str:
    flat = np.asarray(values, float).ravel()
    if integer:
        return "{" + ", ".join(str(int(v)) for v in flat) + "}"
    items = [c_literal(v, real) for v in flat]
    lines, cur = [], []
    for it in items:
        cur.append(it)
        if len(cur) == 4:
            lines.append(", ".join(cur))
            cur = []
    if cur:
        lines.append(", ".join(cur))
    return "{" + ",\n      ".join(lines) + "}"


#: File-scope helpers of every module, renamed to ``<name>_<helper>`` by a macro and ``#undef``-ed
#: at the end of the file, so that two modules can share a translation unit.
_HELPER_NAMES = ("af_finite", "af_all_finite", "af_within", "af_mv", "af_dot", "af_norm")
_MACROS = ("real", "R_", "AF_SQRT", "AF_FABS", "AF_FMIN", "AF_FMAX", "AF_BITS", "AF_EXP_MASK")


def _runtime(N: str, real: str) -> str:
    """The precision's macros and the guard's helpers (non-finite test on the exponent bits)."""
    f = real == "float"
    names = "\n".join(f"#define {h} {N}_{h}" for h in _HELPER_NAMES)
    return f"""
#define real {N}_real
{"#define R_(x) (x##f)" if f else "#define R_(x) ((double)(x##L)) /* exact under -fsingle-precision-constant */"}
#define AF_SQRT {"sqrtf" if f else "sqrt"}
#define AF_FABS {"fabsf" if f else "fabs"}
#define AF_FMIN {"fminf" if f else "fmin"}
#define AF_FMAX {"fmaxf" if f else "fmax"}
#define AF_BITS {"uint32_t" if f else "uint64_t"}
#define AF_EXP_MASK {"UINT32_C(0x7f800000)" if f else "UINT64_C(0x7ff0000000000000)"}
{names}

/* finite: the exponent bits are not all ones. An integer test, so that no floating-point
   optimisation (-ffast-math, -ffinite-math-only) can assume it away. */
static int af_finite(real v)
{{
  union {{ real r; AF_BITS b; }} bits;
  bits.r = v;
  return (bits.b & AF_EXP_MASK) != AF_EXP_MASK;
}}

static int af_all_finite(int n, const real *v)
{{
  int i;
  for (i = 0; i < n; ++i)
    if (!af_finite(v[i])) return 0;
  return 1;
}}

/* every |v[i]| <= bound[i] (v finite) */
static int af_within(int n, const real *v, const real *bound)
{{
  int i;
  for (i = 0; i < n; ++i)
    if (AF_FABS(v[i]) > bound[i]) return 0;
  return 1;
}}
"""


def _epilogue() -> str:
    names = "\n".join(f"#undef {m}" for m in (*_MACROS, *_HELPER_NAMES))
    return f"\n/* this file's macros end here (unity builds) */\n{names}\n"


_HELPERS = {
    "af_mv": r"""
/* out = M v, M row-major (r x c) */
static void af_mv(int r, int c, const real *M, const real *v, real *out)
{
  int i, j;
  for (i = 0; i < r; ++i) {
    real acc = R_(0.0);
    for (j = 0; j < c; ++j) acc = acc + M[i * c + j] * v[j];
    out[i] = acc;
  }
}
""",
    "af_dot": r"""
static real af_dot(int n, const real *a, const real *b)
{
  int i;
  real acc = R_(0.0);
  for (i = 0; i < n; ++i) acc = acc + a[i] * b[i];
  return acc;
}
""",
    "af_norm": r"""
static real af_norm(int n, const real *a) { return AF_SQRT(af_dot(n, a, a)); }
""",
}


def _fields(fs, N: str) -> str:
    """Members of a parameter or state struct."""
    return "\n".join(
        f"  {'int' if f.integer else f'{N}_real'} {f.name}[{max(f.size, 1)}]; /* {f.doc} */"
        for f in fs
    )


def _prologue(N: str, real: str) -> str:
    """The include guard, the C++ guard and the module's own real type."""
    U = N.upper()
    return (
        f"#ifndef {U}_H\n#define {U}_H\n\n#include <stddef.h>\n\n"
        '#ifdef __cplusplus\nextern "C" {\n#endif\n\n'
        f"/* this module's precision, fixed at export (another module may use the other one) */\n"
        f"#define {U}_REAL_IS_FLOAT {1 if real == 'float' else 0}\n"
        f"typedef {real} {N}_real;\n"
    )


def _closing(U: str) -> str:
    return f'\n#ifdef __cplusplus\n}} /* extern "C" */\n#endif\n\n#endif /* {U}_H */\n'


def _structs(params, state, N: str) -> str:
    """The parameter struct (const: nothing of it changes in flight) and the state struct
    (everything that changes: one per instance)."""
    return (
        "/* the design's numbers (const: nothing of it changes in flight) */\n"
        f"typedef struct {{\n{_fields(params, N)}\n}} {N}_params;\n\n"
        "/* everything that changes: one struct per instance */\n"
        f"typedef struct {{\n{_fields(state, N)}\n}} {N}_state;\n"
    )


def _tables(params, state, real: str) -> tuple[str, str]:
    """Initialisers of the parameter struct and of the initial state."""
    pinit = ",\n".join(f"  /* {f.name} */ {_array(f.values, f.integer, real)}" for f in params)
    sinit = ",\n".join(f"  /* {f.name} */ {_array(f.values, f.integer, real)}" for f in state)
    return pinit, sinit


def _used_helpers(code: str) -> str:
    """The runtime helpers ``code`` calls (an unused static function is a warning)."""
    used = {k for k in ("af_mv", "af_dot", "af_norm") if f"{k}(" in code}
    if "af_norm" in used:
        used.add("af_dot")
    return "".join(_HELPERS[k] for k in ("af_mv", "af_dot", "af_norm") if k in used)


def _fault_doc() -> str:
    return (
        f"fault: 0, or {FAULT_INPUT} input not finite, {FAULT_RATE} dt off the design rate, "
        f"{FAULT_ENVELOPE} input outside the envelope, {FAULT_STATE} state would not be finite "
        f"(then u = u_b, u_a = 0, state unchanged); {FAULT_STATE | FAULT_RESET} = "
        f"{FAULT_STATE} + {FAULT_RESET}: the reset_after-th state fault in a row, the state was "
        "re-initialised"
    )


def _fault_macros(U: str) -> str:
    return "\n".join(
        f"#define {U}_FAULT_{k} {v}"
        for k, v in (("INPUT", FAULT_INPUT), ("RATE", FAULT_RATE), ("STATE", FAULT_STATE),
                     ("ENVELOPE", FAULT_ENVELOPE), ("RESET", FAULT_RESET))
    )  # fmt: skip


def _input_faults(U: str, n_in: int, n_x: int, in_name: str) -> list[tuple[str, str]]:
    """The input half of the guard, in its order: ``(condition, fault code)`` -- non-finite,
    then out-of-envelope, then the rate."""
    return [
        (f"!af_all_finite({n_in}, in->{in_name}) || !af_all_finite({n_x}, in->x) ||\n"
         "      !af_finite(in->dt)", f"{U}_FAULT_INPUT"),
        (f"!af_within({n_in}, in->{in_name}, P->env_in) || !af_within({n_x}, in->x, P->env_x)",
         f"{U}_FAULT_ENVELOPE"),
        ("AF_FABS(in->dt - P->ts[0]) > P->dt_tol[0] * P->ts[0]", f"{U}_FAULT_RATE"),
    ]  # fmt: skip


def _guard_code(U: str, n_in: int, n_x: int, in_name: str, pass_through: str) -> str:
    """The input half of the guard, returning on the first fault."""
    return "".join(
        f"  if ({cond}) {{\n{pass_through}    out->fault = {code};\n    return out->fault;\n  }}\n"
        for cond, code in _input_faults(U, n_in, n_x, in_name)
    )


def _guard_verdict(U: str, n_in: int, n_x: int) -> str:
    """The input half of the guard as a fault code in ``code`` (0: none), no return: the runtime
    assurance runs on every tick."""
    return "".join(
        f"  {'if' if k == 0 else 'else if'} ({cond})\n    code = {fault};\n"
        for k, (cond, fault) in enumerate(_input_faults(U, n_in, n_x, "u_b"))
    )


def _source_head(head: str, N: str, U: str, real: str, helpers: str, pinit: str,
                 sinit: str) -> str:  # fmt: skip
    """The ``.c`` file's opening: the includes, the runtime, the parameters and the initial
    state (every module alike)."""
    return f"""{head}
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "{N}.h"
{_runtime(N, real)}{helpers}
const {N}_params {N}_PARAMS = {{
{pinit}
}};

static const {N}_state {U}_STATE0 = {{
{sinit}
}};
"""


def _state_fault(U: str, N: str, pass_through: str) -> str:
    """The state half of the guard: count, and re-initialise at ``reset_after`` in a row."""
    return f"""    memset(out, 0, sizeof(*out));
{pass_through}    state->faults_in_a_row[0] += 1;
    out->fault = {U}_FAULT_STATE;
    if (state->faults_in_a_row[0] >= P->reset_after[0]) {{
      {N}_init(state);
      out->fault = {U}_FAULT_STATE | {U}_FAULT_RESET;
    }}
    return out->fault;
"""


def _block_function(N: str, j: int, b, standalone: bool) -> str:
    """One block's step as a static function of its own (no name of one block can shadow
    another's)."""
    first = "const real *r, " if standalone else "const real *ub, "
    args = ["S", "P", "r" if standalone else "ub", "x", "ua", "est", "onb", "err", "xh"]
    unused = " ".join(f"(void){a};" for a in args)
    return f"""
/* {b.kind} */
static void {N}_block{j}({N}_state *S, const {N}_params *P, {first}const real *x, real *ua,
                  real *est, unsigned char *onb, real *err, real *xh)
{{
  {unused}
  {{{b.code}  }}
}}
"""


def _check_real(real: str) -> None:
    if real not in ("double", "float"):
        raise ExportError(f"real: {real!r} must be 'double' or 'float'")


def render(aug: Augmentation, name: str, real: str = "double") -> tuple[str, str]:
    """``(header, source)`` of the C module ``name`` in precision ``real``."""
    _check_real(real)
    if aug.standalone:
        return _render_standalone(aug, name, real)
    N = name
    U = name.upper()
    params, state = aug.params(), aug.state()
    digest = aug.digest()
    eqs = "; ".join(sorted({b.equations for b in aug.blocks}))
    kinds = ", ".join(b.kind for b in aug.blocks)
    est_doc = ", ".join(aug.est_names)
    head = f"""/* {N}: adaptive augmentation exported by adaptflight {__version__} ({real}).
 *
 * Design content hash (SHA-256): {digest}
 * Components: {kinds}{", ActuatorModel" if aug.actuator is not None else ""}
 * Thesis equations: {eqs}
 * Rate: {1.0 / aug.ts:.10g} Hz (ts = {aug.ts!r} s); call {N}_step once per period.
 * Inputs: u_b[{aug.n_ub}] baseline command, x[{aug.n_x}] state seen by the adaptive part,
 *         dt (s), engage (0/1).  Outputs: u[{aug.n_ub}] = u_b + engage * u_a on channels
 *         {list(aug.channels)}, u_a[{aug.n_ua}], estimates[{aug.n_est}] ({est_doc}),
 *         e / x_hat[{aug.n_x}], on_bound[{aug.n_est}], {_fault_doc()}.
 * Envelope: {aug.guard.origin}.{_assurance_doc(aug)}
 * Generated file: do not edit; regenerate with `adaptflight export`.
 */"""
    asr = aug.assurance is not None
    ra_out = (f"  {N}_real ra_gain;\n  int ra_mode;\n  int ra_event;\n  int ra_reason;\n"
              f"  {N}_real ra_u_a[{aug.n_ua}];\n") if asr else ""  # fmt: skip
    ra_flat = f",\n                  {N}_real *ra" if asr else ""
    ra_macros = f"#define {U}_HAS_ASSURANCE 1\n{assurance_macros(U)}\n" if asr else ""
    header = f"""{head}
{_prologue(N, real)}
#define {U}_N_UB {aug.n_ub}
#define {U}_N_UA {aug.n_ua}
#define {U}_N_X {aug.n_x}
#define {U}_N_EST {aug.n_est}
{_fault_macros(U)}
{ra_macros}
{_structs(params, state, N)}
typedef struct {{
  {N}_real u_b[{aug.n_ub}];
  {N}_real x[{aug.n_x}];
  {N}_real dt;
  int engage;
}} {N}_inputs;

typedef struct {{
  {N}_real u[{aug.n_ub}];
  {N}_real u_a[{aug.n_ua}];
  {N}_real estimates[{aug.n_est}];
  {N}_real e[{aug.n_x}];
  {N}_real x_hat[{aug.n_x}];
  unsigned char on_bound[{aug.n_est}];
  int fault;
{ra_out}}} {N}_outputs;

extern const {N}_params {N}_PARAMS;

void {N}_init({N}_state *state);
void {N}_reset({N}_state *state);
int {N}_step({N}_state *state, const {N}_inputs *in, {N}_outputs *out);

#ifdef ADAPTFLIGHT_FLAT_API
size_t {N}_state_size(void);
int {N}_step_flat(void *state, const {N}_real *u_b, const {N}_real *x, {N}_real dt, int engage,
                  {N}_real *u, {N}_real *u_a, {N}_real *est, {N}_real *e, {N}_real *x_hat,
                  unsigned char *on_bound{ra_flat});
#endif
{_closing(U)}"""
    pinit, sinit = _tables(params, state, real)
    real_state = [f for f in aug.core_state() if not f.integer]
    finite_checks = (
        " &&\n      ".join(f"af_all_finite({max(f.size, 1)}, w.{f.name})" for f in real_state)
        or "1"
    )
    blocks, calls = [], []
    off_in = off_x = off_est = 0
    for j, b in enumerate(aug.blocks):
        blocks.append(_block_function(N, j, b, standalone=False))
        calls.append(
            f"  {N}_block{j}(S, P, gb + {off_in}, in->x + {off_x}, uall + {off_in}, "
            f"out->estimates + {off_est},\n          out->on_bound + {off_est}, out->e + "
            f"{off_x}, out->x_hat + {off_x});"
        )
        off_in += b.n_out
        off_x += b.n_x
        off_est += b.n_est
    ch = ", ".join(str(c) for c in aug.channels)
    helpers = _used_helpers("".join(b.code for b in aug.blocks))
    actuator = ""
    if aug.actuator is not None:
        d = int(aug.actuator.delay_samples)
        w = aug.n_ua
        size = d + 1
        delayed = f"S->act_buf[((k + {size - d}) % {size}) * {w} + i]" if d else "gb[i]"
        actuator = f"""  {{ /* ActuatorModel: delay {d} samples, then the lag (Eq. (13.6)) */
    real ud[{w}], m0;
    int k = S->act_idx[0];
    for (i = 0; i < {w}; ++i) S->act_buf[k * {w} + i] = gb[i];
    for (i = 0; i < {w}; ++i) ud[i] = {delayed};
    S->act_idx[0] = (k + 1) % {size};
    for (i = 0; i < {w}; ++i) {{
      m0 = S->act_m[i];
      S->act_m[i] = P->act_a[0] * m0 + (R_(1.0) - P->act_a[0]) * ud[i];
      gb[i] = m0;
    }}
  }}
"""
    pass_in = (f"    for (i = 0; i < {aug.n_ub}; ++i) out->u[i] = af_finite(in->u_b[i]) ? "
               "in->u_b[i] : R_(0.0);\n")  # fmt: skip
    pass_state = f"    for (i = 0; i < {aug.n_ub}; ++i) out->u[i] = in->u_b[i];\n"
    ra_copy = ("  ra[0] = out.ra_gain;\n  ra[1] = (real)out.ra_mode;\n"
               "  ra[2] = (real)out.ra_event;\n  ra[3] = (real)out.ra_reason;\n"
               "  memcpy(ra + 4, out.ra_u_a, sizeof(out.ra_u_a));\n") if asr else ""  # fmt: skip
    calls_code = "\n".join(calls)
    if asr:
        step = _assured_step(aug, N, U, actuator, calls_code, finite_checks)
    else:
        step = f"""int {N}_step({N}_state *state, const {N}_inputs *in, {N}_outputs *out)
{{
  const {N}_params *P = &{N}_PARAMS;
  {N}_state w = *state; /* the step works on a copy: committed only if it stays finite */
  {N}_state *S = &w;
  real gb[{aug.n_ua}], uall[{aug.n_ua}];
  int i;
  memset(out, 0, sizeof(*out));
{_guard_code(U, aug.n_ub, aug.n_x, "u_b", pass_in)}  for (i = 0; i < {aug.n_ub}; ++i) out->u[i] = in->u_b[i];
  for (i = 0; i < {aug.n_ua}; ++i) gb[i] = in->u_b[{U}_CHANNELS[i]];
{actuator}{calls_code}
  if (!({finite_checks}) || !af_all_finite({aug.n_ua}, uall)) {{
{_state_fault(U, N, pass_state)}  }}
  w.faults_in_a_row[0] = 0;
  *state = w;
  for (i = 0; i < {aug.n_ua}; ++i) {{
    out->u_a[i] = uall[i];
    if (in->engage) out->u[{U}_CHANNELS[i]] = in->u_b[{U}_CHANNELS[i]] + uall[i];
  }}
  out->fault = 0;
  return 0;
}}

"""
    source = f"""{_source_head(head, N, U, real, helpers, pinit, sinit)}
static const int {U}_CHANNELS[{aug.n_ua}] = {{{ch}}};
{"".join(blocks)}
void {N}_init({N}_state *state) {{ *state = {U}_STATE0; }}

void {N}_reset({N}_state *state) {{ *state = {U}_STATE0; }}

{step}
#ifdef ADAPTFLIGHT_FLAT_API
size_t {N}_state_size(void) {{ return sizeof({N}_state); }}

int {N}_step_flat(void *state, const real *u_b, const real *x, real dt, int engage, real *u,
                  real *u_a, real *est, real *e, real *x_hat, unsigned char *on_bound{ra_flat})
{{
  {N}_inputs in;
  {N}_outputs out;
  int r;
  memcpy(in.u_b, u_b, sizeof(in.u_b));
  memcpy(in.x, x, sizeof(in.x));
  in.dt = dt;
  in.engage = engage;
  r = {N}_step(({N}_state *)state, &in, &out);
  memcpy(u, out.u, sizeof(out.u));
  memcpy(u_a, out.u_a, sizeof(out.u_a));
  memcpy(est, out.estimates, sizeof(out.estimates));
  memcpy(e, out.e, sizeof(out.e));
  memcpy(x_hat, out.x_hat, sizeof(out.x_hat));
  memcpy(on_bound, out.on_bound, sizeof(out.on_bound));
{ra_copy}  return r;
}}
#endif
{_epilogue()}"""
    return header, source


def _assurance_doc(aug: Augmentation) -> str:
    if aug.assurance is None:
        return ""
    a = aug.assurance
    return (
        f"\n * Runtime assurance: thresholds {a.origin}; policy: trip after {a.trip_time:g} s,"
        f"\n *   ramp {a.ramp_time:g} s, re-engage after {a.reengage_time:g} s clear"
        f" (< {a.clear_ratio:g} x thresholds),\n *   while off: {a.while_off}, latched at trip "
        f"{a.max_trips}. Outputs ra_gain, ra_mode, ra_event, ra_reason, ra_u_a\n *   "
        "(RA_MODE_*, RA_EVENT_*, RA_REASON_* bits); u = u_b + engage * ra_gain * u_a."
    )


def _copy_fields(fields, dst: str, src: str) -> str:
    return "".join(f"  memcpy({dst}->{f.name}, {src}.{f.name}, sizeof({dst}->{f.name}));\n"
                   for f in fields)  # fmt: skip


def _assured_step(aug: Augmentation, N: str, U: str, actuator: str, calls_code: str,
                  finite_checks: str) -> str:  # fmt: skip
    """The step of a module with runtime assurance: the guard decides a fault code (no early
    return), the blocks run on a good input, then the monitors and the policy on every tick;
    ``u = u_b + engage * gain * u_a`` (ramping out: the trip tick's ``u_a``)."""
    core = aug.core_state()
    adaptive = aug.adaptive_state()
    n_ub, n_ua = aug.n_ub, aug.n_ua
    return f"""
/* the guard's re-initialisation: every state but the assurance's */
static void {N}_guard_init({N}_state *s)
{{
{_copy_fields(core, "s", f"{U}_STATE0")}}}

/* the policy's: the adaptive blocks' state from src */
static void {N}_adaptive_from({N}_state *s, const {N}_state *src)
{{
{_copy_fields(adaptive, "s", "(*src)")}}}
{assurance_code(N, U, aug.n_x, n_ua, aug.n_est)}
int {N}_step({N}_state *state, const {N}_inputs *in, {N}_outputs *out)
{{
  const {N}_params *P = &{N}_PARAMS;
  {N}_state w = *state; /* the step works on a copy: committed at the end */
  {N}_state *S = &w;
  real gb[{n_ua}], uall[{n_ua}], ap[{n_ua}], v;
  int i, code = 0, act;
  memset(out, 0, sizeof(*out));
{_guard_verdict(U, n_ub, aug.n_x)}  for (i = 0; i < {n_ua}; ++i) uall[i] = R_(0.0);
  if (code == 0) {{
    for (i = 0; i < {n_ua}; ++i) gb[i] = in->u_b[{U}_CHANNELS[i]];
{actuator}{calls_code}
    if (!({finite_checks}) || !af_all_finite({n_ua}, uall)) {{
      w = *state; /* a state fault: the old state, counted */
      memset(out, 0, sizeof(*out));
      for (i = 0; i < {n_ua}; ++i) uall[i] = R_(0.0);
      w.faults_in_a_row[0] += 1;
      code = {U}_FAULT_STATE;
      if (w.faults_in_a_row[0] >= P->reset_after[0]) {{
        {N}_guard_init(&w);
        code = {U}_FAULT_STATE | {U}_FAULT_RESET;
      }}
    }} else {{
      w.faults_in_a_row[0] = 0;
    }}
  }}
  act = {N}_assure(S, P, in, code, uall, out);
  if (act == 2) {N}_adaptive_from(&w, state);
  if (act == 1) {N}_adaptive_from(&w, &{U}_STATE0);
  w.ra_fresh[0] = act == 1;
  if (out->ra_event == {U}_RA_EVENT_TRIP)
    for (i = 0; i < {n_ua}; ++i) w.ra_hold[i] = uall[i];
  for (i = 0; i < {n_ua}; ++i) ap[i] = out->ra_mode == {U}_RA_MODE_RAMP_OUT ? w.ra_hold[i] : uall[i];
  for (i = 0; i < {n_ub}; ++i) out->u[i] = af_finite(in->u_b[i]) ? in->u_b[i] : R_(0.0);
  for (i = 0; i < {n_ua}; ++i) {{
    out->u_a[i] = uall[i];
    if (in->engage) {{
      out->ra_u_a[i] = out->ra_gain * ap[i];
      v = in->u_b[{U}_CHANNELS[i]] + out->ra_u_a[i];
      out->u[{U}_CHANNELS[i]] = af_finite(v) ? v : R_(0.0);
    }}
  }}
  out->fault = code;
  *state = w;
  return code;
}}
"""


def _render_standalone(aug: Augmentation, name: str, real: str) -> tuple[str, str]:
    """A standalone controller (DirectMRAC, L1PiecewiseConstant): inputs ``r``, ``x``, ``dt``;
    output ``u`` and the diagnostics. Same rules as the augmentation modules (on a fault
    ``u = 0``: there is no baseline to pass through)."""
    N, U = name, name.upper()
    b = aug.blocks[0]
    params, state = aug.params(), aug.state()
    nu, nr, nx, ne = b.n_out, b.n_r, b.n_x, b.n_est
    head = f"""/* {N}: adaptive controller exported by adaptflight {__version__} ({real}).
 *
 * Design content hash (SHA-256): {aug.digest()}
 * Component: {b.kind}; thesis equations: {b.equations}
 * Rate: {1.0 / aug.ts:.10g} Hz (ts = {aug.ts!r} s); call {N}_step once per period.
 * Inputs: r[{nr}] reference, x[{nx}] measured state, dt (s). Outputs: u[{nu}] command,
 *         estimates[{ne}] ({", ".join(b.est_names)}), e / x_hat[{nx}], on_bound[{ne}],
 *         {_fault_doc().replace("u = u_b", "u = 0")}.
 * Envelope: {aug.guard.origin}.
 * Generated file: do not edit.
 */"""
    header = f"""{head}
{_prologue(N, real)}
#define {U}_N_R {nr}
#define {U}_N_U {nu}
#define {U}_N_X {nx}
#define {U}_N_EST {ne}
{_fault_macros(U)}

{_structs(params, state, N)}
typedef struct {{
  {N}_real r[{nr}];
  {N}_real x[{nx}];
  {N}_real dt;
}} {N}_inputs;

typedef struct {{
  {N}_real u[{nu}];
  {N}_real estimates[{ne}];
  {N}_real e[{nx}];
  {N}_real x_hat[{nx}];
  unsigned char on_bound[{ne}];
  int fault;
}} {N}_outputs;

extern const {N}_params {N}_PARAMS;

void {N}_init({N}_state *state);
void {N}_reset({N}_state *state);
int {N}_step({N}_state *state, const {N}_inputs *in, {N}_outputs *out);

#ifdef ADAPTFLIGHT_FLAT_API
size_t {N}_state_size(void);
int {N}_step_flat(void *state, const {N}_real *r, const {N}_real *x, {N}_real dt, {N}_real *u,
                  {N}_real *est, {N}_real *e, {N}_real *x_hat, unsigned char *on_bound);
#endif
{_closing(U)}"""
    pinit, sinit = _tables(params, state, real)
    finite = " &&\n      ".join(
        f"af_all_finite({max(f.size, 1)}, w.{f.name})" for f in state if not f.integer
    )
    helpers = _used_helpers(b.code)
    source = f"""{_source_head(head, N, U, real, helpers, pinit, sinit)}{_block_function(N, 0, b, standalone=True)}
void {N}_init({N}_state *state) {{ *state = {U}_STATE0; }}

void {N}_reset({N}_state *state) {{ *state = {U}_STATE0; }}

int {N}_step({N}_state *state, const {N}_inputs *in, {N}_outputs *out)
{{
  const {N}_params *P = &{N}_PARAMS;
  {N}_state w = *state;
  {N}_state *S = &w;
  real uall[{nu}];
  memset(out, 0, sizeof(*out));
{_guard_code(U, nr, nx, "r", "")}  {N}_block0(S, P, in->r, in->x, uall, out->estimates, out->on_bound, out->e, out->x_hat);
  if (!({finite}) || !af_all_finite({nu}, uall)) {{
{_state_fault(U, N, "")}  }}
  w.faults_in_a_row[0] = 0;
  *state = w;
  memcpy(out->u, uall, sizeof(uall));
  return 0;
}}

#ifdef ADAPTFLIGHT_FLAT_API
size_t {N}_state_size(void) {{ return sizeof({N}_state); }}

int {N}_step_flat(void *state, const real *r, const real *x, real dt, real *u, real *est,
                  real *e, real *x_hat, unsigned char *on_bound)
{{
  {N}_inputs in;
  {N}_outputs out;
  int res;
  memcpy(in.r, r, sizeof(in.r));
  memcpy(in.x, x, sizeof(in.x));
  in.dt = dt;
  res = {N}_step(({N}_state *)state, &in, &out);
  memcpy(u, out.u, sizeof(out.u));
  memcpy(est, out.estimates, sizeof(out.estimates));
  memcpy(e, out.e, sizeof(out.e));
  memcpy(x_hat, out.x_hat, sizeof(out.x_hat));
  memcpy(on_bound, out.on_bound, sizeof(out.on_bound));
  return res;
}}
#endif
{_epilogue()}"""
    return header, source
