"""The rate loops of the PX4 and ArduPilot baselines, linearised, with their real delays.

Broken at the plant input, per body axis ``k`` (frequency response, delays exact)::

    L(jw) = C(e^{jwT}) * ZOH(jw) * e^{-jw n T} * (s_k / I_k) / (jw - A_k / I_k) / (tau jw + 1)

with ``T`` the rate-loop period, ``ZOH = (1 - e^{-jwT})/(jwT)`` the hold, ``n`` the command
delay in ticks (the engine's ``CommandPath.delay_samples``), ``s_k`` the torque per unit setpoint
(allocator), ``I_k``, ``A_k`` the inertia and rate damping and ``tau`` the motor lag (thrust
follows ``Omega^2``, so its small-signal lag is ``tau`` too). ``C`` is the controller's
feedback path on the measured rate, as the baselines compute it:

* PX4 (``RateControl``): ``C = F_g (P + I T/(z - 1)) + D F_dg (1 - z^-1)/T``, ``F_g``, ``F_dg``
  the gyro and D-term Butterworth filters, times the yaw-torque low-pass on yaw;
* ArduPilot (``AC_PID``): ``C = F_E (P + I T/(1 - z^-1) + D F_D (1 - z^-1)/T)``, ``F_E``,
  ``F_D`` the error and derivative filters (the target filter is outside the loop).

Linear, so saturation, the integrator freeze and the I-term factor are not in it.
"""

from __future__ import annotations

import numpy as np

from adaptflight.controllers.baseline.filters import Butterworth2, alpha_lowpass
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import Margins, loop_margins

__all__ = ["rate_loop", "rate_loop_margins"]


def _biquad(f: Butterworth2, zi):
    b0, b1, b2, a1, a2 = f.coefficients
    return (b0 + b1 * zi + b2 * zi * zi) / (1 + a1 * zi + a2 * zi * zi)


def _first_order(cutoff: float, T: float, zi):
    a = alpha_lowpass(cutoff, T)
    return a / (1 - (1 - a) * zi)


def _controller(baseline, k: int):
    """``C(z^-1)`` of axis ``k`` as a function of ``zi = z^-1``, and the period."""
    rate = baseline.rate
    T = rate.ts
    if hasattr(rate, "gains"):  # PX4RateControl
        g = rate.gains
        fg = Butterworth2(rate.rate, rate.gyro_cutoff)

        def C(zi):  # P, I and D all act on the filtered rate; D through its first-order filter
            fd = _first_order(rate.dgyro_cutoff, T, zi)
            c = _biquad(fg, zi) * (g["P"][k] + g["I"][k] * T * zi / (1 - zi)
                                   + g["D"][k] * fd * (1 - zi) / T)  # fmt: skip
            if k == 2:
                c = c * _first_order(rate.yaw_torque_cutoff, T, zi)
            return c

        return C, T

    fgyro = rate.gyro_lowpass  # INS_GYRO_FILTER on the measured rate (passes when 0)

    def C(zi):  # APRatePID on the filtered gyro
        fe = _first_order(rate.flt_e[k], T, zi)
        fd = _first_order(rate.flt_d[k], T, zi)
        pid = rate.p[k] + rate.i[k] * T / (1 - zi) + rate.d[k] * fd * (1 - zi) / T
        return _biquad(fgyro, zi) * fe * pid

    return C, T


def rate_loop(baseline, torque_per_unit, *, inertia, damping, tau_motor, axis: int,
              delay_samples: int = 1):  # fmt: skip
    """``L(s)`` (callable on ``s = jw``) of the rate loop of ``axis`` (0 roll, 1 pitch, 2 yaw).

    Parameters
    ----------
    baseline : PX4Multicopter or ArduCopter
    torque_per_unit : array (3,)
        N m per unit setpoint.
    inertia, damping : array (3,)
        kg m^2 and N m s.
    tau_motor : float
        s.
    delay_samples : int
        Command delay, ticks.
    """
    if axis not in (0, 1, 2):
        raise ParameterError(describe("axis", "0, 1 or 2 (roll, pitch, yaw)", axis))
    C, T = _controller(baseline, axis)
    b = float(torque_per_unit[axis]) / float(inertia[axis])
    a = float(damping[axis]) / float(inertia[axis])

    def L(s):
        s = np.asarray(s, complex)
        zi = np.exp(-s * T)
        zoh = np.where(np.abs(s) > 0, (1 - zi) / np.where(np.abs(s) > 0, s * T, 1.0), 1.0)
        plant = b / (s - a) / (tau_motor * s + 1)
        return C(zi) * zoh * np.exp(-s * delay_samples * T) * plant

    return L


def rate_loop_margins(baseline, torque_per_unit, *, inertia, damping, tau_motor,
                      delay_samples: int = 1) -> dict[str, Margins]:  # fmt: skip
    """Margins of the three rate loops (``roll``, ``pitch``, ``yaw``), searched from 0.1 rad/s
    to the Nyquist frequency."""
    nyq = np.pi / baseline.rate.ts
    return {
        name: loop_margins(
            rate_loop(
                baseline,
                torque_per_unit,
                inertia=inertia,
                damping=damping,
                tau_motor=tau_motor,
                axis=k,
                delay_samples=delay_samples,
            ),
            omega_range=(0.1, 0.999 * nyq),
        )  # fmt: skip
        for k, name in enumerate(("roll", "pitch", "yaw"))
    }
