"""Loop transfer functions of the nominal cascade (thesis Sec. 12.3) and their margins.

Inner (rate) loop of one axis, thesis Fig. 12.1 and spec part 4 Sec. 7.1::

    L_in(s) = R_PID(s) * lambda/(tau s + 1) * e^{-s T_loop} * K/(s - K A)

Outer (angle) loop: ``L_out(s) = R_PD(s) * T_in(s) / s * e^{-s T_outer}`` with
``T_in = L_in/(1 + L_in)``; the inner delay stays exact inside ``T_in`` (the loop is evaluated as a
frequency response, not via Pade). The outer PD is discrete too, and its zero-order hold delays its
output by ``t_s/2`` on average: ``T_outer = t_s/2`` by default. With it Table 12.5 reproduces to
about 1 % (``w_pc`` 34.3 vs 34.2 rad/s); without it (``T_outer = 0``) ``w_pc`` comes out 9-14 % high
(docs/reproduction.md).

The loop delay ``T_loop`` lumps the computation delay and the ZOH; the thesis does not state its
model. With ``T_loop = 2 t_s = 0.02 s`` (pure delay, no separate ZOH) Table 12.4 reproduces; the
worst case of Table 12.8 needs ``3 t_s`` (spec part 4 Sec. 5.5, 7.3).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.controllers.baseline.gains import (
    THESIS_INNER_GAINS,
    THESIS_OUTER_GAINS,
    PIDGains,
)
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import Margins, as_tf_siso, loop_margins
from adaptflight.plants.quadrotor.params import QuadrotorParams

__all__ = ["AxisLoops", "axis_loops", "cascade_margins"]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class AxisLoops:
    """Loops of one attitude axis.

    Attributes
    ----------
    inner_rational : control.TransferFunction
        ``L_in(s)`` without its delay.
    loop_delay : float
        Pure delay of the inner loop, s.
    outer : callable
        ``L_out(s)`` for complex ``s`` (exact delay inside).
    """

    inner_rational: control.TransferFunction
    loop_delay: float
    outer: Callable[[np.ndarray], np.ndarray]

    def inner(self, s: np.ndarray) -> np.ndarray:
        """``L_in(s)`` including its delay, for complex ``s``."""
        num, den = as_tf_siso(self.inner_rational)
        s = np.asarray(s, complex)
        return np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * self.loop_delay)


def axis_loops(
    params: QuadrotorParams,
    axis: str,
    *,
    loop_delay: float | None = None,
    outer_delay: float | None = None,
    inner_gains: PIDGains | None = None,
    outer_gains: PIDGains | None = None,
) -> AxisLoops:
    """Build the inner and outer loops of ``axis`` ('x', 'y' or 'z').

    Parameters
    ----------
    params : QuadrotorParams
        Vehicle (inertia, damping, motor time constant, effectiveness, sample time).
    axis : str
        'x' (roll), 'y' (pitch) or 'z' (yaw).
    loop_delay : float, optional
        Pure delay of the inner loop, s; default ``2 * params.ts``.
    outer_delay : float, optional
        Extra pure delay of the outer loop, s; default ``params.ts / 2`` (its ZOH).
    inner_gains, outer_gains : PIDGains, optional
        Default: Tables 12.2 and 12.3.
    """
    if axis not in _AXES:
        raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", axis))
    k = _AXES[axis]
    T = 2 * params.ts if loop_delay is None else float(loop_delay)
    To = params.ts / 2 if outer_delay is None else float(outer_delay)
    for name, v, raw in (("loop_delay", T, loop_delay), ("outer_delay", To, outer_delay)):
        if not (np.isfinite(v) and v >= 0):
            raise ParameterError(describe(name, "a finite number >= 0 (s)", raw))
    Ri = (inner_gains or THESIS_INNER_GAINS[axis]).transfer_function()
    Ro = (outer_gains or THESIS_OUTER_GAINS[axis]).transfer_function()
    K = params.input_gain[k]
    plant = control.tf([params.effectiveness * K], [1.0, -params.rate_pole[k]])
    motor = control.tf([1.0], [params.tau_motor, 1.0])
    L_in = control.tf(Ri * motor * plant)

    ni, di = as_tf_siso(L_in)
    no, do = as_tf_siso(Ro)

    def outer(s):
        s = np.asarray(s, complex)
        li = np.polyval(ni, s) / np.polyval(di, s) * np.exp(-s * T)
        return np.polyval(no, s) / np.polyval(do, s) * li / (1 + li) / s * np.exp(-s * To)

    return AxisLoops(L_in, T, outer)


def cascade_margins(
    params: QuadrotorParams,
    axis: str,
    *,
    loop_delay: float | None = None,
    outer_delay: float | None = None,
) -> tuple[Margins, Margins]:
    """Margins of the inner and outer loops of ``axis`` (thesis Tables 12.4, 12.5).

    Returns
    -------
    inner, outer : Margins
    """
    loops = axis_loops(params, axis, loop_delay=loop_delay, outer_delay=outer_delay)
    inner = loop_margins(loops.inner_rational, delay=loops.loop_delay)
    outer = loop_margins(loops.outer, omega_range=(1e-3, 1e4))
    return inner, outer
