"""Stability of an adaptive law *as sampled* at its controller period.

The laws are integrated by forward Euler at ``ts``; a gain that is fine in continuous time can
make the sampled law unstable (the estimate then jumps between its projection bounds every
tick). For the channel of an estimate whose regressor is a constant (the ``sigma`` of the L1 and
MRAC designs), the linearisation about a fixed operating point is exact: with the state frozen,
the prediction error and the estimate error obey one linear recursion per tick::

    e_{k+1}     = Phi e_k + Gamma_d B d_k           (the predictor/observer, exact ZOH)
    d_{k+1}     = d_k - ts gamma c^2 (P B)^T e_k    (the forward-Euler law, regressor c)

whose spectral radius decides the sampled law's stability; :func:`check_design` reports it, the
largest stable gain and the rate a given gain needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "DesignCheck",
    "LawCheck",
    "check_design",
    "regressor_peaks",
    "sampled_radius",
    "tick_spectral_radius",
]


def tick_spectral_radius(Phi, GamB, PB, ts: float, gain: float, implicit: bool = False) -> float:
    """Spectral radius of the per-tick recursion above (``gain = gamma c^2``).

    ``implicit``: the law of ``AugmentedL1(law_integrator="implicit")``, whose error is the
    step's end value ``s = PB . X0 / (1 + ts gain PB . GamB)`` with ``X0 = Phi e + GamB d``;
    then ``d+ = d - ts gain s`` and ``e+ = X0 - ts gain s GamB``."""
    n = Phi.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = Phi
    M[:n, n] = GamB
    if not implicit:
        M[n, :n] = -ts * gain * PB
        M[n, n] = 1.0
        return float(np.max(np.abs(np.linalg.eigvals(M))))
    X0 = M[:n].copy()  # rows of X0 in terms of (e, d)
    srow = (PB @ X0) / (1.0 + ts * gain * float(PB @ GamB))
    M[:n] = X0 - ts * gain * np.outer(GamB, srow)
    M[n] = np.eye(n + 1)[n] - ts * gain * srow
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _largest_stable(Phi, GamB, PB, ts: float, implicit: bool = False) -> float:
    lo, hi = 0.0, 1.0
    while tick_spectral_radius(Phi, GamB, PB, ts, hi, implicit) < 1.0 and hi < 1e15:
        lo, hi = hi, hi * 4.0
    if hi >= 1e15:
        return math.inf
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if tick_spectral_radius(Phi, GamB, PB, ts, mid, implicit) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


@dataclass(frozen=True)
class LawCheck:
    """One constant-regressor channel: its gain, the spectral radius per tick, the largest gain
    that is stable at this ``ts`` and the rate the present gain needs (Hz, ``inf`` if none)."""

    part: str
    channel: str
    gain: float
    spectral_radius: float
    max_stable_gain: float
    ts: float
    rate_needed_hz: float

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


@dataclass(frozen=True)
class DesignCheck:
    """Result of :func:`check_design`: ``passed`` and the checks of every channel."""

    laws: tuple[LawCheck, ...] = field(default_factory=tuple)

    @property
    def passed(self) -> bool:
        return all(c.stable for c in self.laws)

    def describe(self) -> str:
        lines = []
        for c in self.laws:
            state = "stable" if c.stable else "UNSTABLE"
            lines.append(
                f"{c.part} {c.channel}: gain {c.gain:.4g}, spectral radius per tick "
                f"{c.spectral_radius:.3f} ({state} at {1 / c.ts:g} Hz; largest stable gain "
                f"{c.max_stable_gain:.4g}; the gain needs >= {c.rate_needed_hz:.4g} Hz)"
            )
        return "\n".join(lines) or "no constant-regressor law channel to check"


def _rate_needed(pred_of_ts, gain: float, ts0: float, implicit: bool = False) -> float:
    """Smallest rate (Hz, on a doubling then bisection grid) at which ``gain`` is stable."""
    ts = ts0
    for _ in range(40):
        if tick_spectral_radius(*pred_of_ts(ts), ts, gain, implicit) < 1.0:
            break
        ts /= 2.0
    else:
        return float("inf")
    lo, hi = ts, ts * 2.0  # stable at lo, maybe not at hi
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if tick_spectral_radius(*pred_of_ts(mid), mid, gain, implicit) < 1.0:
            lo = mid
        else:
            hi = mid
    return 1.0 / lo


def _channels(part, name: str, peaks: dict | None = None):
    """(channel, gain, predictor(ts) -> (Phi, GamB, PB)) of the constant-regressor channels, and
    with ``peaks`` (regressor magnitudes seen in a run) the signal-dependent ones at them."""
    from adaptflight.controllers import AugmentedL1, AugmentedMRAC
    from adaptflight.controllers.augment.predictor import affine_coefficients, validated_predictor

    if isinstance(part, AugmentedL1):
        law = part._m["law"]
        N = part._m["n"] + 3
        G = law.gain_diagonal(N)
        pred = lambda ts, p=part: _pred(validated_predictor(p.A, p.B, p.L, p.Q, ts))  # noqa: E731
        yield "sigma", float(G[N - 1]), pred
        if peaks:  # [omega, lambda, theta..., sigma] with regressors [u_a, u_b, x..., 1]
            n = N - 3
            for i, (label, key, j) in enumerate(
                [("omega (regressor u_a)", "u_a", 0), ("lambda (regressor u_b)", "u_b", 0)]
                + [(f"theta[{k}] (regressor x[{k}])", "x", k) for k in range(n)]
            ):
                peak = np.atleast_1d(peaks.get(key, [0.0]))
                if j < peak.size and peak[j] > 0:
                    yield f"{label} at |{key}| = {peak[j]:.3g}", float(G[i] * peak[j] ** 2), pred
    elif isinstance(part, AugmentedMRAC):
        n = part._m["n"]
        mc = affine_coefficients(part.psi, n)
        if mc is None:  # a nonlinear regressor: no exact constant channel to check
            return
        M, c = mc
        law = part.theta_law
        N = M.shape[0]
        G = law.gain_diagonal(N)
        pred = lambda ts, p=part: _pred(validated_predictor(p.A, p.B, p.L, p.Q, ts, "observer"))  # noqa: E731
        for i in range(N):
            if not M[i].any() and c[i] != 0:
                yield f"theta[{i}] (constant regressor {c[i]:g})", float(G[i] * c[i] ** 2), pred
            elif peaks and M[i].any():  # psi_i = M_i x + c_i at the run's largest |x|
                xp = np.atleast_1d(peaks.get("x", np.zeros(n)))[:n]
                psi = float(np.abs(M[i]) @ np.abs(xp) + abs(c[i]))
                if psi > 0:
                    yield (f"theta[{i}] at |psi| = {psi:.3g}", float(G[i] * psi**2), pred)
        lam = part.lambda_law
        ub = float(np.max(np.atleast_1d(peaks.get("u_b", [0.0])))) if peaks else 0.0
        if ub > 0 and lam.gain is None and lam.run_gamma is None:
            g = float(lam.gain_diagonal(1)[0])
            yield f"lambda at |u_b| = {ub:.3g}", float(g * ub**2), pred


def _pred(m: dict):
    Phi = m["PhiT"].T
    GamB = (m["GamT"].T @ m["B"])[:, 0]
    return Phi, GamB, m["PB"][:, 0]


def regressor_peaks(controller, result, run: int = 0) -> list[dict]:
    """Peak magnitudes of the signal regressors an adaptive part saw in ``result`` (per part:
    ``u_a``, ``u_b`` and ``x`` per state), for :func:`check_design`'s signal-dependent channels:
    their per-tick gain is ``Gamma psi^2`` at the operating point, so the check is the
    linearisation at the run's largest excursion."""
    from adaptflight.controllers import Augmented

    if not isinstance(controller, Augmented):
        return []
    x = np.asarray(controller.state_of(result["y_meas"][run]))
    out = {"x": np.nanmax(np.abs(x), axis=0)}
    for key in ("u_a", "u_b"):
        if key in result.signals:
            out[key] = np.nanmax(np.abs(result[key][run]), axis=0)
    return [out]


