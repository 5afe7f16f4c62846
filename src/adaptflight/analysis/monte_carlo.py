"""Monte Carlo robustness of the nominal cascade (thesis Sec. 12.3.3, Tables 12.6-12.13).

For every sample of ``(I, A, tau, K_T)`` (``lambda = K_T/E[K_T]``, ``n = 1``): the margins of the
inner and outer loops (vectorised over samples, exact delays), and the 5 % settling time and
overshoot of a unit step of the inner (rate) loop and of the outer (angle) loop, simulated as one
batch on the sampled-data engine. The thesis states neither the sample count, nor the seed, nor the
distribution of ``tau``: see :class:`~adaptflight.plants.UncertaintyModel` for ours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline import (
    THESIS_INNER_GAINS,
    THESIS_OUTER_GAINS,
    CascadeAxisController,
    RateController,
)
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import as_tf_siso, loop_margins_batch
from adaptflight.plants.quadrotor import PitchAxisPlant, nominal_params
from adaptflight.plants.uncertainty import UncertaintyModel
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig, simulate
from adaptflight.sim.metrics import overshoot, settling_time

__all__ = ["MonteCarloMargins", "monte_carlo_margins"]

_AX = {"x": 0, "y": 1, "z": 2}


def _horner(coef: np.ndarray, idx: np.ndarray, s: np.ndarray) -> np.ndarray:
    out = np.zeros(s.shape, complex)
    for k in range(coef.shape[1]):
        out = out * s + coef[idx, k]
    return out


@dataclass(frozen=True)
class MonteCarloMargins:
    """Per-sample results, arrays of shape ``(n,)``.

    Attributes
    ----------
    samples : dict
        ``inertia``, ``damping``, ``tau_motor``, ``effectiveness`` of the analysed axis.
    inner, outer : dict
        ``g_m``, ``phi_m`` (deg), ``tau_m`` (s), ``settling_time`` (s), ``overshoot`` (%).
    seed, axis, loop_delay : metadata
    """

    samples: dict
    inner: dict
    outer: dict
    seed: int
    axis: str
    loop_delay: float

    def table(self, loop: str = "inner") -> dict[str, dict[str, float]]:
        """Mean, std, min and max of every column (Tables 12.6, 12.7, 12.10, 12.11)."""
        data = {"inner": self.inner, "outer": self.outer}[loop]
        return {
            stat: {k: float(fn(v)) for k, v in data.items()}
            for stat, fn in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max))
        }

    def extremes(self, loop: str = "inner") -> dict[str, dict[str, float]]:
        """Parameters and margins of the samples with minimum ``phi_m`` and minimum ``g_m``
        (Tables 12.8, 12.9, 12.12, 12.13)."""
        data = {"inner": self.inner, "outer": self.outer}[loop]
        out = {}
        for key, col in (("min phi_m", "phi_m"), ("min g_m", "g_m")):
            i = int(np.argmin(data[col]))
            out[key] = {
                **{k: float(v[i]) for k, v in self.samples.items()},
                **{k: float(data[k][i]) for k in ("g_m", "phi_m", "tau_m")},
            }
        return out


def monte_carlo_margins(
    n: int = 2000,
    *,
    seed: int = 0,
    axis: str = "y",
    model: UncertaintyModel | None = None,
    loop_delay: float = 0.03,
    outer_delay: float = 0.005,
    step_time: float = 10.0,
) -> MonteCarloMargins:
    """Monte Carlo margins and step metrics of the nominal cascade on one axis.

    Parameters
    ----------
    n : int
        Number of samples.
    seed : int
        Seed of the ``numpy.random.Generator`` that draws them.
    axis : str
        'x', 'y' (Tables 12.6-12.9) or 'z' (Tables 12.10-12.13).
    model : UncertaintyModel, optional
    loop_delay, outer_delay : float
        Pure inner-loop delay and outer ZOH delay, s. The default 0.03 s (three samples) is the
        delay with which the means of Tables 12.6, 12.7, 12.10 and 12.11 reproduce, and the one the
        worst case of Table 12.8 needs; the nominal Table 12.4 needs 0.02 s (docs/reproduction.md).
    step_time : float
        Duration of the step simulations, s.
    """
    if axis not in _AX:
        raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", axis))
    if not (isinstance(n, int) and n >= 2):
        raise ParameterError(describe("n", "an integer >= 2", n))
    k = _AX[axis]
    model = model or UncertaintyModel()
    draw = model.sample(np.random.default_rng(seed), n)
    inertia, damping = draw["inertia"][:, k], draw["damping"][:, k]
    tau, lam = draw["tau_motor"], draw["k_thrust_ratio"]
    samples = {"inertia": inertia, "damping": damping, "tau_motor": tau, "effectiveness": lam}

    ni, di = as_tf_siso(THESIS_INNER_GAINS[axis].transfer_function())
    no, do = as_tf_siso(THESIS_OUTER_GAINS[axis].transfer_function())
    K = 1.0 / inertia
    num = (lam * K)[:, None] * ni[None, :]
    den = np.stack(
        [
            np.polymul(np.polymul(di, [t, 1.0]), [1.0, -kk * a])
            for t, kk, a in zip(tau, K, damping, strict=True)
        ]
    )
    num = np.pad(num, ((0, 0), (den.shape[1] - num.shape[1], 0)))
    inner = loop_margins_batch((num, den), delay=loop_delay)

    def outer_fn(idx, s):
        li = _horner(num, idx, s) / _horner(den, idx, s) * np.exp(-s * loop_delay)
        return np.polyval(no, s) / np.polyval(do, s) * li / (1 + li) / s * np.exp(-s * outer_delay)

    outer = loop_margins_batch(outer_fn, n_loops=n, omega_range=(1e-3, 1e4))

    p = nominal_params()
    plant = PitchAxisPlant(
        params=p, axis=axis, inertia=inertia, damping=damping, tau_motor=tau, effectiveness=lam
    )
    cfg = SimConfig(t_end=step_time, log=("y",))
    rate = simulate(
        Loop(
            plant=plant,
            controller=RateController(gains=THESIS_INNER_GAINS[axis]),
            reference=Step(amplitude=1.0),
        ),
        cfg,
        n_runs=n,
    )
    ang = simulate(
        Loop(
            plant=plant,
            controller=CascadeAxisController(
                outer=THESIS_OUTER_GAINS[axis], inner=THESIS_INNER_GAINS[axis], u_sat=None
            ),
            reference=Step(amplitude=1.0),
        ),
        cfg,
        n_runs=n,
    )

    def cols(m, res, ch):
        y = res["y"][:, :, ch]
        return {
            "g_m": m.gain_margin,
            "phi_m": m.phase_margin_deg,
            "tau_m": m.delay_margin,
            "settling_time": settling_time(res.t, y, final=1.0),
            "overshoot": overshoot(y, final=1.0),
        }

    return MonteCarloMargins(
        samples=samples,
        inner=cols(inner, rate, 1),
        outer=cols(outer, ang, 0),
        seed=seed,
        axis=axis,
        loop_delay=loop_delay,
    )
