"""The runtime assurance of an exported augmentation, in C: the monitors and the fallback policy
of :class:`~adaptflight.controllers.augment.assurance.Assurance`, statement for statement.

Its thresholds are written as the exact doubles the Python step compares with (``clear_ratio``
times a bound, the saturation level less its 1e-9 margin, the dwell and persistence times in
ticks, :attr:`Assurance.ticks`), so in double the module makes every transition on the tick
Python makes it; its counters and ramp levels are integers, so in float too wherever the
deciding quantity is not within round-off of its threshold. Equality of measurements (the stale
monitor) is tested as ``a <= b && a >= b``: IEEE equality, without the ``==`` on reals that
``-Wfloat-equal`` (PX4, ArduPilot) refuses.
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight.codegen.blocks import ExportError, Field
from adaptflight.controllers.augment import assurance as ra

__all__ = [
    "MONITOR_ERROR",
    "MONITOR_RATE",
    "MONITOR_SATURATION",
    "MONITOR_STALE",
    "assurance_code",
    "assurance_macros",
    "assurance_params",
    "assurance_state",
    "estimate_mask",
    "monitors_of",
]

#: Bits of the ``ra_monitors`` parameter: which monitors the design enables.
MONITOR_ERROR, MONITOR_RATE, MONITOR_SATURATION, MONITOR_STALE = 1, 2, 4, 8
_WHILE_OFF = {"run": 0, "freeze": 1, "reset": 2}
_MODES = {"ENGAGED": ra.MODE_ENGAGED, "RAMP_OUT": ra.MODE_RAMP_OUT,
          "DISENGAGED": ra.MODE_DISENGAGED, "RAMP_IN": ra.MODE_RAMP_IN,
          "LATCHED": ra.MODE_LATCHED}  # fmt: skip
_EVENTS = {"TRIP": ra.EVENT_TRIP, "OFF": ra.EVENT_OFF, "REENGAGE": ra.EVENT_REENGAGE,
           "ON": ra.EVENT_ON, "LATCH": ra.EVENT_LATCH}  # fmt: skip
_REASONS = {"ERROR": ra.REASON_ERROR, "AUTHORITY": ra.REASON_AUTHORITY,
            "ESTIMATE_RATE": ra.REASON_ESTIMATE_RATE, "GUARD": ra.REASON_GUARD,
            "SATURATION": ra.REASON_SATURATION, "STALE": ra.REASON_STALE}  # fmt: skip


def _base(name: str) -> str:
    """``theta`` of ``axis1.theta[2]``."""
    return name.split(".")[-1].split("[")[0]


def estimate_mask(blocks, parts) -> np.ndarray:
    """Per entry of the module's estimate vector: 1 if the Python assurance watches its rate
    (its extra is one of :data:`~adaptflight.controllers.augment.assurance.ESTIMATE_KEYS`),
    checked against what each Python part actually returns (its extras after one step)."""
    mask = []
    for b, part in zip(blocks, parts, strict=True):
        st = part.init(1)
        _, _, ex = part.step(st, np.zeros((1, b.n_in)), np.zeros((1, b.n_x)))
        watched = sum(int(np.asarray(ex[k]).size) for k in ra.ESTIMATE_KEYS
                      if isinstance(ex.get(k), np.ndarray))  # fmt: skip
        m = [1 if _base(n) in ra.ESTIMATE_KEYS else 0 for n in b.est_names]
        if sum(m) != watched:
            raise ExportError(
                f"{b.kind}: the module's estimates {b.est_names} do not match the {watched} "
                "estimates the Python assurance watches; the assurance cannot be exported"
            )
        mask += m
    return np.array(mask, float)


def _per(name: str, bound: np.ndarray, n: int) -> np.ndarray:
    if bound.size == 1:
        return np.full(n, float(bound.reshape(-1)[0]))
    if bound.size != n:
        raise ExportError(f"Assurance.{name}: {bound.size} bounds, the module has {n} entries")
    return bound.reshape(-1).astype(float)


def monitors_of(asr: ra.Assurance, mask: np.ndarray) -> int:
    """The ``ra_monitors`` bits: the monitors the Python step evaluates for this design."""
    bits = 0
    if np.isfinite(asr.error_max).any():
        bits |= MONITOR_ERROR
    if math.isfinite(asr.estimate_rate_max) and mask.any():
        bits |= MONITOR_RATE
    if np.isfinite(asr.saturation_level).any():
        bits |= MONITOR_SATURATION
    if asr.ticks["stale"] is not None:
        bits |= MONITOR_STALE
    return bits


def assurance_params(asr: ra.Assurance, n_x: int, n_ua: int, mask: np.ndarray) -> list[Field]:
    """The assurance's parameters, as the exact doubles the Python step compares with."""
    e = _per("error_max", asr.error_max, n_x)
    ua = _per("ua_max", asr.ua_max, n_ua)
    sat = _per("saturation_level", asr.saturation_level, n_ua)
    k = asr.clear_ratio
    tk = asr.ticks
    big = 2**31 - 1  # a monitor that is off never reaches its count
    rate = asr.estimate_rate_max

    def one(v):
        return np.array([v], float)

    return [
        Field("ra_monitors", one(monitors_of(asr, mask)),
              "monitors on: 1 error, 2 estimate rate, 4 saturation, 8 stale", integer=True),
        Field("ra_ts", one(asr.ts), "the assurance's tick, s"),
        Field("ra_e_trip", e, "|e| trip level per component"),
        Field("ra_e_clear", k * e, "|e| clear level (clear_ratio x trip)"),
        Field("ra_ua_trip", ua, "|u_a| authority per channel"),
        Field("ra_ua_clear", k * ua, "|u_a| clear level"),
        Field("ra_rate_trip", one(rate), "fastest estimate rate, 1/s"),
        Field("ra_rate_clear", one(k * rate), "estimate rate clear level, 1/s"),
        Field("ra_est_mask", mask, "estimates whose rate is watched", integer=True),
        Field("ra_sat_level", (1.0 - 1e-9) * sat, "|u| at the actuators' limit per channel"),
        Field("ra_sat_k", one(asr.ts / asr.saturation_window), "ts / saturation_window"),
        Field("ra_sat_trip", one(asr.saturation_max), "largest saturated share"),
        Field("ra_sat_clear", one(k * asr.saturation_max), "saturated share clear level"),
        Field("ra_n_stale", one(big if tk["stale"] is None else tk["stale"]),
              "ticks of a repeated measurement that trip", integer=True),
        Field("ra_n_trip", one(tk["trip"]), "ticks a condition must hold to trip", integer=True),
        Field("ra_n_reengage", one(tk["reengage"]), "clear ticks before re-engaging",
              integer=True),
        Field("ra_n_ramp", one(tk["ramp"]), "levels of either ramp", integer=True),
        Field("ra_max_trips", one(asr.max_trips), "the trip that latches", integer=True),
        Field("ra_while_off", one(_WHILE_OFF[asr.while_off]),
              "adaptive state while off: 0 runs, 1 held, 2 re-initialised", integer=True),
    ]  # fmt: skip


