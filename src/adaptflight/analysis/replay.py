"""Shadow-mode replay of an augmentation over logged flight data, and rate-axis identification.

:func:`shadow_replay` runs the adaptive part of an augmentation (observer/predictor, laws,
filter) over logged body rates ``x`` and logged torque setpoints ``u_b`` without closing the
loop: what it would have commanded (``u_a``) and estimated, tick by tick. The vehicle flew
the baseline alone, so ``u_a`` never reached it; large ``u_a`` or prediction errors flag a model
mismatch (or a fault) the augmentation would have acted on.

:func:`identify_rate_axis` fits the rate-axis model of one axis by linear least squares::

    omega[k+1] = a omega[k] + b u[k - d] + c            (d = 0 .. max_delay ticks)

picks the delay ``d`` with the smallest residual, and reports the continuous pole
``p = ln(a)/T`` (1/s), the input gain ``K = b p / (a - 1)`` (rad/s^2 per unit setpoint; ``b/T``
as ``a -> 1``), the delay ``d T`` and 95 % confidence intervals from the LS covariance
(propagated to ``p`` and ``K`` to first order). It refuses to trust the fit, saying why, when
the vehicle was not flying (mean collective thrust under 0.1), the input barely moves (its
standard deviation under 1 % of full scale), the input explains under 10 % of the variance of
the rate increments, the fit is not physical (``K <= 0``, or a pole above +1/s: a multirotor's
rate axis is not open-loop unstable), or the 95 % interval of ``K`` is wider than half of ``K``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["RateAxisFit", "ShadowReplay", "identify_rate_axis", "shadow_replay"]


@dataclass(frozen=True)
class ShadowReplay:
    """``u_a`` (n, 3), prediction errors ``e`` (n, 3), the estimates by name (n, 3 or more)."""

    t: np.ndarray
    u_a: np.ndarray
    e: np.ndarray
    estimates: dict

    def summary(self) -> dict:
        """Per axis: RMS and peak ``u_a`` and peak ``|e|``; final estimates."""
        return {
            "u_a_rms": np.sqrt(np.mean(self.u_a**2, axis=0)).tolist(),
            "u_a_peak": np.abs(self.u_a).max(axis=0).tolist(),
            "e_peak_rad_s": np.abs(self.e).max(axis=0).tolist(),
            "final": {k: v[-1].tolist() for k, v in self.estimates.items()},
        }


def shadow_replay(adaptive, t, rates, u_b, input_model=None) -> ShadowReplay:
    """Run ``adaptive`` (``step(state, u_b, x)``, e.g. an ``AxisWise`` of three parts) over the
    logged signals (``rates``, ``u_b``: (n, 3)); ``input_model`` (e.g. ``ActuatorModel``) maps
    ``u_b`` to the ``g_b`` the design uses, as in the closed loop."""
    rates = np.asarray(rates, float)
    u_b = np.asarray(u_b, float)
    if rates.shape != u_b.shape or rates.ndim != 2:
        raise ParameterError(
            describe("rates, u_b", "two arrays of one shape (n, 3)", (rates.shape, u_b.shape))
        )
    st = adaptive.init(1)
    im = input_model.init(1) if input_model is not None else None
    n = rates.shape[0]
    ua = np.zeros_like(rates)
    e = np.zeros_like(rates)
    est: dict[str, list] = {}
    for k in range(n):
        g = u_b[k : k + 1]
        if input_model is not None:
            im, g = input_model.step(im, g)
        st, u, ex = adaptive.step(st, g, rates[k : k + 1])
        ua[k] = u[0]
        e[k] = ex.get("e", np.zeros((1, 3)))[0]
        for name, v in ex.items():
            if name not in ("e", "x_hat") and np.ndim(v) == 2:
                est.setdefault(name, []).append(np.asarray(v[0], float))
    return ShadowReplay(np.asarray(t), ua, e, {k: np.array(v) for k, v in est.items()})


@dataclass(frozen=True)
class RateAxisFit:
    """Least-squares rate-axis model of one axis (module docstring); ``*_ci`` are 95 %
    half-widths; ``trustworthy`` and ``reason`` say whether the log excited it enough."""

    axis: str
    rate: int
    delay_ticks: int
    a: float
    b: float
    c: float
    pole: float
    pole_ci: float
    gain: float
    gain_ci: float
    residual_rms: float
    input_std: float
    n_samples: int
    trustworthy: bool
    reason: str

    @property
    def delay(self) -> float:
        return self.delay_ticks / self.rate

    def as_dict(self) -> dict:
        return {
            "axis": self.axis, "rate_hz": self.rate, "delay_s": self.delay,
            "pole_1_s": self.pole, "pole_ci_1_s": self.pole_ci,
            "gain_rad_s2_per_unit": self.gain, "gain_ci": self.gain_ci,
            "residual_rms_rad_s": self.residual_rms, "input_std": self.input_std,
            "n_samples": self.n_samples, "trustworthy": self.trustworthy, "reason": self.reason,
        }  # fmt: skip


def identify_rate_axis(
    rates, u, rate: int, axis: int = 0, max_delay: int = 5, thrust=None
) -> RateAxisFit:
    """Fit ``omega[k+1] = a omega[k] + b u[k-d] + c`` on axis ``axis`` of ``rates`` / ``u``
    ((n, 3) or (n,)), sampled at ``rate`` Hz; ``d`` in ``0..max_delay``; ``thrust`` (n,), if
    given, tells whether the vehicle was flying."""
    w = np.asarray(rates, float)
    x = np.asarray(u, float)
    if w.ndim == 2:
        w, x = w[:, axis], x[:, axis]
    if w.shape != x.shape or w.ndim != 1:
        raise ParameterError(describe("rates, u", "two series of one length", (w.shape, x.shape)))
    if not (isinstance(max_delay, int) and 0 <= max_delay <= 100):
        raise ParameterError(describe("max_delay", "an integer in [0, 100] ticks", max_delay))
    n = w.size - 1 - max_delay
    if n < 20:
        raise ParameterError(describe("rates", f"at least {21 + max_delay} samples", w.size))
    T = 1.0 / rate
    best = None
    for d in range(max_delay + 1):
        k = np.arange(max_delay, w.size - 1)
        X = np.stack([w[k], x[k - d], np.ones(k.size)], 1)
        y = w[k + 1]
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        r = y - X @ coef
        if best is None or r @ r < best[2] @ best[2]:
            best = (d, coef, r, X)
    d, (a, b, c), r, X = best
    dof = max(1, X.shape[0] - 3)
    s2 = float(r @ r) / dof
    with np.errstate(all="ignore"):
        cov = s2 * np.linalg.pinv(X.T @ X)
    sa, sb = math.sqrt(max(cov[0, 0], 0)), math.sqrt(max(cov[1, 1], 0))
    if 0 < a < 1 - 1e-9 or a > 1 + 1e-9:
        pole = math.log(a) / T if a > 0 else math.nan
        g = pole / (a - 1)
        gain = b * g
        # first order: dK = g db + b (dg/da) da
        dgda = (1 / (a * T) * (a - 1) - pole) / (a - 1) ** 2
        gain_ci = 1.96 * math.hypot(g * sb, b * dgda * sa)
    else:
        pole, gain, gain_ci = 0.0, b / T, 1.96 * sb / T
    pole_ci = 1.96 * sa / (abs(a) * T) if a > 0 else math.inf
    u_std = float(np.std(x))
    dw = np.diff(w)[max_delay:]
    explained = float(np.var(b * X[:, 1]) / max(np.var(dw), 1e-300))
    flying = None if thrust is None else float(np.mean(thrust))
    if flying is not None and flying < 0.1:
        ok, why = False, f"the vehicle was not flying (mean collective thrust {flying:.2g} < 0.1)"
    elif u_std < 0.01:
        ok, why = False, f"the input barely moves (std {u_std:.2g} < 0.01 of full scale)"
    elif explained < 0.1:
        ok, why = False, f"the input explains {100 * explained:.2g} % (< 10 %) of the rate changes"
    elif not (gain > 0 and pole < 1.0):
        ok, why = False, f"not physical: gain {gain:.3g} (must be > 0), pole {pole:.3g} 1/s (< 1)"
    elif not (abs(gain) > 0 and gain_ci < 0.5 * abs(gain)):
        ok, why = (
            False,
            f"the gain's 95 % interval ({gain_ci:.3g}) exceeds half the gain ({gain:.3g})",
        )
    else:
        ok, why = True, "excited enough: the gain's 95 % interval is under half the gain"
    return RateAxisFit(
        axis="xyz"[axis] if w.ndim == 1 and np.ndim(rates) == 2 else str(axis), rate=int(rate),
        delay_ticks=int(d), a=float(a), b=float(b), c=float(c), pole=float(pole),
        pole_ci=float(pole_ci), gain=float(gain), gain_ci=float(gain_ci),
        residual_rms=float(np.sqrt(np.mean(r * r))), input_std=u_std, n_samples=int(X.shape[0]),
        trustworthy=ok, reason=why,
    )  # fmt: skip
