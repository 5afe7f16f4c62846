"""The Ch. 14 experiments replayed on a simulated pitch rig (only pitch free, Sec. 14.1).

Throttle model (Eq. (14.1)-(14.6)): ``Omega = m_th (T_h + d) + q_th`` with a software offset ``d``
(%) on one motor; its thrust is ``gamma^2`` of the hover thrust,
``gamma = Omega/Omega_0``. ``m_th``, ``q_th`` are not given [A]: 6.063 rad/s per % and 78.86 rad/s
are inferred from ``Omega_0 = 387.84`` rad/s, ``T_h = 50.96 %`` and the printed example ``d = -12``
-> 34 % thrust loss (spec part 4 Sec. 11).

On the pitch axis the offset on motor ``i`` (lever ``x_i = +-b/sqrt 2``) is a moment step
``-(1 - gamma^2) x_i m g / 4`` plus, from the slope of thrust in throttle (proportional to
``Omega``), a moment-gain factor ``1 - (1 - gamma)/4`` while it is on. Experiments [T; the
durations and the period A]:

* ``steady`` (E1): ``Theta_ref = 0``; ``d = -12 %`` on motor 2 from 10 s to 30 s; 40 s.
* ``pulse`` (E2): 28 deg pulse wave (period 10 s, 50 %, prefiltered); ``d`` from 24 s on; 48 s.

L1 settings of Sec. 14.2 (Eq. (14.7)-(14.11)): ``K = 0.7``, ``L = -125``, ``eps = 0.9``, every
``Gamma = 1e5``, bounds ``alpha1, alpha2 in [-0.2, 0.2]``, ``lambda in [0.8, 1.2]``,
``sigma in [-0.4, 0.4]``. The rig's own nominal controller is not given [A]: the thesis cascade.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers import AugmentedL1
from adaptflight.errors import ParameterError, describe
from adaptflight.plants.quadrotor import nominal_params
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.outcome import CaseRun, refuse_controller
from adaptflight.scenarios.pitch_designs import PitchDesign, adaptive_part, pitch_controller
from adaptflight.signals import DisturbanceStep, ParameterChange, PulseWave, Step
from adaptflight.sim import CommandPath, Loop, SimConfig, SimResult, simulate
from adaptflight.validate import integer, number, on_grid, one_of, positive

__all__ = ["RIG_L1", "RigOutcome", "RigScenario", "ThrottleModel", "rig_l1", "run_rig"]


@dataclass(frozen=True, kw_only=True)
class ThrottleModel:
    """``Omega = m_th (T% + d) + q_th`` (Eq. (14.1)); rad/s, %."""

    m_th: float = 6.063
    q_th: float = 78.86
    omega0: float = 387.84

    def __post_init__(self):
        for name in ("m_th", "q_th", "omega0"):
            positive(name, getattr(self, name))

    @property
    def hover_throttle(self) -> float:
        """``T_h = (Omega_0 - q_th)/m_th``, % (Eq. (14.3))."""
        return (self.omega0 - self.q_th) / self.m_th

    def gamma(self, d: float) -> float:
        """``gamma = Omega/Omega_0`` at hover with offset ``d`` % (Eq. (14.5)-(14.6))."""
        om = self.m_th * (self.hover_throttle + d) + self.q_th
        if om < 0:
            raise ParameterError(describe("d", "an offset keeping Omega >= 0", d))
        return om / self.omega0


#: The L1 settings of Sec. 14.2 (Eq. (14.7)-(14.11)) on the nominal design model.
RIG_L1 = PitchDesign(
    scheme="l1",
    K=0.7,
    L=-125.0,
    gammas=(1e5,) * 5,
    lambda_bounds=(0.8, 1.2),
    alpha1_bounds=(-0.2, 0.2),
    alpha2_bounds=(-0.2, 0.2),
    sigma_bound=0.4,
)


def rig_l1() -> AugmentedL1:
    """The adaptive part of :data:`RIG_L1` alone."""
    return adaptive_part(RIG_L1)


@dataclass(frozen=True, kw_only=True)
class RigScenario:
    """Parameters
    ----------
    experiment : {"steady", "pulse"}
    adaptive : bool
    d : float
        Throttle offset, % (-12).
    motor : int
        Motor with the offset (2).
    t_on, t_off, t_end : float or None
        Offset on ``[t_on, t_off)`` (``t_off`` None: to the end), duration; defaults per
        experiment (see the module notes).
    amplitude_deg : float
        Pulse amplitude (28).
    law_substeps : int
        Sub-steps of the L1 predictor and laws per 10 ms period (1: the thesis's sampled law).
    """

    experiment: str = "steady"
    adaptive: bool = True
    d: float = -12.0
    motor: int = 2
    t_on: float | None = None
    t_off: float | None = None
    t_end: float | None = None
    amplitude_deg: float = 28.0
    law_substeps: int = 1

    def __post_init__(self):
        integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        one_of("experiment", self.experiment, ("steady", "pulse"))
        one_of("adaptive", self.adaptive, (True, False))
        one_of("motor", self.motor, (1, 2, 3, 4))
        number("d", self.d, lo=-100.0, hi=100.0, unit="% throttle")
        number("amplitude_deg", self.amplitude_deg, lo=-90.0, hi=90.0, unit="deg")
        for name in ("t_on", "t_off", "t_end"):
            v = getattr(self, name)
            if v is not None:
                on_grid(name, number(name, v, lo=0.0, unit="s"), 0.01)
        self.times  # noqa: B018 - the ordering rule of the three times, checked now
        ThrottleModel().gamma(self.d)  # the offset must leave the rotor speed >= 0

    @property
    def times(self) -> tuple[float, float | None, float]:
        steady = self.experiment == "steady"
        t_on = self.t_on if self.t_on is not None else (10.0 if steady else 24.0)
        t_off = self.t_off if self.t_off is not None else (30.0 if steady else None)
        t_end = self.t_end if self.t_end is not None else (40.0 if steady else 48.0)
        if not 0 <= t_on < t_end or (t_off is not None and not t_on < t_off <= t_end):
            raise ParameterError(
                describe("t_on, t_off, t_end", "0 <= t_on < t_off <= t_end", (t_on, t_off, t_end))
            )
        return t_on, t_off, t_end

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    log_channels = 24

    def log_ticks(self) -> float:
        return self.times[2] * 100

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        return {"scenario.law_substeps": self.law_substeps * factor} if self.adaptive else None

    def case_controller(self, design=None):
        d = RIG_L1 if self.adaptive else PitchDesign(scheme="baseline")
        return pitch_controller(d, prefilter=self.experiment == "pulse")

    def export_signals(self) -> dict:
        """What the exported augmentation's inputs are, in this kind's units."""
        return {"u_b": "[M]: the baseline's moment about the rig's axis, N m",
                "x": "[q]: the rig's angular rate, rad/s"}  # fmt: skip

    def case_run(self, design=None, controller=None) -> CaseRun:
        """The experiment's MSE (deg^2) and control effort (Sec. 14.3)."""
        refuse_controller(controller, "a rig experiment")
        out = run_rig(self)
        met = {"mse_deg2": out.metrics["mse_deg2"], "control_l2": out.metrics["control_l2"]}
        return CaseRun(met, out.result, (out.result.status,))


@dataclass(frozen=True)
class RigOutcome:
    """``metrics``: ``mse_deg2`` (``mean(Theta^2)`` for E1, ``mean((Theta - Theta_ref)^2)`` for
    E2, over the whole run), ``control_l2`` (``sqrt(int M^2 dt)`` of the commanded moment)."""

    scenario: RigScenario
    result: SimResult
    metrics: dict


def run_rig(sc: RigScenario) -> RigOutcome:
    """Simulate one Ch. 14 experiment on the pitch rig."""
    p = nominal_params()
    t_on, t_off, t_end = sc.times
    g = ThrottleModel().gamma(sc.d)
    lever = p.arm / math.sqrt(2.0) * (1.0 if sc.motor in (1, 2) else -1.0)
    step = -(1.0 - g * g) * lever * p.mass * p.g / 4.0
    gain = 1.0 - (1.0 - g) / 4.0
    events = [
        DisturbanceStep(time=t_on, value=np.array([step])),
        ParameterChange(time=t_on, name="effectiveness", factor=gain),
    ]
    if t_off is not None and t_off < t_end:
        events += [
            DisturbanceStep(time=t_off, value=np.array([-step])),
            ParameterChange(time=t_off, name="effectiveness", factor=1.0 / gain),
        ]
    pulse = sc.experiment == "pulse"
    design = (
        RIG_L1.with_(law_substeps=sc.law_substeps)
        if sc.adaptive
        else PitchDesign(scheme="baseline")
    )
    ctrl = pitch_controller(design, prefilter=pulse)
    amp = math.radians(sc.amplitude_deg)
    ref = PulseWave(period=10.0, duty=0.5, amplitude=amp) if pulse else Step(amplitude=0.0)
    loop = Loop(
        plant=PitchAxisPlant(params=p),
        controller=ctrl,
        reference=ref,
        command=CommandPath(delay_samples=1),
        events=tuple(sorted(events, key=lambda e: e.time)),
    )
    res = simulate(loop, SimConfig(t_end=t_end))
    th = np.degrees(res["y"][0, :, 0])
    r = np.degrees(res["r"][0, :, 0])
    u = res["u"][0, :, 0]
    ts = float(res.t[1] - res.t[0])
    met = {
        "mse_deg2": float(np.mean((th - r) ** 2)),
        "control_l2": float(np.sqrt(np.sum(u * u) * ts)),
        "status": str(res.status[0]),
    }
    return RigOutcome(sc, res, met)
