"""Side-by-side reproduction of thesis values: each check names its source and tolerance.

The tolerances are those of ``shared/spec`` (and of the tests); a check whose thesis value is a
known erratum is labelled so, with the reason, instead of being forced to "pass".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from adaptflight.analysis import baseline_loop, cascade_margins
from adaptflight.lti import l1_norm, lyapunov
from adaptflight.plants import dc8_short_period
from adaptflight.plants.quadrotor import nominal_params, worst_case_params

__all__ = [
    "Check",
    "augmentation_checks",
    "all_checks",
    "monte_carlo_table_checks",
    "nominal_design_checks",
    "experiment_checks",
    "quadrotor_adaptive_checks",
    "robustness_checks",
    "scenario_checks",
]


@dataclass(frozen=True)
class Check:
    """One thesis value beside ours.

    Attributes
    ----------
    item : str
        What is compared.
    source : str
        Where the thesis states it.
    thesis, ours : float
        The printed value and our computed value.
    rel, abs_ : float
        Tolerance (either may be 0): a match is ``|ours - thesis| <= abs_ + rel |thesis|``.
    erratum : str
        Non-empty when the printed value is known to be wrong; then the status is ``erratum``.
    reason : str
        One line: why ours differs, when it does (the full account is in docs/reproduction.md).
        Every check whose status is ``differs`` must carry one.
    """

    item: str
    source: str
    thesis: float
    ours: float
    rel: float = 0.0
    abs_: float = 0.0
    erratum: str = ""
    soft: bool = False
    soft_reason: str = "sampling unstated"
    reason: str = ""

    @property
    def loose(self) -> bool:
        """True when the tolerance is 30 % of the thesis value or more (a weak check)."""
        if self.soft:
            return False
        th = abs(self.thesis)
        return self.rel >= 0.3 or (th > 0 and self.abs_ / th >= 0.3)

    @property
    def ratio(self) -> float:
        """``ours / thesis``."""
        return self.ours / self.thesis if self.thesis else math.nan

    @property
    def status(self) -> str:
        """``match``, ``differs`` or ``erratum``."""
        if self.erratum:
            return "erratum"
        if self.soft:
            return "soft"
        # the last term only absorbs round-off (delays are multiples of 0.01 s)
        slack = self.abs_ + self.rel * abs(self.thesis) + 1e-9 * max(1.0, abs(self.thesis))
        ok = abs(self.ours - self.thesis) <= slack
        return "match" if ok else "differs"

    @property
    def tolerance(self) -> str:
        """Human-readable tolerance."""
        if self.soft:
            return f"soft ({self.soft_reason})"
        parts = [f"rel {self.rel:g}"] if self.rel else []
        parts += [f"abs {self.abs_:g}"] if self.abs_ else []
        return " + ".join(parts) or "-"

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(ratio=self.ratio, status=self.status, loose=self.loose)
        return d


def _margin_checks(table: str, label: str, m, thesis: dict, tol: dict) -> list[Check]:
    values = {
        "w_gc": m.w_gc,
        "phi_m": m.phase_margin_deg,
        "tau_m": m.delay_margin,
        "w_pc": m.w_pc,
        "g_m": m.gain_margin,
    }
    out = []
    for key, th in thesis.items():
        r, a = tol.get(key, (0.0, 0.0))
        out.append(Check(f"{label} {key}", table, th, float(values[key]), rel=r, abs_=a))
    return out


def nominal_design_checks() -> list[Check]:
    """Analysis of the thesis's nominal designs (quadrotor cascade, DC-8 baseline).

    Returns
    -------
    list of Check
        Tables 12.4, 12.5, 12.8 (inner/outer margins with a 0.02 s / 0.03 s loop delay),
        Theorem 8.1.3's ``||H R||_L1``, and the DC-8 numbers of Sec. 9.5.
    """
    nom = nominal_params()
    checks: list[Check] = []
    inner_tol = {
        "w_gc": (0.03, 0),
        "phi_m": (0, 1.5),
        "tau_m": (0, 0.005),
        "w_pc": (0.03, 0),
        "g_m": (0.05, 0),
    }
    z_tol = {
        "w_gc": (0.03, 0),
        "phi_m": (0, 1.0),
        "tau_m": (0, 0.01),
        "w_pc": (0.03, 0),
        "g_m": (0.05, 0),
    }
    outer_tol = {
        "w_gc": (0.03, 0),
        "phi_m": (0, 1.5),
        "tau_m": (0, 0.03),
        "w_pc": (0.03, 0),
        "g_m": (0.08, 0),
    }
    ix, ox = cascade_margins(nom, "x")
    iz, oz = cascade_margins(nom, "z")
    checks += _margin_checks(
        "Table 12.4",
        "inner X/Y",
        ix,
        {"w_gc": 20.4, "phi_m": 84.5, "tau_m": 0.07, "w_pc": 61.7, "g_m": 2.84},
        inner_tol,
    )
    checks += _margin_checks(
        "Table 12.4",
        "inner Z",
        iz,
        {"w_gc": 2.65, "phi_m": 86.9, "tau_m": 0.57, "w_pc": 53.6, "g_m": 23.9},
        z_tol,
    )
    checks += _margin_checks(
        "Table 12.5",
        "outer X/Y",
        ox,
        {"w_gc": 1.51, "phi_m": 78.3, "tau_m": 0.9, "w_pc": 34.2, "g_m": 24.55},
        outer_tol,
    )
    checks += _margin_checks(
        "Table 12.5",
        "outer Z",
        oz,
        {"w_gc": 1.29, "phi_m": 74.9, "tau_m": 1.02, "w_pc": 32.0, "g_m": 54.95},
        outer_tol,
    )
    iw, _ = cascade_margins(worst_case_params(), "y", loop_delay=0.03)
    checks += _margin_checks(
        "Table 12.8",
        "worst inner Y",
        iw,
        {"g_m": 1.55, "phi_m": 47.57, "tau_m": 0.03},
        {"g_m": (0.05, 0), "phi_m": (0, 3.0), "tau_m": (0, 0.005)},
    )
    # Theorem 8.1.3 (Sec. 13.1): H R with A = K_n A_n, B = K_n, R = PID.
    from adaptflight.controllers.baseline import THESIS_INNER_GAINS

    for axis, k, knan in (("X/Y", 0, -1.32), ("Z", 2, -0.37)):
        R = THESIS_INNER_GAINS["x" if k == 0 else "z"].transfer_function()
        hr = baseline_loop([[knan]], [[nom.input_gain[k]]], [[1.0]], R).HR
        checks.append(
            Check(f"||H R||_L1 {axis}", "Sec. 13.1 (Thm 8.1.3)", 1.0, l1_norm(hr), abs_=1e-3)
        )
    # DC-8 short period, Sec. 9.5.
    sp = dc8_short_period()
    ev = np.linalg.eigvals(sp.A)
    checks.append(Check("DC-8 omega_n (rad/s)", "Sec. 9.5", 3.58, float(abs(ev[0])), abs_=0.005))
    checks.append(Check("DC-8 zeta", "Sec. 9.5", 0.753, float(-ev[0].real / abs(ev[0])), abs_=5e-4))
    loop = baseline_loop(sp.A, sp.B, sp.C, sp.thesis_baseline())
    checks.append(Check("DC-8 ||T_xr||_L1", "Sec. 9.5", 7.8, l1_norm(loop.T_xr), abs_=0.05))
    checks.append(
        Check(
            "DC-8 ||T_ur||_L1",
            "Sec. 9.5",
            1.2,
            l1_norm(loop.T_ur),
            erratum="impossible: R(s) is biproper with feedthrough -125, so the norm is >= 125",
        )
    )
    P = lyapunov(sp.A, np.eye(2))
    checks.append(
        Check(
            "DC-8 P[0,0] of A^T P + P A = -I",
            "Sec. 9.5",
            0.2518,
            float(P[0, 0]),
            erratum="the printed P solves A P + P A^T = -I (MATLAB lyap), not the stated equation",
        )
    )
    return checks


def scenario_checks() -> list[Check]:
    """Scenarios S1, S3, S4 of Sec. 12.4 and the nominal rows of Tables 13.1 / 13.2."""
    from adaptflight.scenarios import get_scenario, run_pitch

    s1 = run_pitch(get_scenario("S1")).metrics
    s3 = run_pitch(get_scenario("S3")).metrics
    s4 = run_pitch(get_scenario("S4")).metrics
    return [
        Check(
            "S1 settling time (s)",
            "Fig. 12.6 (about 1.8 s)",
            1.8,
            float(s1["settling_time_s"][0]),
            abs_=0.3,
        ),
        Check("S3 load: reaction time (s)", "Table 13.1", 1.07, s3["reaction_time_s"], abs_=0.12),
        Check("S3 load: max error (deg)", "Table 13.1", 4.61, s3["max_error_deg"], rel=0.05),
        Check("S3 load: average error (deg)", "Table 13.1", 2.80, s3["mean_error_deg"], rel=0.06),
        Check("S4 loss: reaction time (s)", "Table 13.2", 1.11, s4["reaction_time_s"], abs_=0.15),
        Check("S4 loss: max error (deg)", "Table 13.2", 14.03, s4["max_error_deg"], rel=0.05),
        Check("S4 loss: average error (deg)", "Table 13.2", 8.53, s4["mean_error_deg"], rel=0.05),
    ]


def robustness_checks(mc: dict | None = None) -> list[Check]:
    """Monte Carlo means (Tables 12.6, 12.7, 12.10, 12.11) and simulated delay margins."""
    import math as _m

    from adaptflight.analysis.delay_margin import simulated_delay_margin
    from adaptflight.analysis.monte_carlo import monte_carlo_margins
    from adaptflight.controllers.baseline import (
        BacksteppingAttitude,
        CascadeAxisController,
        SingleAxis,
    )
    from adaptflight.plants.quadrotor import PitchAxisPlant
    from adaptflight.scenarios import vehicle
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, SimConfig

    out: list[Check] = []
    for axis, rows in (
        ("Y", (("Table 12.6", "inner", 2.57, 76.74), ("Table 12.7", "outer", 17.07, 78.01))),
        ("Z", (("Table 12.10", "inner", 19.56, 82.56), ("Table 12.11", "outer", 40.93, 74.20))),
    ):
        res = (mc or {}).get(axis.lower()) or monte_carlo_margins(2000, seed=0, axis=axis.lower())
        for table, loop, gm, pm in rows:
            t = res.table(loop)["mean"]
            out.append(
                Check(
                    f"MC {axis} {loop} mean g_m",
                    table,
                    gm,
                    t["g_m"],
                    rel=0.10 if axis == "Y" else 0.15,
                )
            )
            out.append(Check(f"MC {axis} {loop} mean phi_m", table, pm, t["phi_m"], abs_=4.0))

    def tdm(ctrl, case="nominal", n=25):
        loop = Loop(
            plant=PitchAxisPlant(params=vehicle(case)),
            controller=ctrl,
            reference=Step(amplitude=_m.radians(10)),
        )
        return simulated_delay_margin(loop, SimConfig(t_end=40.0), max_extra_samples=n).margin

    out.append(
        Check(
            "TDM cascade, nominal (s)",
            "Table 13.12",
            0.07,
            tdm(CascadeAxisController(u_sat=None)),
            abs_=0.01,
        )
    )
    out.append(
        Check(
            "TDM cascade, min phi_m case (s)",
            "Table 13.12",
            0.03,
            tdm(CascadeAxisController(u_sat=None), "worst"),
            abs_=0.01,
        )
    )
    out.append(
        Check(
            "TDM backstepping, nominal (s)",
            "Sec. 13.7.1",
            0.14,
            tdm(SingleAxis(controller=BacksteppingAttitude(model=nominal_params().attitude_model))),
            abs_=0.02,
        )
    )
    return out


# Tables 12.6-12.13 as printed: statistic -> (g_m, phi_m, tau_m, settling, overshoot %)
_MC_TABLES = {
    ("y", "inner"): (
        "Table 12.6",
        {
            "mean": (2.57, 76.74, 0.09, 1.01, 1.35),
            "std": (0.52, 8.97, 0.03, 0.25, 3.02),
            "best": (3.86, 91.71, 0.16, 0.62, 0.00),
            "worst": (1.55, 47.57, 0.02, 1.68, 19.24),
        },
    ),
    ("y", "outer"): (
        "Table 12.7",
        {
            "mean": (17.07, 78.01, 0.89, 1.83, 0.26),
            "std": (1.24, 1.02, 0.02, 0.05, 0.26),
            "max": (19.64, 80.41, 0.95, 1.97, 0.86),
            "min": (13.23, 75.57, 0.83, 1.71, 0.00),
        },
    ),
    ("z", "inner"): (
        "Table 12.10",
        {
            "mean": (19.56, 82.56, 0.55, 2.59, 0.06),
            "std": (3.10, 2.76, 0.05, 1.29, 0.21),
            "max": (27.05, 88.50, 0.67, 5.00, 1.29),
            "min": (13.30, 75.89, 0.44, 0.95, 0.00),
        },
    ),
    ("z", "outer"): (
        "Table 12.11",
        {
            "mean": (40.93, 74.20, 1.00, 1.92, 0.80),
            "std": (3.43, 2.04, 0.03, 0.13, 0.44),
            "max": (48.26, 78.68, 1.08, 2.59, 21.13),
            "min": (33.28, 69.05, 0.90, 1.62, 0.00),
        },
    ),
}
# Tables 12.8/12.9/12.12/12.13: case -> (tau, I, A, g_m, phi_m, tau_m)
_MC_EXTREMES = {
    ("y", "inner"): (
        "Table 12.8",
        {
            "min phi_m": (0.05, 0.03, -0.03, 1.55, 47.57, 0.03),
            "min g_m": (0.05, 0.03, -0.03, 1.55, 47.57, 0.03),
        },
    ),
    ("y", "outer"): (
        "Table 12.9",
        {
            "min phi_m": (0.10, 0.04, -0.06, 18.83, 75.57, 0.88),
            "min g_m": (0.05, 0.03, -0.03, 13.23, 80.41, 0.90),
        },
    ),
    ("z", "inner"): (
        "Table 12.12",
        {
            "min phi_m": (0.10, 0.04, -0.01, 19.87, 75.89, 0.44),
            "min g_m": (0.05, 0.04, -0.01, 13.30, 83.91, 0.47),
        },
    ),
    ("z", "outer"): (
        "Table 12.13",
        {
            "min phi_m": (0.10, 0.06, -0.01, 46.52, 69.05, 0.90),
            "min g_m": (0.05, 0.04, -0.01, 33.28, 77.65, 1.01),
        },
    ),
}
_COLS = ("g_m", "phi_m", "tau_m", "settling_time", "overshoot")


def monte_carlo_table_checks(mc: dict) -> list[Check]:
    """Every cell of Tables 12.6-12.13 beside ours, as soft checks (the thesis does not state
    its sampling; the judged checks are the means in :func:`robustness_checks`)."""
    out = []
    for (axis, loop), (table, rows) in _MC_TABLES.items():
        t = mc[axis].table(loop)
        better = {
            "g_m": "max",
            "phi_m": "max",
            "tau_m": "max",
            "settling_time": "min",
            "overshoot": "min",
        }
        for stat, values in rows.items():
            for col, th in zip(_COLS, values, strict=True):
                key = stat
                if stat in ("best", "worst"):
                    key = (
                        better[col]
                        if stat == "best"
                        else ("min" if better[col] == "max" else "max")
                    )
                out.append(
                    Check(f"{axis.upper()} {loop} {stat} {col}", table, th, t[key][col], soft=True)
                )
    for (axis, loop), (table, rows) in _MC_EXTREMES.items():
        ex = mc[axis].extremes(loop)
        for case, values in rows.items():
            ours = ex[case]
            for name, th in zip(
                ("tau_motor", "inertia", "damping", "g_m", "phi_m", "tau_m"), values, strict=True
            ):
                out.append(
                    Check(f"{axis.upper()} {loop} {case}: {name}", table, th, ours[name], soft=True)
                )
    return out


def augmentation_checks() -> list[Check]:
    """Thresholds of the augmented L1 reference system (Figs. 10.1, 10.2; Theorem 10.4.2)."""
    from adaptflight.analysis.augmentation import l1_reference_threshold

    sp = dc8_short_period()
    theta, lam = sp.thesis_uncertainty
    R = sp.thesis_baseline()
    K = np.linspace(1, 400, 400)

    def k_min(lam_t, th):
        return l1_reference_threshold(sp.A, sp.B, sp.C, R, lam_t, th, K).K_min

    slip = (
        "reproduced with lambda~ = +0.5 ({:.1f}); the stated lambda~ = Lambda - 1 = -0.5 gives ours"
    )
    return [
        Check(
            "L1 ref. system K threshold, Lambda = 1",
            "Fig. 10.1",
            225.5,
            k_min(0.0, [-50, -50]),
            abs_=0.5,
        ),
        Check(
            "L1 ref. system K threshold, Lambda = 0.5",
            "Fig. 10.1",
            223.0,
            k_min(-0.5, [-50, -50]),
            erratum=slip.format(k_min(0.5, [-50, -50])),
        ),
        Check(
            "L1 ideal system K threshold (true values)",
            "Fig. 10.2",
            25.0,
            k_min(-0.5, lam * theta),
            erratum=slip.format(k_min(0.5, lam * theta)),
        ),
    ]


# Tables 13.1-13.8 (reaction s, max deg, average deg) and the tolerances of spec part 4 Sec. 17
_CH13 = {
    ("S3", "mrac"): ("Table 13.1", (0.32, 0.91, 0.25), (0.1, 0.6, 0.7)),
    ("S4", "mrac"): ("Table 13.2", (0.31, 2.71, 1.04), (0.1, 0.6, 0.4)),
    ("S3", "l1"): ("Table 13.4", (0.35, 0.93, 0.37), (0.1, 0.6, 0.6)),
    ("S4", "l1"): ("Table 13.5", (0.36, 2.78, 1.10), (0.1, 0.6, 0.6)),
    ("S3", "l1pwc"): ("Table 13.7", (0.48, 0.91, 0.40), (0.2, 0.5, 0.3)),
    ("S4", "l1pwc"): ("Table 13.8", (0.47, 2.71, 1.20), (0.2, 0.3, 0.15)),
}
# sup_t |e| (rad/s), Sec. 13.2.5, 13.3.3, 13.5.3
_SUP_E = {
    ("S3", "mrac"): 0.12,
    ("S4", "mrac"): 3.5,
    ("S3", "l1"): 0.04,
    ("S4", "l1"): 0.11,
    ("S3", "l1pwc"): 0.19,
    ("S4", "l1pwc"): 0.2,
}
# Table 13.12 (nominal, minimum phi_m case), s
_TDM = {"mrac": (0.03, 0.01), "l1": (0.03, 0.02), "l1pwc": (0.03, 0.03)}
_NAMES = {"mrac": "MRAC", "l1": "L1", "l1pwc": "L1 PWC", "baseline": "nominal"}


def quadrotor_adaptive_checks() -> list[Check]:
    """Ch. 13: Tables 13.1-13.12, the improvements of Fig. 13.25 and the L1 filter design of
    Fig. 13.6 (desired response: the same controller without the disturbance)."""
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.case_analysis import case_delay_margin
    from adaptflight.scenarios.cases import get_case
    from adaptflight.scenarios.pitch_designs import PitchDesign, l1_filter_design, pitch_controller
    from adaptflight.sim.metrics import improvement

    out = []
    met = {}
    for sc_name in ("S3", "S4"):
        sc = get_scenario(sc_name)
        for scheme in ("baseline", *_TDM):
            ctrl = pitch_controller(PitchDesign(scheme=scheme), prefilter=sc.prefilter)
            met[sc_name, scheme] = run_pitch(sc, ctrl).metrics
    cols = ("reaction_time_s", "max_error_deg", "mean_error_deg")
    for (sc_name, scheme), (table, th, tol) in _CH13.items():
        m = met[sc_name, scheme]
        kind = "load" if sc_name == "S3" else "loss"
        for col, t_, tl, unit, absolute in zip(
            cols, th, tol, ("s", "deg", "deg"), (True, False, False), strict=True
        ):
            label = f"{_NAMES[scheme]} {kind}: {col.replace('_', ' ')} ({unit})"
            out.append(
                Check(
                    label,
                    table,
                    t_,
                    m[col],
                    abs_=tl if absolute else 0.0,
                    rel=0.0 if absolute else tl,
                )
            )
        sup = _SUP_E[sc_name, scheme]
        out.append(
            Check(
                f"{_NAMES[scheme]} {kind}: sup |e| (rad/s)",
                "Sec. 13.2.5" if scheme == "mrac" else "Sec. 13.3.3/13.5.3",
                sup,
                m["observer_error_max_rad_s"],
                rel=0.5,
                erratum="printed 3.5 rad/s, implausible beside 0.11-0.2 of the other schemes: "
                "0.35 (spec part 4 Sec. 14 item 9)"
                if sup == 3.5
                else "",
                reason="our PWC law drives e to about 0 every tick; the thesis's implementation "
                "detail is not given"
                if scheme == "l1pwc"
                else "",
            )
        )
    out.append(
        Check(
            "Nominal load: max error (deg), comparison table",
            "Table 13.10",
            4.10,
            met["S3", "baseline"]["max_error_deg"],
            rel=0.05,
            erratum="4.10 contradicts 4.61 of Tables 13.1, 13.4 and 13.7 (spec part 4 Sec. 14, 8)",
        )
    )
    # Fig. 13.25: improvement over the nominal controller, %, from the thesis tables (nominal max
    # 4.61) vs ours; image-only figure, so soft
    nominal = {"S3": (1.07, 4.61, 2.80), "S4": (1.11, 14.03, 8.53)}
    for (sc_name, scheme), (_table, th, _tol) in _CH13.items():
        kind = "load" if sc_name == "S3" else "loss"
        base = met[sc_name, "baseline"]
        for col, t_, n_ in zip(cols, th, nominal[sc_name], strict=True):
            ours = float(improvement(base[col], met[sc_name, scheme][col])["percent"])
            out.append(
                Check(
                    f"Fig. 13.25 {_NAMES[scheme]} {kind}: {col.replace('_', ' ')} improvement (%)",
                    "Fig. 13.25 (from the tables)",
                    float(improvement(n_, t_)["percent"]),
                    ours,
                    soft=True,
                    soft_reason="image-only figure",
                )
            )

    for scheme, (tn, tw) in _TDM.items():
        # Table 13.12 procedure at the thesis's 10 ms resolution
        tdm = case_delay_margin(get_case(f"pitch-load-{scheme}"), resolution=0.01, max_delay=0.12)
        for case, t_ in (("nominal", tn), ("worst", tw)):
            label = "nominal" if case == "nominal" else "min phi_m case"
            out.append(
                Check(
                    f"TDM {_NAMES[scheme]}, {label} (s)",
                    "Table 13.12",
                    t_,
                    tdm[case].margin,
                    abs_=0.01,
                    reason="under delay alpha2_hat falls and alpha1_hat rises to its bound, so "
                    "adaptation widens the margin (the spec's own reproduction: 0.08/0.07)",
                )
            )
    sweep = l1_filter_design()
    out.append(
        Check(
            "L1 filter: K where G_d G_1 loses stability",
            "Fig. 13.6",
            61.0,
            sweep.K_unstable,
            abs_=4.0,
        )
    )
    finite = np.isfinite(sweep.norm)
    out.append(
        Check(
            "L1 filter: K minimising ||G_d G_1||_L1",
            "Fig. 13.6",
            5.4,
            float(sweep.K[finite][np.argmin(sweep.norm[finite])]),
            rel=0.2,
            reason="our norm rises monotonically in K: its smallest value is the grid's first "
            "point (an edge, not an optimum)",
        )
    )
    return out


def experiment_checks() -> list[Check]:
    """Sec. 13.4 (full vehicle, FS1 with L1) and Ch. 14 (the pitch rig replays)."""
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle
    from adaptflight.scenarios.rig import RigScenario, ThrottleModel, run_rig

    fs1 = run_full_vehicle(FullVehicleScenario()).metrics
    tm = ThrottleModel()
    rig = {
        (e, a): run_rig(RigScenario(experiment=e, adaptive=a)).metrics
        for e in ("steady", "pulse")
        for a in (True, False)
    }

    def ratio(e, key):
        return rig[e, True][key] / rig[e, False][key]

    return [
        Check("FS1 with L1: altitude drop (m)", "Sec. 13.4, Fig. 13.17", 0.8,
              fs1["altitude_drop_m"], abs_=0.3,
              reason="the thesis's position loops are not given: the drop is set by our "
              "vertical gains"),
        Check("FS1 with L1: max observer error p (rad/s)", "Sec. 13.4, Fig. 13.20", 0.12,
              fs1["observer_error_max_rad_s"][0], rel=0.5),
        Check("rig: hover throttle T_h (%)", "Eq. (14.3)", 50.96, tm.hover_throttle, abs_=0.01),
        Check("rig: thrust fraction gamma^2 at d = -12 %", "Sec. 14.1 (about 34 % loss)", 0.66,
              tm.gamma(-12.0) ** 2, abs_=0.002),
        Check("rig E1: MSE adaptive / nominal", "Sec. 14.3 (40/50.2; printed 0.72)", 40 / 50.2,
              ratio("steady", "mse_deg2"), soft=True, soft_reason="qualitative: ratio < 1"),
        Check("rig E1: control L2 adaptive / nominal", "Sec. 14.3 (3.42/3.49)", 3.42 / 3.49,
              ratio("steady", "control_l2"), rel=0.1),
        Check("rig E2: MSE adaptive / nominal", "Sec. 14.3 (19.43/23.77)", 19.43 / 23.77,
              ratio("pulse", "mse_deg2"), soft=True, soft_reason="qualitative: ratio < 1"),
        Check("rig E2: control L2 adaptive / nominal", "Sec. 14.3 (4.08/3.90)", 4.08 / 3.90,
              ratio("pulse", "control_l2"), rel=0.1),
    ]  # fmt: skip


def all_checks(include_tables: bool = False, progress=None, mc: dict | None = None) -> list[Check]:
    """Every reproduction check implemented so far (``include_tables``: every Monte Carlo cell).

    ``progress(stage, done, total)``, if given, is called before each stage (for a progress bar).
    ``mc``: the Monte Carlo margins ``{"y": ..., "z": ...}`` of
    ``monte_carlo_margins(2000, seed=0, axis=a)`` if the caller already has them.
    """
    from adaptflight.analysis.monte_carlo import monte_carlo_margins

    stages = [
        ("Ch. 12 Monte Carlo margins (2 x 2000 vehicles)", None),
        ("Ch. 9/12 nominal design", nominal_design_checks),
        ("Ch. 12 scenarios S1-S4", scenario_checks),
        ("Ch. 12 robustness", None),
        ("Ch. 9/10 augmentation (DC-8)", augmentation_checks),
        ("Ch. 13 adaptive quadrotor", quadrotor_adaptive_checks),
        ("Ch. 14 rig experiments", experiment_checks),
    ]
    if include_tables:
        stages.append(("Tables 12.6-12.13", None))
    out: list[Check] = []
    for i, (label, fn) in enumerate(stages):
        if progress is not None:
            progress(label, i, len(stages))
        if i == 0:
            if mc is None:
                mc = {a: monte_carlo_margins(2000, seed=0, axis=a) for a in ("y", "z")}
        elif label == "Ch. 12 robustness":
            out += robustness_checks(mc)
        elif label.startswith("Tables"):
            out += monte_carlo_table_checks(mc)
        else:
            out += fn()
    if progress is not None:
        progress("done", len(stages), len(stages))
    return out