def _adaptive_parts(controller) -> list:
    """The adaptive parts of ``controller`` (an ``Allocated`` around an ``Augmented``, an
    ``Augmented``, an ``AxisWise`` or a single part)."""
    from adaptflight.controllers import Allocated, Augmented, AxisWise

    if isinstance(controller, Allocated):  # an autopilot's allocation around the augmentation
        controller = controller.controller
    part = controller.adaptive if isinstance(controller, Augmented) else controller
    return list(part.parts) if isinstance(part, AxisWise) else [part]


def check_design(controller, peaks: list[dict] | None = None) -> DesignCheck:
    """Sampled-law stability of every constant-regressor channel of ``controller`` (an
    ``Augmented``, an ``AxisWise`` or an adaptive part) at its own ``ts``; with ``peaks``
    (:func:`regressor_peaks` of a run) also of the signal-dependent channels of the L1 schemes
    at the run's largest regressor values."""
    parts = _adaptive_parts(controller)
    out = []
    for i, p in enumerate(parts):
        label = f"{type(p).__name__}" + (f"[axis {i}]" if len(parts) > 1 else "")
        pk = peaks[i] if peaks and i < len(peaks) and len(parts) == 1 else None
        imp = getattr(p, "law_integrator", "euler") == "implicit"
        for channel, gain, pred in _channels(p, label, pk):
            ts = float(getattr(p, "law_ts", p.ts))  # the law's own step (law_substeps)
            Phi, GamB, PB = pred(ts)
            rho = tick_spectral_radius(Phi, GamB, PB, ts, gain, imp)
            out.append(
                LawCheck(
                    label,
                    channel,
                    gain,
                    rho,
                    _largest_stable(Phi, GamB, PB, ts, imp),
                    ts,
                    _rate_needed(pred, gain, ts, imp),
                )  # fmt: skip
            )
    return DesignCheck(tuple(out))


def sampled_radius(controller) -> float:
    """The largest per-tick spectral radius over the constant-regressor channels (no bisection:
    the cheap form of :func:`check_design` for tuning constraints; < 1 is stable). ``0`` when
    there is no such channel."""
    parts = _adaptive_parts(controller)
    rho = 0.0
    for p in parts:
        imp = getattr(p, "law_integrator", "euler") == "implicit"
        for _channel, gain, pred in _channels(p, ""):
            ts = float(getattr(p, "law_ts", p.ts))
            Phi, GamB, PB = pred(ts)
            rho = max(rho, tick_spectral_radius(Phi, GamB, PB, ts, gain, imp))
    return rho