def assurance_state(asr: ra.Assurance, n_x: int, n_ua: int, n_est: int) -> list[Field]:
    """The assurance's state (:meth:`Assurance.init`), engaged at the full ramp level."""

    def zi(n=1, doc=""):
        return Field("", np.zeros(n), doc, integer=True)

    out = [
        ("ra_mode", zi(doc="mode (RA_MODE_*)")),
        ("ra_level", Field("", np.array([float(asr.ticks["ramp"])]), "ramp level", True)),
        ("ra_n_trip", zi(doc="ticks the trip condition has held")),
        ("ra_n_clear", zi(doc="clear ticks while off")),
        ("ra_trips", zi(doc="trips so far")),
        ("ra_reason", zi(doc="reason bits of the last trip (engaged: of this tick)")),
        ("ra_fresh", zi(doc="estimates re-initialised on the last tick")),
        ("ra_n_stale", zi(doc="ticks the measurement has repeated")),
        ("ra_live", zi(doc="every state component has been seen changing")),
        ("ra_started", zi(doc="a tick has been seen")),
        ("ra_sat", Field("", np.zeros(1), "saturated share (exponential average)")),
        ("ra_est", Field("", np.zeros(n_est), "last estimates")),
        ("ra_x", Field("", np.zeros(n_x), "last state seen")),
        ("ra_ub", Field("", np.zeros(n_ua), "last baseline command on the channels")),
        ("ra_hold", Field("", np.zeros(n_ua), "u_a of the trip tick (ramped out)")),
    ]
    return [Field(name, f.values, f.doc, f.integer) for name, f in out]


