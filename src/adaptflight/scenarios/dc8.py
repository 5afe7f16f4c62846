"""The DC-8 short-period augmentation examples of thesis Sec. 9.5 and 10.6 as one runner.

Signals in degrees (as the thesis). The uncertain plant (``theta = (7.5 M_alpha, 2.5 M_q)``,
``Lambda = 0.5``) is flown by the baseline ``R(s) = 5/s G_1^-1(s)`` alone, or with the augmented
MRAC of Ch. 9 (2 kHz; Gamma 100 / 10, sets [-100, 0]^2 and [-2, 0]) or the augmented L1 of Ch. 10
(5 kHz; Gamma 1e4, 1e2, 1e2, 1e2; omega in [0.5, 1], lambda in [-0.5, 0], theta in [-50, 0]^2,
|sigma| <= 1). The error is measured against the nominal closed loop (the baseline on the nominal
plant, ``alpha_n = 5/(s+5) r``) simulated at the same rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.controllers import Augmented, AugmentedL1, AugmentedMRAC, LinearBaseline
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import AdaptiveLaw, IntervalProjection
from adaptflight.plants import LTIPlant, dc8_short_period
from adaptflight.scenarios.outcome import CaseRun
from adaptflight.signals import PulseWave, SumOfSines
from adaptflight.sim import CommandPath, Loop, SimConfig, SimResult, simulate
from adaptflight.validate import integer, number, one_of

__all__ = ["DC8Outcome", "DC8Scenario", "dc8_continuous", "dc8_controller", "run_dc8"]

_RATES = {"baseline": 2000, "mrac": 2000, "l1": 5000}


#: The most controller ticks one DC-8 run may ask for (the loop and its nominal twin each).
_MAX_TICKS = 2_000_000


@dataclass(frozen=True, kw_only=True)
class DC8Scenario:
    """Parameters
    ----------
    design : {"baseline", "mrac", "l1"}
    reference : {"pulse", "sines"}
        1-deg pulse wave of period 10 s, or the sum of sines of Sec. 9.5.
    K : float
        L1 filter gain (``design="l1"``).
    mode, sign : str
        Options of :class:`~adaptflight.controllers.AugmentedL1`.
    t_end : float
        Duration, s.
    rate : int or None
        Controller and plant rate, Hz (default 2 kHz MRAC, 5 kHz L1).
    law_substeps : int or None
        Sub-steps of the augmentation's predictor and laws per period (``AugmentedL1`` /
        ``AugmentedMRAC``); default 10 for the L1 (a 50 kHz law in the 5 kHz loop), 1 for MRAC.
    law_integrator : {"implicit", "euler"} or None
        ``AugmentedL1.law_integrator``; default ``implicit`` (``euler`` with the printed sign).
        The forward-Euler law at 5 kHz is unstable per tick (Gamma_omega = 1e4) and its result
        depends on the step; the default converges to the continuous-time loop of the spec's
        prototype (docs/reproduction.md).
    engine : {"numpy", "compiled", "auto"}
        Simulation path (:class:`~adaptflight.sim.SimConfig`), default ``auto`` (the compiled
        LTI kernel where numba is installed).
    """

    design: str = "l1"
    reference: str = "pulse"
    K: float = 300.0
    mode: str = "KD"
    sign: str = "corrected"
    t_end: float = 20.0
    rate: int | None = None
    law_substeps: int | None = None
    law_integrator: str | None = None
    engine: str = "auto"

    def __post_init__(self):
        if self.law_substeps is not None:
            integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        if self.law_integrator is not None:
            one_of("law_integrator", self.law_integrator, ("implicit", "euler"))
            if self.law_integrator == "implicit" and self.sign == "printed":
                raise ParameterError(
                    describe("law_integrator", "'euler' with sign = 'printed'", "implicit")
                )
        one_of("engine", self.engine, ("numpy", "compiled", "auto"))
        one_of("design", self.design, tuple(sorted(_RATES)))
        one_of("reference", self.reference, ("pulse", "sines"))
        one_of("mode", self.mode, ("KD", "C"))
        one_of("sign", self.sign, ("corrected", "printed"))
        number("t_end", self.t_end, lo=0.0, lo_open=True, unit="s")
        number("K", self.K, lo=0.0, lo_open=True, unit="rad/s")
        if self.rate is not None:
            integer("rate", self.rate, lo=1, hi=1_000_000)
        ticks = self.t_end * self.hz
        if ticks > _MAX_TICKS:  # a work bound, checked before anything runs
            raise ParameterError(
                describe(
                    "t_end * rate",
                    f"at most {_MAX_TICKS:.0e} ticks (e.g. 20 s at 100 kHz)",
                    f"{self.t_end} s at {self.hz} Hz = {ticks:.3g} ticks",
                )  # fmt: skip
            )
        if abs(ticks - round(ticks)) > 1e-6:
            raise ParameterError(
                describe("t_end", f"a multiple of the period 1/{self.hz} s", self.t_end)
            )

    @property
    def hz(self) -> int:
        return int(self.rate or _RATES[self.design])

    @property
    def substeps(self) -> int:
        """Law sub-steps in use (``law_substeps`` or the design's default)."""
        if self.law_substeps is not None:
            return int(self.law_substeps)
        return 10 if self.design == "l1" else 1

    @property
    def integrator(self) -> str:
        """L1 law integrator in use (``law_integrator`` or the default)."""
        if self.law_integrator is not None:
            return self.law_integrator
        return "euler" if self.sign == "printed" else "implicit"

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    log_channels = 24

    def log_ticks(self) -> float:
        """Logged ticks of a case run: two loops, logged every 10th tick."""
        return 2 * self.t_end * self.hz / 10

    def case_controller(self, design=None):
        return dc8_controller(self)

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        # controller and plant together; compiled where covered (4x of 5 kHz is 20 kHz)
        return {"scenario.rate": self.hz * factor, "scenario.engine": "auto"}

    def export_signals(self) -> dict:
        """What the exported augmentation's inputs are, in this kind's units."""
        return {
            "u_b": "[delta_e]: the baseline's elevator command, deg (Sec. 9.5)",
            "x": "[alpha, q]: angle of attack, deg, and pitch rate, deg/s (Sec. 9.5)",
            "templates": False,  # an aircraft's pitch loop, not a multirotor's rate loop
        }

    def case_run(self, design=None, controller=None) -> CaseRun:
        """The largest tracking error (deg) and the final estimates."""
        out = run_dc8(self, controller=controller)
        met = {"max_error_deg": out.window_max(0.0, self.t_end)}
        for k, v in out.final_estimates().items():
            met[f"final_{k}"] = np.ravel(v).tolist()
        return CaseRun(met, out.result, (out.result.status, out.nominal.status))


@dataclass(frozen=True)
class DC8Outcome:
    """``result`` of the scenario, ``nominal`` the baseline on the nominal plant, ``error`` the
    logged ``|alpha - alpha_n|`` (deg, ``(n_log,)``)."""

    scenario: DC8Scenario
    result: SimResult
    nominal: SimResult
    error: np.ndarray

    def window_max(self, t0: float, t1: float) -> float:
        """``max |alpha - alpha_n|`` on ``[t0, t1)``, deg (NaN if the run failed: a failed run
        has no metric)."""
        if not self.result.ok.all():
            return float("nan")
        t = self.result.t
        return float(self.error[(t >= t0) & (t < t1)].max())

    def final_estimates(self) -> dict[str, np.ndarray]:
        """Last logged estimates (``theta``, ``lambda``, and ``omega``, ``sigma`` for L1)."""
        keys = ("omega", "lambda", "theta", "sigma")
        return {k: self.result[k][0, -1] for k in keys if k in self.result.signals}


def _adaptive(sc: DC8Scenario, A, B, ts):
    if sc.design == "mrac":
        return AugmentedMRAC(
            A=A,
            B=B,
            ts=ts,
            theta_law=AdaptiveLaw(gamma=100.0, projection=IntervalProjection(low=-100.0, high=0.0)),
            lambda_law=AdaptiveLaw(gamma=10.0, projection=IntervalProjection(low=-2.0, high=0.0)),
            law_substeps=sc.substeps,
        )
    return AugmentedL1(
        A=A,
        B=B,
        K=sc.K,
        gammas=(1e4, 1e2, 1e2, 1e2),
        omega_bounds=(0.5, 1.0),
        lambda_bounds=(-0.5, 0.0),
        theta_bounds=(-50.0, 0.0),
        sigma_bound=1.0,
        mode=sc.mode,
        sign=sc.sign,
        ts=ts,
        law_substeps=sc.substeps,
        law_integrator=sc.integrator,
    )


def dc8_controller(sc: DC8Scenario):
    """The controller of a DC-8 scenario: the baseline of Sec. 9.5 alone, or augmented."""
    sp = dc8_short_period()
    ts = 1.0 / sc.hz
    base = LinearBaseline(R=sp.thesis_baseline(), C=sp.C, ts=ts)
    if sc.design == "baseline":
        return base
    return Augmented(baseline=base, adaptive=_adaptive(sc, sp.A, sp.B, ts))


def run_dc8(sc: DC8Scenario, log_every: int = 10, controller=None) -> DC8Outcome:
    """Run a DC-8 scenario and its nominal response (same rate, same reference); ``controller``
    replaces the scenario's own (e.g. the same design compiled to C)."""
    sp = dc8_short_period()
    theta, lam = sp.thesis_uncertainty
    ctrl = dc8_controller(sc) if controller is None else controller
    base = LinearBaseline(R=sp.thesis_baseline(), C=sp.C, ts=1.0 / sc.hz)
    ref = PulseWave(period=10.0) if sc.reference == "pulse" else SumOfSines()
    cfg = SimConfig(
        t_end=sc.t_end,
        controller_rate=sc.hz,
        plant_rate=sc.hz,
        log_every=log_every,
        engine=sc.engine,
    )

    def run(plant, c):
        loop = Loop(plant=plant, controller=c, reference=ref, command=CommandPath(delay_samples=0))
        return simulate(loop, cfg)

    res = run(LTIPlant(A=sp.A, B=sp.B, C=np.eye(2), Lambda=lam, theta=theta), ctrl)
    nom = run(LTIPlant(A=sp.A, B=sp.B, C=np.eye(2)), base)
    err = np.abs(res["x"][0, :, 0] - nom["x"][0, :, 0])
    return DC8Outcome(scenario=sc, result=res, nominal=nom, error=err)


def dc8_continuous(
    sc: DC8Scenario, *, rtol: float = 1e-9, n_out: int = 1000
) -> tuple[np.ndarray, np.ndarray]:
    """The continuous-time closed loop of an augmented-L1 DC-8 scenario, for convergence checks.

    The same plant, baseline ``R(s)``, predictor, projected laws (the library's own
    ``law.rate``: ``Proj`` of Eq. (10.12)) and filter (mode KD or C) as ODEs, integrated by
    LSODA between the pulse edges (``rtol``, ``atol = 1e-11``). No sampling, no hold, no
    per-tick containment: the limit the sampled simulation should approach as its rate grows.

    Returns
    -------
    t : ndarray (n,)
        Times, s (``n_out`` per 5-s segment).
    alpha : ndarray (n,)
        Angle of attack, deg.
    """
    from scipy.integrate import solve_ivp

    from adaptflight.lti import as_ss

    if sc.design != "l1" or sc.sign != "corrected" or sc.reference != "pulse":
        raise ParameterError(
            describe("scenario", "an augmented L1 (corrected sign) on the pulse", sc)
        )
    aug = dc8_controller(sc).adaptive
    m, law = aug._m, aug._m["law"]
    sp = dc8_short_period()
    theta, lam = sp.thesis_uncertainty
    th = np.asarray(theta, float).ravel()
    A, B = sp.A, sp.B[:, 0]
    Ar, Br, Cr, Dr = as_ss(sp.thesis_baseline(), "R")
    PB, L, K = m["PB"][:, 0], m["L"], float(sc.K)

    def f(t, z, r):
        x, xr, xh, p, ua = z[0:2], z[2:4], z[4:6], z[6:11], z[11]
        ub = float((Cr @ xr)[0] + Dr[0, 0] * (r - x[0]))
        reg = np.array([ua, ub, x[0], x[1], 1.0])
        eta = p @ reg
        e = xh - x
        dp = law.rate({"theta": p[None, :, None]}, reg[None], np.array([[e @ PB]]))["theta"]
        dua = K * (-(eta - p[0] * ua) / p[0] - ua) if sc.mode == "C" else -K * eta
        return np.concatenate(
            [A @ x + B * lam * (ub + ua + th @ x), Ar @ xr + Br[:, 0] * (r - x[0]),
             A @ xh + B * (ub + eta) + L @ e, dp[0, :, 0], [dua]]
        )  # fmt: skip

    z = np.concatenate([np.zeros(6), m["p0"], [0.0]])
    ts, al = [], []
    edges = np.append(np.arange(0.0, sc.t_end, 5.0), sc.t_end)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        r = 1.0 if (a % 10.0) < 5.0 else 0.0
        grid = np.linspace(a, b, n_out + 1)
        sol = solve_ivp(f, (a, b), z, args=(r,), method="LSODA", rtol=rtol, atol=1e-11,
                        t_eval=grid)  # fmt: skip
        if sol.status != 0:
            raise RuntimeError(f"dc8_continuous: the integration failed at t = {sol.t[-1]:g} s")
        z = sol.y[:, -1]
        ts.append(sol.t[:-1])
        al.append(sol.y[0, :-1])
    return np.concatenate(ts), np.concatenate(al)
