"""The library's own examples of Part II as scenarios: the parameter drift of Sec. 6.1 (Figs.
6.1-6.3) and hedging against a limited actuator (Sec. 6.4).

``example = "drift"`` (Sec. 6.1, spec part 2 Sec. 6.1): ``x' = -0.1 x + tau``, an unmodelled
actuator ``tau = 0.5/(s + 0.5) u``, the reference model ``x_n' = -x_n + r``, ``r = 1``,
``u = -theta_hat x + r``, ``theta_hat' = -Gamma x e P`` (``P = 1/2``), 100 s at 100 Hz, with an
optional sigma-, e- or optimal modification (Eq. (6.9), (6.11)). Small ``Gamma`` converges; large
``Gamma`` makes the estimate burst (the drift the modifications bound).

``example = "hedging"`` (Sec. 6.4): the plant ``x' = A x + B Lambda (u_act + theta^T x)``,
``A = [[0, 1], [-4, -2.8]]``, ``B = [0, 1]^T``, ``theta = (1.5, -0.7)``, behind an actuator that
saturates at ``|u| <= 3`` or is rate limited to ``5 /s`` (:class:`~adaptflight.plants.
ActuatorLimits`); a +-1.5 square-wave command of period 10 s asks for more than the actuator
delivers. Schemes at 100 Hz, Gamma = 5: DirectMRAC (``Lambda = 1``, ``A_n = A``, ``K_r = 4``),
AugmentedMRAC and AugmentedL1 (``Lambda = 0.6``) on a PI baseline ``4 (s + 1)/s`` of ``x_1``.
Hedged, the reference model or the observer / predictor gets the modelled actuator's
deficiency (:class:`~adaptflight.laws.ControlDeficiencyHedge`, the exact actuator model);
unhedged, the laws learn the actuator's shortfall as uncertainty and the estimates drift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.outcome import CaseRun, refuse_controller
from adaptflight.validate import integer, number, one_of

__all__ = [
    "HEDGE_A",
    "HEDGE_B",
    "HEDGE_THETA",
    "LawExample",
    "LawExampleScenario",
    "law_example_controller",
    "run_law_example",
]

HEDGE_A = np.array([[0.0, 1.0], [-4.0, -2.8]])
HEDGE_B = np.array([[0.0], [1.0]])
HEDGE_THETA = np.array([1.5, -0.7])
_ACTUATORS = {"saturation": {"saturation": 3.0}, "rate": {"rate_limit": 5.0}}
_MODS = ("none", "sigma", "e", "optimal")


@dataclass(frozen=True, kw_only=True)
class LawExampleScenario:
    """Parameters
    ----------
    example : {"drift", "hedging"}
    gamma : float, optional
        Adaptation gain (default 0.1 for drift, 5 for hedging).
    modification : {"none", "sigma", "e", "optimal"}
        Drift example: the robustness modification, with ``sigma``.
    sigma : float
        Its weight.
    scheme : {"direct", "aug_mrac", "aug_l1"}
        Hedging example: the scheme.
    actuator : {"saturation", "rate"}
        Hedging example: the actuator's limit.
    hedged : bool
        Hedging example: the hedge on or off.
    t_end : float, optional
        s (default 100 for drift, 40 for hedging).
    rate : int
        Controller and plant rate, Hz (100: the thesis's).
    """

    example: str = "drift"
    gamma: float | None = None
    modification: str = "none"
    sigma: float = 1.0
    scheme: str = "direct"
    actuator: str = "saturation"
    hedged: bool = True
    t_end: float | None = None
    rate: int = 100

    def __post_init__(self):
        one_of("example", self.example, ("drift", "hedging"))
        one_of("modification", self.modification, _MODS)
        one_of("scheme", self.scheme, ("direct", "aug_mrac", "aug_l1"))
        one_of("actuator", self.actuator, tuple(_ACTUATORS))
        one_of("hedged", self.hedged, (True, False))
        if self.gamma is not None:
            number("gamma", self.gamma, lo=0.0, lo_open=True, hi=1e6)
        number("sigma", self.sigma, lo=0.0, lo_open=True, hi=1e6)
        if self.t_end is not None:
            number("t_end", self.t_end, lo=0.0, lo_open=True, hi=10_000.0, unit="s")
        integer("rate", self.rate, lo=10, hi=100_000)
        if self.example == "hedging" and self.modification != "none":
            raise ParameterError(
                describe("modification", "'none' for the hedging example", self.modification)
            )

    @property
    def duration(self) -> float:
        if self.t_end is not None:
            return self.t_end
        return 100.0 if self.example == "drift" else 40.0

    @property
    def adaptation_gain(self) -> float:
        if self.gamma is not None:
            return self.gamma
        return 0.1 if self.example == "drift" else 5.0

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    log_channels = 24

    def log_ticks(self) -> float:
        return self.duration * self.rate

    def case_controller(self, design=None):
        return law_example_controller(self)

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        return {"scenario.rate": self.rate * factor}  # one rate for the whole loop

    def case_run(self, design=None, controller=None) -> CaseRun:
        refuse_controller(controller, "a law example")
        out = run_law_example(self)
        return CaseRun(dict(out.metrics), out.result, (out.result.status,))


@dataclass(frozen=True)
class LawExample:
    """The run (``result``), the true parameter of its estimate and the metrics."""

    result: object
    truth: np.ndarray
    metrics: dict


def _parts(sc: LawExampleScenario):
    """``(plant, controller, reference, truth)`` of the example."""
    import control

    from adaptflight.controllers import (
        Augmented,
        AugmentedL1,
        AugmentedMRAC,
        DirectMRAC,
        LinearBaseline,
    )
    from adaptflight.laws import (
        AdaptiveLaw,
        BallProjection,
        ControlDeficiencyHedge,
        EModification,
        IntervalProjection,
        OptimalModification,
        SigmaModification,
    )
    from adaptflight.plants import ActuatorLimits, LTIPlant

    ts, g = 1.0 / sc.rate, sc.adaptation_gain
    if sc.example == "drift":
        mods = {
            "none": (),
            "sigma": (SigmaModification(sigma=sc.sigma),),
            "e": (EModification(sigma=sc.sigma),),
            "optimal": (OptimalModification(sigma=sc.sigma, A_n=[[-1.0]], B=[[1.0]]),),
        }[sc.modification]
        plant = LTIPlant(A=[[-0.1, 1.0], [0.0, -0.5]], B=[[0.0], [0.5]], C=[[1.0, 0.0]],
                         E=np.zeros((2, 1)))  # fmt: skip
        ctrl = DirectMRAC(A_n=[[-1.0]], B=[[1.0]], K_r=[[1.0]], kr0=[[1.0]], ts=ts,
                          theta_law=AdaptiveLaw(gamma=g, modifications=mods))  # fmt: skip
        # the matched ideal with the actuator ignored: theta = (a_n - a)/b = 0.9
        return plant, ctrl, np.ones_like, np.array([0.9])
    act = _ACTUATORS[sc.actuator]
    lam = 1.0 if sc.scheme == "direct" else 0.6
    A, B, th = HEDGE_A, HEDGE_B, HEDGE_THETA
    plant = ActuatorLimits(plant=LTIPlant(A=A, B=B, C=np.eye(2), theta=th, Lambda=lam), **act)
    hedge = ControlDeficiencyHedge(ts=ts, **act) if sc.hedged else None
    if sc.scheme == "direct":
        ctrl = DirectMRAC(A_n=A, B=B, K_r=[[4.0]], theta_law=AdaptiveLaw(gamma=g),
                          kr0=[[4.0]], ts=ts, hedge=hedge)  # fmt: skip
        truth = th
    else:
        base = LinearBaseline(R=control.tf([4.0, 4.0], [1.0, 0.0]), C=[[1.0, 0.0]], ts=ts)
        if sc.scheme == "aug_mrac":
            ad = AugmentedMRAC(
                A=A, B=B, ts=ts, hedge=hedge,
                theta_law=AdaptiveLaw(gamma=g, projection=BallProjection(radius=20.0)),
                lambda_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-2.0,
                                                                                high=0.9)),
            )  # fmt: skip
            truth = th
        else:
            ad = AugmentedL1(A=A, B=B, K=20.0, gammas=(g,) * 4, ts=ts, omega_bounds=(0.2, 2.0),
                             lambda_bounds=(-2.0, 2.0), theta_bounds=(-20.0, 20.0),
                             sigma_bound=20.0, hedge=hedge)  # fmt: skip
            truth = lam * th
        ctrl = Augmented(baseline=base, adaptive=ad)

    def ref(t):
        return 1.5 * np.sign(np.sin(2 * np.pi * t / 10.0))

    return plant, ctrl, ref, truth


def law_example_controller(sc: LawExampleScenario):
    """The controller the example flies."""
    return _parts(sc)[1]


def run_law_example(sc: LawExampleScenario) -> LawExample:
    """Run the example; metrics: drift -- ``final_theta``, ``max_abs_theta``,
    ``final_error_abs``; hedging -- ``final_param_error``, ``max_param_error`` (the norm of
    ``theta_hat - theta``) and ``max_tracking_error`` (``|x_1 - r|``)."""
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    plant, ctrl, ref, truth = _parts(sc)
    loop = Loop(plant=plant, controller=ctrl, reference=ref, command=CommandPath(delay_samples=0))
    res = simulate(loop, SimConfig(t_end=sc.duration, controller_rate=sc.rate,
                                   plant_rate=sc.rate))  # fmt: skip
    th = res["theta"][0]
    if sc.example == "drift":
        met = {
            "final_theta": float(th[-1, 0]),
            "max_abs_theta": float(np.abs(th).max()),
            "final_error_abs": float(abs(res["e"][0, -1, 0])),
        }
    else:
        err = np.linalg.norm(th - truth, axis=1)
        met = {
            "final_param_error": float(err[-1]),
            "max_param_error": float(err.max()),
            "max_tracking_error": float(np.abs(res["y"][0, :, 0] - res["r"][0, :, 0]).max()),
        }
    return LawExample(res, truth, met)