def assurance_macros(U: str) -> str:
    lines = [f"#define {U}_RA_MODE_{k} {v}" for k, v in _MODES.items()]
    lines += [f"#define {U}_RA_EVENT_{k} {v}" for k, v in _EVENTS.items()]
    lines += [f"#define {U}_RA_REASON_{k} {v}" for k, v in _REASONS.items()]
    return "\n".join(lines)


def assurance_code(N: str, U: str, n_x: int, n_ua: int, n_est: int) -> str:
    """``static int {N}_assure(...)``: one tick of the monitors and the policy on the working
    state ``S``; writes ``out->ra_*``; returns 1 to re-initialise the adaptive state, 2 to hold
    it, 0 else."""
    M = f"{U}_RA_MODE_"
    E = f"{U}_RA_EVENT_"
    R = f"{U}_RA_REASON_"
    F = f"{U}_FAULT_"
    return f"""
/* IEEE a == b (false for NaN), written so -Wfloat-equal accepts it */
static int {N}_same(real a, real b) {{ return a <= b && a >= b; }}

/* Runtime assurance (adaptflight.controllers.augment.assurance.Assurance.step): the monitors on
   this tick's u_a, e and estimates, then the policy. Returns 1: re-initialise the adaptive
   state, 2: hold it, 0: neither. */
static int {N}_assure({N}_state *S, const {N}_params *P, const {N}_inputs *in, int code,
                  const real *ua, {N}_outputs *out)
{{
  const int refused = code != 0;
  const int in_fault = (code & ({F}INPUT | {F}RATE | {F}ENVELOPE)) != 0;
  const int on = P->ra_monitors[0];
  const real g0 = (real)S->ra_level[0] / (real)P->ra_n_ramp[0];
  real xs[{n_x}], prev[{n_est}], a, m, rate;
  int i, trip = 0, clear = 0, mode, event = 0, watching, tripped, done_out = 0, off, idle;
  for (i = 0; i < {n_x}; ++i) xs[i] = in_fault ? R_(0.0) : in->x[i];
  if ((on & {MONITOR_STALE}) && S->ra_started[0]) {{ /* a measurement that stopped updating */
    int same = 0, moving = 0, all_moved = 1;
    for (i = 0; i < {n_x}; ++i) {{
      if ({N}_same(xs[i], S->ra_x[i])) {{ same = 1; all_moved = 0; }}
    }}
    if (refused) same = 0;
    if (all_moved) S->ra_live[0] = 1;
    for (i = 0; i < {n_ua}; ++i)
      if (!{N}_same(in->u_b[{U}_CHANNELS[i]], S->ra_ub[i])) moving = 1;
    if (same && moving && S->ra_live[0]) S->ra_n_stale[0] += 1;
    else if (!same) S->ra_n_stale[0] = 0;
    if (S->ra_n_stale[0] >= P->ra_n_stale[0]) {{ trip |= {R}STALE; clear |= {R}STALE; }}
  }}
  if (on & {MONITOR_ERROR}) {{
    for (i = 0; i < {n_x}; ++i) {{
      a = refused ? R_(0.0) : AF_FABS(out->e[i]);
      if (!(a <= P->ra_e_trip[i])) trip |= {R}ERROR;
      if (!(a <= P->ra_e_clear[i])) clear |= {R}ERROR;
    }}
  }}
  for (i = 0; i < {n_ua}; ++i) {{
    a = AF_FABS(ua[i]);
    if (!(a <= P->ra_ua_trip[i])) trip |= {R}AUTHORITY;
    if (!(a <= P->ra_ua_clear[i])) clear |= {R}AUTHORITY;
  }}
  if (on & {MONITOR_RATE}) {{
    const int first = !S->ra_started[0] || S->ra_fresh[0];
    int bad = 0;
    m = R_(0.0);
    for (i = 0; i < {n_est}; ++i) prev[i] = first ? out->estimates[i] : S->ra_est[i];
    for (i = 0; i < {n_est}; ++i) {{
      if (!P->ra_est_mask[i]) continue;
      a = AF_FABS(out->estimates[i] - prev[i]);
      if (!af_finite(a)) bad = 1;
      else if (a > m) m = a;
    }}
    rate = m / P->ra_ts[0];
    if (!refused && (bad || rate > P->ra_rate_trip[0])) trip |= {R}ESTIMATE_RATE;
    if (!refused && (bad || rate > P->ra_rate_clear[0])) clear |= {R}ESTIMATE_RATE;
    for (i = 0; i < {n_est}; ++i) S->ra_est[i] = refused ? prev[i] : out->estimates[i];
  }}
  if (on & {MONITOR_SATURATION}) {{ /* the share of ticks with a channel at its limit */
    int hit = 0;
    for (i = 0; i < {n_ua}; ++i) {{
      a = AF_FABS(in->u_b[{U}_CHANNELS[i]] + g0 * ua[i]);
      if (!(a <= P->ra_sat_level[i])) hit = 1;
    }}
    S->ra_sat[0] = S->ra_sat[0] + P->ra_sat_k[0] * ((hit ? R_(1.0) : R_(0.0)) - S->ra_sat[0]);
    if (S->ra_sat[0] > P->ra_sat_trip[0]) trip |= {R}SATURATION;
    if (S->ra_sat[0] > P->ra_sat_clear[0]) clear |= {R}SATURATION;
  }}
  if (refused) {{ trip |= {R}GUARD; clear |= {R}GUARD; }}
  /* the policy */
  mode = S->ra_mode[0];
  if (P->ra_while_off[0] == 1 && (mode == {M}DISENGAGED || mode == {M}LATCHED))
    clear &= ~({R}ERROR | {R}ESTIMATE_RATE); /* the held predictor says nothing */
  watching = mode == {M}ENGAGED || mode == {M}RAMP_IN;
  S->ra_n_trip[0] = (watching && trip) ? S->ra_n_trip[0] + 1 : 0;
  tripped = watching && trip &&
            (S->ra_n_trip[0] >= P->ra_n_trip[0] || (trip & ({R}STALE | {R}GUARD)) != 0);
  if (tripped) {{
    S->ra_trips[0] += 1;
    S->ra_reason[0] = trip;
    event = {E}TRIP;
    mode = {M}RAMP_OUT;
  }}
  if (mode == {M}RAMP_OUT) {{ /* one level per tick, from wherever the gain is */
    if (S->ra_level[0] > 0) S->ra_level[0] -= 1;
    if (S->ra_level[0] == 0 && !tripped) {{
      done_out = 1;
      if (S->ra_trips[0] >= P->ra_max_trips[0]) {{ mode = {M}LATCHED; event = {E}LATCH; }}
      else {{ mode = {M}DISENGAGED; event = {E}OFF; }}
    }}
  }}
  if (mode == {M}RAMP_IN && !tripped) {{
    if (S->ra_level[0] < P->ra_n_ramp[0]) S->ra_level[0] += 1;
    if (S->ra_level[0] == P->ra_n_ramp[0]) {{ mode = {M}ENGAGED; event = {E}ON; }}
  }}
  off = mode == {M}DISENGAGED && !done_out;
  S->ra_n_clear[0] = (off && !clear) ? S->ra_n_clear[0] + 1 : 0;
  if (off && S->ra_n_clear[0] >= P->ra_n_reengage[0]) {{
    mode = {M}RAMP_IN;
    event = {E}REENGAGE;
    S->ra_n_clear[0] = 0;
  }}
  if (event == 0 && mode == {M}ENGAGED) S->ra_reason[0] = trip;
  S->ra_mode[0] = mode;
  if (!refused || !S->ra_started[0]) {{ /* a refused tick is not the last measurement */
    for (i = 0; i < {n_x}; ++i) S->ra_x[i] = xs[i];
    for (i = 0; i < {n_ua}; ++i) S->ra_ub[i] = in->u_b[{U}_CHANNELS[i]];
  }}
  S->ra_started[0] = 1;
  out->ra_mode = mode;
  out->ra_event = event;
  out->ra_reason = S->ra_reason[0];
  out->ra_gain = (real)S->ra_level[0] / (real)P->ra_n_ramp[0];
  idle = mode == {M}DISENGAGED || mode == {M}LATCHED;
  if (done_out && P->ra_while_off[0] == 2) return 1;
  if (idle && !done_out && P->ra_while_off[0] == 1) return 2;
  return 0;
}}
"""
