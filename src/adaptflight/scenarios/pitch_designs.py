"""The adaptive augmentations of the quadrotor's pitch-axis baseline (thesis Ch. 13).

Every scheme is a composition ``Augmented(baseline, adaptive)`` that sees only the baseline's
output ``u_b`` (through the software copy of the nominal actuator, ``g_b,n``, Eq. (13.6)) and
the measured pitch rate ``q``; the baseline is never changed. Design model: the nominal vehicle
(Table 12.1), ``K_n = 1/I_yy = 28.57``, ``K_n A_n = -1.314`` (spec part 4 Sec. 10).

==================  ====================================================  ==================
scheme              adaptive part                                          thesis
==================  ====================================================  ==================
``mrac``            observer ``L = -14``, alpha1, alpha2, sigma; Gamma     Eq. (13.10)-(13.29)
                    (1, 1, 1, 5); bounds (13.27) with the errata
``l1``              predictor ``L = -50``, ``u_a' = -K eta``, ``K = 9``,   Eq. (13.30)-(13.57)
                    lambda in [0.1, 2]
``l1pwc``           piecewise-constant ``zeta_hat``, ``C = K/(s + K)``      Eq. (13.64)-(13.72)
``backstepping``    the backstepping baseline alone                       Eq. (13.77)-(13.85)
``backstepping-     L1 PWC on the backstepping baseline (no actuator       Eq. (13.86)-(13.94)
l1pwc``             model in the predictor)
==================  ====================================================  ==================
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from adaptflight._lazy import control
from adaptflight.analysis.augmentation import ObserverL1FilterSweep, observer_l1_filter_sweep
from adaptflight.controllers import (
    ActuatorModel,
    Augmented,
    AugmentedL1,
    AugmentedL1PiecewiseConstant,
    AugmentedMRAC,
)
from adaptflight.controllers.baseline import (
    BacksteppingAttitude,
    CascadeAxisController,
    SingleAxis,
)
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import interval_law
from adaptflight.plants.quadrotor import QuadrotorParams, nominal_params
from adaptflight.validate import finite_array, integer, number

__all__ = [
    "ALPHA1_BOUNDS",
    "ALPHA1_Z",
    "ALPHA2_BOUNDS",
    "ALPHA2_Z",
    "L1_GAMMAS",
    "MRAC_GAMMAS",
    "PitchDesign",
    "SCHEMES",
    "SIGMA_BOUND_FACTOR",
    "adaptive_part",
    "backstepping_filter_design",
    "l1_filter_design",
    "pitch_controller",
    "rate_loop_models",
]

SCHEMES = ("baseline", "mrac", "l1", "l1pwc", "backstepping", "backstepping-l1pwc")

#: Y-axis projection bounds of Eq. (13.27) with the errata of spec part 4 Sec. 14 item 6.
ALPHA1_BOUNDS = (-0.0188, 0.0216)
ALPHA2_BOUNDS = (-0.2068, 0.1463)
#: Yaw-axis bounds of Eq. (13.27) (the printed "-0.071" read as -0.0072).
ALPHA1_Z = (-0.0072, 0.0078)
ALPHA2_Z = (-0.1494, 0.1150)
_AXES = ("x", "y", "z")
#: ``||sigma||_inf <= 1.022 u_sat`` (Eq. (13.28)).
SIGMA_BOUND_FACTOR = 1.022
#: MRAC gains (Gamma_1..Gamma_4 of alpha1, alpha2, alpha3, sigma), Eq. (13.29).
MRAC_GAMMAS = (1.0, 1.0, 1.0, 5.0)
#: L1 gains (alpha1, alpha2, alpha3, lambda, sigma): not given by the thesis [A]; calibrated
#: against Table 13.4 (docs/reproduction.md).
L1_GAMMAS = (1.0, 1.0, 1.0, 1.0, 500.0)


@dataclass(frozen=True, kw_only=True)
class PitchDesign:
    """Configuration of one pitch-axis scheme (spec part 4 Sec. 10).

    Parameters
    ----------
    scheme : str
        One of :data:`SCHEMES`.
    L : float, optional
        Observer / predictor gain (default -14 for MRAC, -50 otherwise).
    gammas : tuple, optional
        MRAC: ``(G1, G2, G3, G4)`` of alpha1, alpha2, alpha3, sigma (Eq. (13.29)); L1:
        ``(G1, G2, G3, G4, G5)`` of alpha1, alpha2, alpha3, lambda, sigma (Eq. (13.52)-(13.56)).
        Each may be an array ``(n_runs,)`` (a gain grid in one batch). ``G3`` multiplies
        ``f(omega) = 0`` on a single axis and has no effect there.
    K : float
        L1 filter gain, rad/s (Eq. (13.50), (13.72): 9).
    eps : float
        Projection tolerance (spec [A]: 0.9, the experiment's value).
    u_sat : float
        Moment saturation used for the sigma bound, N m [A: 1].
    lambda_bounds : (float, float)
        L1 input-gain estimate set (Sec. 13.3: [0.1, 2]), ``lambda_hat(0) = 1``.
    alpha1_bounds, alpha2_bounds : (float, float), optional
        Projection sets of alpha1 and alpha2 (default: Eq. (13.27) with the errata, by axis).
    sigma_bound : float, optional
        ``|sigma_hat|`` bound (default ``1.022 u_sat``, Eq. (13.28)).
    params : QuadrotorParams
        Design model (nominal vehicle).
    ts : float
        Controller period, s.
    axis : {"x", "y", "z"}
        Axis of the design model and of the default bounds.
    law_substeps : int
        Sub-steps of the observer/predictor and laws per period (MRAC and L1 only; the
        piecewise-constant law is exact at the tick), see :class:`AugmentedL1`.
    input_scale : float
        Body torque per unit of the controller's output, N m (1: the thesis commands N m; an
        autopilot's normalised torque setpoint has its allocator's scale, e.g.
        :attr:`~adaptflight.controllers.baseline.px4.PX4Allocator.torque_per_unit`). The design
        model's input gain is ``K_n = input_scale / I``; ``u_sat`` and the bounds are then in
        the controller's units.
    pwc_bounds : bool
        Scheme l1pwc: bound the piecewise-constant estimate, ``|zeta_hat| <= sigma_limit``
        (Eq. (13.28)'s full authority), with the anti-windup of ``h``, and the augmentation,
        ``|u_a| <= 2 u_sat`` (it can then undo any baseline command) [A]. Off by default: the
        thesis's law has no bound.
    """

    scheme: str = "mrac"
    L: float | None = None
    gammas: tuple | None = None
    K: float = 9.0
    eps: float = 0.9
    u_sat: float = 1.0
    lambda_bounds: tuple[float, float] = (0.1, 2.0)
    params: QuadrotorParams = nominal_params()
    ts: float = 0.01
    axis: str = "y"
    alpha1_bounds: tuple[float, float] | None = None
    alpha2_bounds: tuple[float, float] | None = None
    sigma_bound: float | None = None
    law_substeps: int = 1
    input_scale: float = 1.0
    pwc_bounds: bool = False

    def __post_init__(self):
        number("input_scale", self.input_scale, lo=0.0, lo_open=True, unit="N m per unit")
        integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        if self.law_substeps != 1 and self.scheme not in ("mrac", "l1"):
            raise ParameterError(
                describe(
                    "law_substeps",
                    f"1 for scheme {self.scheme!r} (sub-steps exist for the mrac and l1 laws)",
                    self.law_substeps,
                )
            )
        if self.pwc_bounds not in (True, False):
            raise ParameterError(describe("pwc_bounds", "true or false", self.pwc_bounds))
        if self.pwc_bounds and self.scheme != "l1pwc":
            raise ParameterError(
                describe("pwc_bounds", f"false for scheme {self.scheme!r} (l1pwc only)", True)
            )
        if self.axis not in _AXES:
            raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", self.axis))
        if self.scheme not in SCHEMES:
            raise ParameterError(describe("scheme", f"one of {SCHEMES}", self.scheme))
        want = {"mrac": 4, "l1": 5}.get(self.scheme)
        if self.gammas is not None and (want is None or len(self.gammas) != want):
            raise ParameterError(
                describe("gammas", f"{want} gains for scheme {self.scheme!r}", self.gammas)
            )
        number("u_sat", self.u_sat, lo=0.0, lo_open=True, unit="N m")
        if self.gammas is not None:
            for i, g in enumerate(self.gammas):  # scalars or (n_runs,) arrays of a gain grid
                a = finite_array(f"gammas[{i}]", g)
                if a.ndim > 1 or not np.all(a > 0):
                    raise ParameterError(
                        describe(f"gammas[{i}]", "a gain > 0 or one per run (n_runs,)", g)
                    )
        if self.L is not None:
            number("L", self.L, unit="rad/s")
        number("K", self.K, lo=0.0, lo_open=True, unit="rad/s")
        number("eps", self.eps, lo=0.0, hi=1.0, lo_open=True)
        number("ts", self.ts, lo=0.0, hi=1.0, lo_open=True, unit="s")
        for name in ("lambda_bounds", "alpha1_bounds", "alpha2_bounds"):
            b = getattr(self, name)
            if b is None and name != "lambda_bounds":
                continue
            if not (isinstance(b, tuple | list) and len(b) == 2):
                raise ParameterError(describe(name, "a pair (lower, upper)", b))
            lo = number(f"{name}[0]", b[0])
            if not number(f"{name}[1]", b[1]) > lo:
                raise ParameterError(describe(name, "an interval with lower < upper", b))
        if self.lambda_bounds[0] <= 0:
            raise ParameterError(
                describe("lambda_bounds", "inside (0, inf): lambda_hat divides", self.lambda_bounds)
            )
        if self.sigma_bound is not None:
            number("sigma_bound", self.sigma_bound, lo=0.0, lo_open=True, unit="N m")

    def with_(self, **changes) -> PitchDesign:
        return replace(self, **changes)

    @property
    def observer_gain(self) -> float:
        return (-14.0 if self.scheme == "mrac" else -50.0) if self.L is None else float(self.L)

    @property
    def model(self) -> tuple[float, float]:
        """``(K_n A_n, K_n)`` of the axis: 1/s and rad/s^2 per unit of the controller's output
        (1/(kg m^2) when it commands N m)."""
        k = _AXES.index(self.axis)
        kn = 1.0 / self.params.inertia[k]
        return kn * self.params.damping[k], kn * self.input_scale

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``(alpha1, alpha2)`` projection sets (Eq. (13.27) with the errata, unless given)."""
        a1, a2 = (ALPHA1_BOUNDS, ALPHA2_BOUNDS) if self.axis != "z" else (ALPHA1_Z, ALPHA2_Z)
        return self.alpha1_bounds or a1, self.alpha2_bounds or a2

    @property
    def sigma_limit(self) -> float:
        """``|sigma_hat|`` bound: ``sigma_bound`` or ``1.022 u_sat`` (Eq. (13.28))."""
        return SIGMA_BOUND_FACTOR * self.u_sat if self.sigma_bound is None else self.sigma_bound


def _rate(y):
    return y[:, 1:2]


def _mrac(d: PitchDesign) -> AugmentedMRAC:
    a, b = d.model
    g1, g2, _g3, g4 = MRAC_GAMMAS if d.gammas is None else d.gammas
    s = d.sigma_limit
    # psi = [q, 1]: theta = [alpha1, sigma]; lambda_hat is alpha2 (it multiplies g_b,n)
    a1, a2 = d.bounds
    theta_law = interval_law([(g1, *a1, 1), (g4, -s, s, 1)], d.eps)
    lam_law = interval_law([(g2, *a2, 1)], d.eps)
    return AugmentedMRAC(
        A=[[a]],
        B=[[b]],
        L=[[d.observer_gain]],
        theta_law=theta_law,
        lambda_law=lam_law,
        psi=lambda x: np.concatenate([x, np.ones_like(x)], axis=1),
        ts=d.ts,
        law_substeps=d.law_substeps,
    )


def adaptive_part(design: PitchDesign):
    """The adaptive block alone of an augmented scheme (``mrac``, ``l1``, ``l1pwc``), for use in
    other compositions (e.g. one per axis of the full vehicle)."""
    parts = {"mrac": _mrac, "l1": _l1, "l1pwc": _pwc}
    if design.scheme not in parts:
        raise ParameterError(describe("scheme", f"one of {sorted(parts)}", design.scheme))
    return parts[design.scheme](design)


def _l1(d: PitchDesign) -> AugmentedL1:
    a, b = d.model
    g1, g2, _g3, g4, g5 = L1_GAMMAS if d.gammas is None else d.gammas
    return AugmentedL1(
        A=[[a]],
        B=[[b]],
        L=[[d.observer_gain]],
        K=d.K,
        gammas=(g4, g2, g1, g5),  # order of AugmentedL1: omega (= lambda), lambda (= alpha2), ...
        omega_bounds=d.lambda_bounds,
        omega0=1.0,
        lambda_bounds=d.bounds[1],
        theta_bounds=d.bounds[0],
        sigma_bound=d.sigma_limit,
        eps=d.eps,
        ts=d.ts,
        law_substeps=d.law_substeps,
    )


def _pwc(d: PitchDesign) -> AugmentedL1PiecewiseConstant:
    a, b = d.model
    bounds = {}
    if d.pwc_bounds:
        bounds = dict(zeta_bound=d.sigma_limit, u_a_bound=2.0 * d.u_sat)
    return AugmentedL1PiecewiseConstant(
        A=[[a]], B=[[b]], K=d.K, L=[[d.observer_gain]], ts=d.ts, **bounds
    )


def pitch_controller(
    design: PitchDesign, *, prefilter: bool = True, u_sat: float | None = None
) -> object:
    """The controller of ``design`` for the pitch plant (``y = [Theta, q]``, ``u`` in N m).

    ``prefilter`` and ``u_sat`` configure the baseline as the scenario does (reference prefilter
    ``2 pi/(s + 2 pi)``, inner-loop saturation). The backstepping baseline is always saturated
    (``u_sat`` or ``design.u_sat``): its numerical derivative of ``omega_r`` spikes to about 12 N m
    at a 30-deg reference edge, far beyond what the motors give (spec Sec. 10.6; the cascade
    stays below 0.6 N m in S3/S4, so its rows do not depend on the limit).
    """
    bw = 2 * math.pi if prefilter else None
    if design.scheme.startswith("backstepping"):
        base = SingleAxis(
            controller=BacksteppingAttitude(
                model=design.params.attitude_model,
                ts=design.ts,
                prefilter_bandwidth=bw,
                u_sat=design.u_sat if u_sat is None else u_sat,
            )
        )
    else:
        base = CascadeAxisController(u_sat=u_sat, prefilter_bandwidth=bw, ts=design.ts)
    if design.scheme in ("baseline", "backstepping"):
        return base
    if design.scheme == "backstepping-l1pwc":  # Eq. (13.92): the predictor sees u_b itself
        return Augmented(baseline=base, adaptive=_pwc(design), state_of=_rate)
    adaptive = adaptive_part(design)
    actuator = ActuatorModel(tau=design.params.tau_motor, delay_samples=1, ts=design.ts)
    return Augmented(baseline=base, adaptive=adaptive, state_of=_rate, input_model=actuator)


def rate_loop_models() -> tuple[control.TransferFunction, control.TransferFunction]:
    """``(R, F)`` of Eq. (13.45): the worst-case rate-loop baseline seen by the L1 design.

    ``F = 1/(0.05 s + 1) * 200 (100 - s)/((s + 200)(s + 100))`` (actuator, first-order ZOH and
    Pade of a 0.02 s delay; F is not stated, spec part 4 Sec. 10.2 [R]) and ``R = F R_PID`` with
    the printed ``R_PID = (5.29 s^2 + 30.1 s + 30.4)/(s^2 + 100 s)``.
    """
    s = control.tf("s")
    F = 1 / (0.05 * s + 1) * 200 * (100 - s) / ((s + 200) * (s + 100))
    return F * (5.29 * s**2 + 30.1 * s + 30.4) / (s**2 + 100 * s), F


def l1_filter_design(
    K_grid=None, *, alpha1: float = -0.02, alpha2: float = 0.21, params: QuadrotorParams = None
) -> ObserverL1FilterSweep:
    """``||G_d G_1||_L1`` against ``K`` for the pitch L1 design (Fig. 13.6, Sec. 13.3.1).

    Worst-case point ``alpha1 = -0.02``, ``alpha2 = 0.21``; design model ``K_n``, ``K_n A_n`` of
    ``params`` (nominal). Default grid: 0.1 to 80 rad/s (800 points). The sweep of the default
    grid and vehicle is computed once per process (the report's check and figure share it;
    its arrays are read-only).
    """
    if K_grid is None and params is None:
        return _default_l1_filter_design(float(alpha1), float(alpha2))
    p = nominal_params() if params is None else params
    kn = 1.0 / p.inertia[1]
    R, F = rate_loop_models()
    K = np.linspace(0.1, 80.0, 800) if K_grid is None else K_grid
    return observer_l1_filter_sweep(kn, kn * p.damping[1], R, F, alpha1, alpha2, K)


@functools.lru_cache(maxsize=4)
def _default_l1_filter_design(alpha1: float, alpha2: float) -> ObserverL1FilterSweep:
    sw = l1_filter_design(np.linspace(0.1, 80.0, 800), alpha1=alpha1, alpha2=alpha2)
    for a in (sw.K, sw.norm, sw.filter_stable):
        a.flags.writeable = False
    return sw


def backstepping_filter_design(K_grid, *, F=None, a_m2: float = -5.0, params=None):
    """``||G_d||_L1`` against ``K`` for the L1 PWC backstepping design (Eq. (13.89)-(13.91),
    Fig. 13.29, image only): ``G_d = (s - A_m2)^-1 K_n (1 - C)``, ``C = K F D/(1 + K F D)``,
    ``D = 1/s``; ``F`` defaults to the ``F`` of Eq. (13.45) (the thesis does not state it).

    Returns ``(K, norm)`` arrays (``inf`` where ``C`` is unstable).
    """
    from adaptflight.lti import as_tf_siso, l1_norm

    p = nominal_params() if params is None else params
    kn = 1.0 / p.inertia[1]
    nF, dF = as_tf_siso(rate_loop_models()[1] if F is None else F, "F")
    K = np.asarray(K_grid, float)
    norm = np.empty(K.size)
    for i, k in enumerate(K):
        den_c = np.polyadd(np.polymul(dF, [1.0, 0.0]), k * nF)  # s d_F + K n_F
        if not np.all(np.roots(den_c).real < 0):
            norm[i] = np.inf
            continue
        num = kn * np.polymul(dF, [1.0, 0.0])
        norm[i] = l1_norm(control.tf(num, np.polymul([1.0, -a_m2], den_c)))
    return K, norm
