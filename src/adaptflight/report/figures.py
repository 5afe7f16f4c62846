"""Figures of the reproduction report (matplotlib, written to files; no display needed).

``reference_norm_curves`` / ``plot_reference_norms``: the augmented L1 reference-system gain
``||G_d G_1||_L1`` (``r -> x_ref``, Theorem 10.4.2) against the filter gain ``K`` of
``C(s) = K/(s + K)`` for the DC-8 cases of Figs. 10.1 and 10.2; ``inf`` where the reference system
is unstable, so each curve starts at its threshold (thesis: 223, 225.5, ~25).

``plot_l1_filter_design``: Fig. 13.6, ``||G_d G_1||_L1`` of the pitch L1 design against ``K``.
``plot_pitch_comparison``: S3/S4 pitch error of every scheme against the desired response, with
the fault onset marked (Figs. 13.2-13.5, 13.7-13.10, 13.21-13.24).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from adaptflight.analysis.augmentation import first_order_filter_ss, l1_reference_gain
from adaptflight.plants import dc8_short_period
from adaptflight.validate import one_of

__all__ = [
    "FIGURE_GROUPS",
    "all_figures",
    "figure_groups",
    "flatten_figures",
    "plot_bode_margins",
    "plot_case",
    "plot_delay_margin",
    "plot_histograms",
    "plot_improvements",
    "plot_trajectory_3d",
    "plot_l1_filter_design",
    "plot_pitch_comparison",
    "plot_reference_norms",
    "reference_norm_curves",
]


def _cases() -> dict[str, tuple[float, np.ndarray]]:
    """``label -> (lambda~, theta~)``; Fig. 10.1 with both readings of the sign of lambda~."""
    theta, _ = dc8_short_period().thesis_uncertainty
    worst = np.array([-50.0, -50.0])
    return {
        "Fig. 10.1, Lambda = 0.5, lambda~ = -0.5 (stated)": (-0.5, worst),
        "Fig. 10.1, Lambda = 0.5, lambda~ = +0.5 (thesis numbers)": (0.5, worst),
        "Fig. 10.1, Lambda = 1": (0.0, worst),
        "Fig. 10.2, true values, lambda~ = -0.5 (stated)": (-0.5, 0.5 * np.asarray(theta)),
        "Fig. 10.2, true values, lambda~ = +0.5": (0.5, 0.5 * np.asarray(theta)),
    }


def reference_norm_curves(K: np.ndarray) -> dict[str, np.ndarray]:
    """``||G_d G_1||_L1`` at each ``K`` (``(n_K,)``, ``inf`` where unstable) for every case."""
    from adaptflight.lti import as_ss

    sp = dc8_short_period()
    R = as_ss(sp.thesis_baseline())  # converted once, not at each of the 600 points
    K = np.asarray(K, float)
    return {
        label: np.array(
            [l1_reference_gain(sp.A, sp.B, sp.C, R, first_order_filter_ss(k), lam, th) for k in K]
        )
        for label, (lam, th) in _cases().items()
    }


def plot_reference_norms(path: str | Path, K: np.ndarray | None = None, svg: bool = False) -> Path:
    """Write the ``||G_d G_1||_L1``-vs-``K`` figure to ``path`` (any matplotlib format)."""
    plt = _pyplot()
    K = np.geomspace(10.0, 1000.0, 120) if K is None else np.asarray(K, float)
    curves = reference_norm_curves(K)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for label, g in curves.items():
        ax.loglog(K, np.where(np.isfinite(g), g, np.nan), label=label)
    # the thesis's thresholds, same quantity (Fig. 10.1: K ~ 223; Fig. 10.2: K ~ 25)
    for k_th, text in ((223.0, "thesis Fig. 10.1: K = 223"), (25.0, "thesis Fig. 10.2: K ~ 25")):
        ax.axvline(k_th, color="0.35", ls="--", lw=0.9, label=text)
    ax.set_xlabel("filter gain K of C(s) = K/(s+K)")
    ax.set_ylabel("||G_d G_1||_L1  (r -> x_ref)")
    ax.set_title("Augmented L1 reference system, DC-8 (Thm 10.4.2; Figs. 10.1, 10.2)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path, svg)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, svg: bool = False) -> Path:
    """Write ``path`` (and the same figure as ``.svg`` beside it when ``svg``), then close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    if svg:
        fig.savefig(path.with_suffix(".svg"), bbox_inches="tight")
    plt.close(fig)
    return path


def plot_l1_filter_design(path: str | Path, svg: bool = False) -> Path:
    """Fig. 13.6: ``||G_d G_1||_L1`` against ``K`` (inf where the reference system is unstable),
    with the chosen K = 9 and the stability limits of ``G_d G_1`` and of ``C(s)`` marked."""
    from adaptflight.scenarios.pitch_designs import l1_filter_design

    plt = _pyplot()
    sw = l1_filter_design()  # the default grid, shared with the report's check
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.semilogy(sw.K, np.where(np.isfinite(sw.norm), sw.norm, np.nan), label="||G_d G_1||_L1")
    ax.axvline(9.0, color="k", ls="--", lw=0.8, label="chosen K = 9")
    ax.axvline(sw.K_unstable, color="r", ls=":", label=f"G_d G_1 unstable, K = {sw.K_unstable:.1f}")
    ax.axvline(
        sw.K_filter_unstable,
        color="m",
        ls=":",
        label=f"C(s) unstable, K = {sw.K_filter_unstable:.1f}",
    )
    # the thesis's values of the same quantities (Fig. 13.6: unstable near K = 61, optimum 5.4)
    ax.axvline(61.0, color="0.35", ls="--", lw=0.9, label="thesis: G_d G_1 unstable, K ~ 61")
    ax.axvline(5.4, color="0.35", ls="-.", lw=0.9, label="thesis: optimum K ~ 5.4")
    ax.set_xlabel("filter gain K")
    ax.set_ylabel("||G_d G_1||_L1")
    ax.set_title("Pitch L1 filter design (Fig. 13.6; alpha1 = -0.02, alpha2 = 0.21)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_pitch_comparison(path: str | Path, scenario: str = "S4", svg: bool = False) -> Path:
    """Pitch error ``Theta_des - Theta`` (deg) of the baseline and each adaptive scheme in S3/S4,
    with the fault onset marked."""
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    plt = _pyplot()
    sc = get_scenario(scenario)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for scheme in ("baseline", "mrac", "l1", "l1pwc"):
        res = run_pitch(sc, pitch_controller(PitchDesign(scheme=scheme))).result
        err = np.degrees(res["y"][1, :, 0] - res["y"][0, :, 0])
        ax.plot(res.t, err, label=scheme)
    ax.axvline(sc.t_dist, color="k", ls="--", lw=0.8, label="fault onset")
    ax.set_xlim(sc.t_dist - 1.0, sc.t_dist + 5.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("Theta_des - Theta (deg)")
    kind = "0.077 N m load" if sc.disturbance == "load" else "30 % thrust loss of motor 1"
    ax.set_title(f"{scenario}: {kind}, worst-case vehicle")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_case(res, path: str | Path, svg: bool = False) -> Path:
    """Time response of a case (:class:`~adaptflight.scenarios.cases.CaseResult`): the regulated
    output with its reference, the command, and the estimates when there are any; the fault
    onset marked."""
    plt = _pyplot()
    r, sc = res.result, res.case.scenario
    keys = [k for k in ("theta", "lambda", "omega", "sigma", "zeta") if k in r.signals]
    fig, axes = plt.subplots(3 if keys else 2, 1, figsize=(8, 7 if keys else 5), sharex=True)
    y = r["y"][0]
    if y.shape[1] >= 12:  # 6-DOF: position (m) and attitude (deg)
        axes[0].plot(r.t, -y[:, 2], label="altitude (m)")
        axes[0].plot(r.t, y[:, 0], label="North (m)")
        axes[0].plot(r.t, y[:, 1], label="East (m)")
    else:
        scale = 1.0 if type(sc).__name__ == "DC8Scenario" else 180 / np.pi
        axes[0].plot(r.t, scale * r["y"][0, :, 0], label="angle (deg)")
        axes[0].plot(r.t, scale * r["r"][0, :, 0], "--", label="reference (deg)")
        if y.shape[1] >= 2:
            axes[0].plot(r.t, scale * y[:, 1], lw=0.8, label="rate (deg/s)")
    axes[1].plot(r.t, r["u"][0], lw=0.8)
    axes[1].set_ylabel("command u")
    if keys:
        for k in keys:
            v = r[k][0]
            for j in range(v.shape[1]):
                axes[2].plot(r.t, v[:, j], lw=0.8, label=f"{k}_hat[{j}]")
        axes[2].set_ylabel("estimates")
        axes[2].legend(fontsize=7, ncol=3)
    onset = getattr(sc, "t_dist", None) or getattr(sc, "t_loss", None)
    if onset is None and hasattr(sc, "times"):  # the pitch rig: the throttle offset
        onset = sc.times[0]
    for ax in axes:
        if onset is not None and getattr(sc, "disturbance", "x") is not None:
            ax.axvline(onset, color="k", ls=":", lw=0.8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{res.case.id} ({res.status})")
    axes[-1].set_xlabel("t (s)")
    return _save(fig, path, svg)


def plot_bode_margins(path: str | Path, axis: str = "y", svg: bool = False) -> Path:
    """Bode plot of the inner (rate) loop of the nominal cascade, with the exact delay of the
    computation and the ZOH, gain and phase crossovers and margins marked (Table 12.4)."""
    from adaptflight.analysis import axis_loops
    from adaptflight.lti import loop_margins
    from adaptflight.plants.quadrotor import nominal_params

    plt = _pyplot()
    loops = axis_loops(nominal_params(), axis)
    L, T = loops.inner_rational, loops.loop_delay
    m = loop_margins(L, delay=T)
    w = np.logspace(-1, 3, 800)
    resp = np.array([complex(L(1j * x)) for x in w]) * np.exp(-1j * w * T)
    mag = 20 * np.log10(np.abs(resp))
    ph = np.degrees(np.unwrap(np.angle(resp)))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
    a1.semilogx(w, mag)
    a1.axhline(0, color="k", lw=0.6)
    a1.axvline(m.w_gc, color="g", ls=":", label=f"w_gc {m.w_gc:.3g} rad/s")
    a1.set_ylabel("|L| (dB)")
    a1.set_title(
        f"Inner loop {axis.upper()}: GM {m.gain_margin:.3g}, PM {m.phase_margin_deg:.3g} deg, "
        f"DM {m.delay_margin:.3g} s (Table 12.4)"
    )
    a1.legend(fontsize=8)
    a2.semilogx(w, ph)
    a2.axhline(-180, color="k", lw=0.6)
    a2.axvline(m.w_pc, color="r", ls=":", label=f"w_pc {m.w_pc:.3g} rad/s")
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("w (rad/s)")
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    return _save(fig, path, svg)


#: Tables 12.4 / 12.5 (w_gc rad/s, PM deg, GM absolute), for the overlays of the Bode plots.
_THESIS_MARGINS = {
    ("inner", "x"): (20.4, 84.5, 2.84), ("inner", "y"): (20.4, 84.5, 2.84),
    ("inner", "z"): (2.65, 86.9, 23.9), ("outer", "x"): (1.51, 78.3, 24.55),
    ("outer", "y"): (1.51, 78.3, 24.55), ("outer", "z"): (1.29, 74.9, 54.95),
}  # fmt: skip


def plot_loop_bode(path: str | Path, loop: str = "outer", axis: str = "y",
                   svg: bool = False) -> Path:  # fmt: skip
    """Bode plot of the ``inner`` (rate) or ``outer`` (angle) loop of ``axis`` with its margins
    and the thesis's crossover marked (Figs. 12.3/12.4 beside Tables 12.4/12.5)."""
    from adaptflight.analysis import axis_loops
    from adaptflight.lti import loop_margins
    from adaptflight.plants.quadrotor import nominal_params

    plt = _pyplot()
    loops = axis_loops(nominal_params(), axis)
    w = np.logspace(-2, 3, 900)
    if loop == "inner":
        m = loop_margins(loops.inner_rational, delay=loops.loop_delay)
        resp = loops.inner(1j * w)
    else:
        m = loop_margins(loops.outer, omega_range=(1e-3, 1e4))
        resp = loops.outer(1j * w)
    wgc_t, pm_t, gm_t = _THESIS_MARGINS[(loop, axis)]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
    a1.semilogx(w, 20 * np.log10(np.abs(resp)))
    a1.axhline(0, color="k", lw=0.6)
    a1.axvline(m.w_gc, color="g", ls=":", label=f"ours: w_gc {m.w_gc:.3g} rad/s")
    a1.axvline(wgc_t, color="k", ls="--", lw=0.8, label=f"thesis: w_gc {wgc_t:g} rad/s")
    a1.set_ylabel("|L| (dB)")
    a1.set_title(f"{loop.capitalize()} loop {axis.upper()}: GM {m.gain_margin:.3g} (thesis "
                 f"{gm_t:g}), PM {m.phase_margin_deg:.3g} deg (thesis {pm_t:g})")  # fmt: skip
    a1.legend(fontsize=8)
    a2.semilogx(w, np.degrees(np.unwrap(np.angle(resp))))
    a2.axhline(-180, color="k", lw=0.6)
    a2.axvline(m.w_pc, color="r", ls=":", label=f"w_pc {m.w_pc:.3g} rad/s")
    a2.set(ylabel="phase (deg)", xlabel="w (rad/s)")
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    return _save(fig, path, svg)


def plot_backstepping_filter(path: str | Path, svg: bool = False) -> Path:
    """Fig. 13.29: ``||G_d||_L1`` against ``K`` of the L1 PWC backstepping design (infinite where
    ``C(s)`` is unstable), the thesis's choice ``K = 9`` marked."""
    from adaptflight.scenarios.pitch_designs import backstepping_filter_design

    plt = _pyplot()
    K, norm = backstepping_filter_design(np.linspace(0.5, 60.0, 120))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.semilogy(K, np.where(np.isfinite(norm), norm, np.nan))
    ax.axvline(9.0, color="k", ls="--", lw=0.8, label="thesis: K = 9")
    ax.set(
        xlabel="K (rad/s)",
        ylabel="||G_d||_L1",
        title="Fig. 13.29: L1 norm of G_d (finite: the reference system is stable)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_rig_thrust_loss(path: str | Path, svg: bool = False) -> Path:
    """Fig. 14.2: the thrust factor ``gamma^2`` of the rig's throttle offset ``d`` at hover
    (Eq. (14.6)), with the thesis's point ``d = -12 %`` -> about 34 % loss marked."""
    from adaptflight.scenarios.rig import ThrottleModel

    plt = _pyplot()
    tm = ThrottleModel()
    d = np.linspace(-40.0, 40.0, 161)
    g2 = np.array([tm.gamma(x) ** 2 for x in d])
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(d, g2, label="gamma^2 (Eq. (14.6))")
    ax.plot([-12.0], [0.66], "kx", ms=9, mew=2, label="thesis: d = -12 %, about 34 % loss")
    ax.set(
        xlabel="throttle offset d (%)",
        ylabel="gamma^2 (thrust factor)",
        title="Fig. 14.2: loss of thrust due to d in hover",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_delay_margin(
    results: dict, path: str | Path, svg: bool = False, thesis: dict | None = None
) -> Path:
    """Delay-margin curves: final tracking error against the extra delay, per loop (label ->
    :class:`~adaptflight.analysis.delay_margin.DelayMarginResult`), margins marked; ``thesis``
    (label -> margin, s) overlays the thesis's margins of the same loops (Table 13.12)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for label, r in results.items():
        err = np.where(np.isfinite(r.tail_error), np.degrees(r.tail_error), np.nan)
        (line,) = ax.semilogy(1e3 * r.delays, err, "o-", ms=3, label=f"{label}: {r.describe()}")
        ax.axvline(1e3 * r.margin, color=line.get_color(), ls=":", lw=0.8)
        if thesis and label in thesis:
            ax.axvline(1e3 * thesis[label], color=line.get_color(), ls="--", lw=1.2,
                       label=f"thesis {label}: {thesis[label]:.2f} s")  # fmt: skip
    ax.set_xlabel("extra delay (ms)")
    ax.set_ylabel("max |Theta - target| over the last 5 s (deg)")
    ax.set_title("Time-delay margin by simulation (Table 13.12)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_histograms(columns: dict, path: str | Path, svg: bool = False) -> Path:
    """Monte Carlo histograms, one panel per metric (label -> 1-D array, NaN ignored)."""
    plt = _pyplot()
    k = len(columns)
    fig, axes = plt.subplots(1, k, figsize=(3.2 * k, 3.2), squeeze=False)
    for ax, (label, v) in zip(axes[0], columns.items(), strict=True):
        v = np.asarray(v, float)
        ax.hist(v[np.isfinite(v)], bins=40)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("runs")
    return _save(fig, path, svg)


def plot_improvements(
    percent: dict, path: str | Path, svg: bool = False, thesis: dict | None = None
) -> Path:
    """Improvement bars like Fig. 13.25: scheme -> (reaction, max, average) percentages;
    ``thesis`` (same keys) overlays the thesis's percentages as black markers."""
    plt = _pyplot()
    names = list(percent)
    x = np.arange(3)
    wd = 0.8 / max(len(names), 1)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for i, n in enumerate(names):
        ax.bar(x + i * wd, percent[n], wd, label=n)
        if thesis and n in thesis:
            ax.plot(x + i * wd, thesis[n], "k_", ms=10, mew=2,
                    label="thesis (from its tables)" if i == 0 else None)  # fmt: skip
    ax.set_xticks(x + wd * (len(names) - 1) / 2, ["reaction time", "max error", "average error"])
    ax.set_ylabel("improvement over the nominal controller (%)")
    ax.set_ylim(0, 100)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def plot_trajectory_3d(res, path: str | Path, svg: bool = False) -> Path:
    """3-D trajectory (North, East, altitude) of a 6-DOF run (its first run)."""
    plt = _pyplot()
    y = res["y"][0]
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(y[:, 0], y[:, 1], -y[:, 2])
    ax.scatter([y[0, 0]], [y[0, 1]], [-y[0, 2]], color="g", label="start")
    ax.scatter([y[-1, 0]], [y[-1, 1]], [-y[-1, 2]], color="r", label="end")
    ax.set_xlabel("North (m)")
    ax.set_ylabel("East (m)")
    ax.set_zlabel("altitude (m)")
    ax.legend(fontsize=8)
    return _save(fig, path, svg)


def _bode_figures(d: Path, svg: bool) -> dict:
    return {
        "Table 12.4: Bode plot of the pitch rate loop with its margins": plot_bode_margins(
            d / "bode_inner_y.png", "y", svg
        ),
        "Table 12.4 (Fig. 12.3): Bode plot of the yaw (Z) rate loop": plot_loop_bode(
            d / "bode_inner_z.png", "inner", "z", svg
        ),
        "Table 12.5 (Fig. 12.4): Bode plot of the pitch angle (outer) loop": plot_loop_bode(
            d / "bode_outer_y.png", "outer", "y", svg
        ),
        "Table 12.5 (Fig. 12.4): Bode plot of the yaw angle (outer) loop": plot_loop_bode(
            d / "bode_outer_z.png", "outer", "z", svg
        ),
    }


def _norm_figures(d: Path, svg: bool) -> dict:
    return {
        "Fig. 13.29: L1 norm of G_d against K (backstepping L1 PWC design)": (
            plot_backstepping_filter(d / "backstepping_filter_fig_13_29.png", svg)
        ),
        "Fig. 14.2: rig thrust loss against the throttle offset": plot_rig_thrust_loss(
            d / "rig_thrust_loss_fig_14_2.png", svg
        ),
        "Figs. 10.1/10.2: DC-8 reference-system gain against K": plot_reference_norms(
            d / "l1_reference_norm_vs_K.png", svg=svg
        ),
    }


def _pitch_design_figures(d: Path, svg: bool) -> dict:
    return {
        "Fig. 13.6: pitch L1 filter design": plot_l1_filter_design(
            d / "pitch_l1_filter_design.png", svg
        ),
        "Tables 13.1/13.4/13.7, S3 (load): pitch error of every scheme": plot_pitch_comparison(
            d / "pitch_S3_schemes.png", "S3", svg
        ),
        "Tables 13.2/13.5/13.8, S4 (loss): pitch error of every scheme": plot_pitch_comparison(
            d / "pitch_S4_schemes.png", "S4", svg
        ),
    }


def _improvement_figures(d: Path, svg: bool) -> dict:
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.cases import get_case
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
    from adaptflight.sim.metrics import improvement

    pct, pct_thesis = {}, {}
    for sc_name in ("S3", "S4"):
        sc = get_scenario(sc_name)
        base = run_pitch(sc, pitch_controller(PitchDesign(scheme="baseline"))).metrics
        for scheme in ("mrac", "l1", "l1pwc"):
            m = run_pitch(sc, pitch_controller(PitchDesign(scheme=scheme))).metrics
            keys = ("reaction_time_s", "max_error_deg", "mean_error_deg")
            pct[f"{scheme.upper()} {sc_name}"] = [
                float(improvement(base[k], m[k])["percent"]) for k in keys
            ]
            case = get_case(f"pitch-{'load' if sc_name == 'S3' else 'loss'}-{scheme}")
            nominal = get_case(f"pitch-{'load' if sc_name == 'S3' else 'loss'}-baseline")
            pct_thesis[f"{scheme.upper()} {sc_name}"] = [
                float(improvement(nominal.thesis[k], case.thesis[k])["percent"]) for k in keys
            ]
    return {
        "Fig. 13.25: improvement over the nominal controller": plot_improvements(
            pct, d / "improvements_fig_13_25.png", svg, thesis=pct_thesis
        )
    }


def _delay_margin_figures(d: Path, svg: bool) -> dict:
    from adaptflight.scenarios.case_analysis import case_delay_margin
    from adaptflight.scenarios.cases import get_case

    tdm = {}
    for scheme in ("baseline", "mrac", "l1", "l1pwc"):
        r = case_delay_margin(get_case(f"pitch-load-{scheme}"), ("worst",))
        tdm[f"{scheme}, worst"] = r["worst"]
    tdm_thesis = {"baseline, worst": 0.03, "mrac, worst": 0.01, "l1, worst": 0.02,
                  "l1pwc, worst": 0.03}  # Table 13.12, min phi_m case  # fmt: skip
    return {
        "Table 13.12: delay-margin curves (minimum phi_m vehicle, 5 ms)": plot_delay_margin(
            tdm, d / "delay_margin_curves.png", svg, thesis=tdm_thesis
        )
    }


def _monte_carlo_figures(d: Path, svg: bool) -> dict:
    from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    s4 = get_scenario("S4")
    veh = sample_vehicles(np.random.default_rng(0), 500, s4.vehicle)
    cols = {}
    for scheme in ("baseline", "mrac"):
        met = run_pitch_batch(s4, pitch_controller(PitchDesign(scheme=scheme)), veh)
        cols[f"S4 max error, {scheme} (deg)"] = met["max_error_deg"]
    return {
        "Sec. 13.2, Monte Carlo (500 vehicles of Table 12.1): S4 peak error": plot_histograms(
            cols, d / "monte_carlo_S4_max_error.png", svg
        )
    }


def _law_figures(d: Path, svg: bool) -> dict:
    return {
        "Sec. 6.1, Figs. 6.1-6.3: parameter drift and the modifications": plot_drift(
            d / "drift_fig_6_1_6_3.png", svg
        ),
        "Sec. 6.4: estimates behind a limited actuator, hedged and not": plot_hedging(
            d / "hedging_sec_6_4.png", svg
        ),
    }


def _six_dof_figures(d: Path, svg: bool) -> dict:
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle

    fs1 = run_full_vehicle(FullVehicleScenario()).result
    return {
        "Sec. 13.4: 6-DOF trajectory, 50 % thrust loss at 7 s, L1 on": plot_trajectory_3d(
            fs1, d / "fs1_trajectory_3d.png", svg
        )
    }


#: The report's figures in groups, in report order: ``name -> (progress label, draw(d, svg))``.
FIGURE_GROUPS = {
    "bode": ("figures: Bode plots", _bode_figures),
    "norms": ("figures: L1 norms (Figs. 10.1, 13.29, 14.2)", _norm_figures),
    "pitch": ("figures: Fig. 13.6, S3/S4 schemes", _pitch_design_figures),
    "improvements": ("figures: Fig. 13.25 improvements", _improvement_figures),
    "delay": ("figures: delay-margin curves", _delay_margin_figures),
    "monte_carlo": ("figures: Monte Carlo histograms", _monte_carlo_figures),
    "laws": ("figures: Part II examples (drift, hedging)", _law_figures),
    "six_dof": ("figures: 6-DOF trajectory", _six_dof_figures),
}


def figure_groups(out_dir: str | Path, groups=None, svg: bool = True, progress=None) -> dict:
    """The figure ``groups`` (names of :data:`FIGURE_GROUPS`; default all) written to
    ``out_dir``: ``group -> {caption: PNG path}``. Groups are independent, so two processes
    can each draw some (``adaptflight reproduce --out``)."""
    names = list(FIGURE_GROUPS) if groups is None else list(groups)
    for name in names:
        one_of("groups", name, tuple(FIGURE_GROUPS))
    d = Path(out_dir)
    out = {}
    for i, name in enumerate(names):
        label, draw = FIGURE_GROUPS[name]
        if progress is not None:
            progress(label, i, len(names))
        out[name] = draw(d, svg)
    return out


def flatten_figures(parts: dict) -> dict[str, Path]:
    """``caption -> path`` of :func:`figure_groups` results, in report order."""
    return {c: p for name in FIGURE_GROUPS if name in parts for c, p in parts[name].items()}


def all_figures(out_dir: str | Path, svg: bool = True, progress=None) -> dict[str, Path]:
    """Every figure of the reproduction report, written to ``out_dir`` (caption -> PNG path,
    with an SVG beside each PNG when ``svg``).

    ``progress(stage, done, total)``, if given, is called before each group.
    """
    return flatten_figures(figure_groups(out_dir, svg=svg, progress=progress))


def plot_drift(path: str | Path, svg: bool = False) -> Path:
    """Figs. 6.1-6.3 from the ``law-drift-*`` cases: the estimate against time (small and large
    Gamma, and the modifications at Gamma = 40), the ``(e, Delta theta)`` phase plot, and
    ``x`` with ``x_n`` at Gamma = 40."""
    from adaptflight.scenarios.cases import get_case, run_case

    plt = _pyplot()
    ids = ("law-drift-g0.1", "law-drift-g40", "law-drift-g40-sigmamod", "law-drift-g40-emod",
           "law-drift-g40-optimalmod")  # fmt: skip
    runs = {cid: run_case(get_case(cid)).result for cid in ids}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for cid, res in runs.items():
        label = cid.removeprefix("law-drift-").replace("g", "Gamma = ", 1).replace("-", ", ")
        axes[0].plot(res.t, res["theta"][0, :, 0], label=label, lw=1)
        axes[1].plot(res["theta"][0, :, 0] - 0.9, res["e"][0, :, 0], lw=0.8, label=label)
    axes[0].set(xlabel="t (s)", ylabel="theta_hat", title="Fig. 6.2: the estimate", yscale="symlog")
    axes[1].set(xlabel="Delta theta = theta_hat - 0.9", ylabel="e = x_n - x",
                title="Fig. 6.1: (e, Delta theta)", xscale="symlog")  # fmt: skip
    big = runs["law-drift-g40"]
    axes[2].plot(big.t, big["y"][0, :, 0], label="x")
    axes[2].plot(big.t, big["x_ref"][0, :, 0], "--", label="x_n")
    axes[2].set(xlabel="t (s)", title="Fig. 6.3: x and x_n, Gamma = 40")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=8)
    return _save(fig, path, svg)


def plot_hedging(path: str | Path, svg: bool = False) -> Path:
    """Sec. 6.4: the parameter error of each scheme of the ``law-hedge-*`` cases, hedged (solid)
    and unhedged (dashed), behind a saturating and a rate-limited actuator."""
    from adaptflight.scenarios.cases import get_case
    from adaptflight.scenarios.law_examples import run_law_example

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    for ax, act, title in zip(axes, ("sat", "rate"), ("saturation |u| <= 3",
                                                      "rate limit 5 /s"), strict=True):  # fmt: skip
        for i, scheme in enumerate(("direct", "augmrac", "augl1")):
            sc = get_case(f"law-hedge-{act}-{scheme}").scenario
            for hedged, style in ((True, "-"), (False, "--")):
                out = run_law_example(replace(sc, hedged=hedged))
                res = out.result
                err = np.linalg.norm(res["theta"][0] - out.truth, axis=1)
                ax.plot(res.t, err, style, color=f"C{i}", lw=1,
                        label=f"{scheme}, {'hedged' if hedged else 'unhedged'}")  # fmt: skip
        ax.set(xlabel="t (s)", title=f"Sec. 6.4, {title}", yscale="log")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("|theta_hat - theta|")
    axes[0].legend(fontsize=7)
    return _save(fig, path, svg)


def plot_replay(out: dict, path: str | Path, svg: bool = False) -> Path:
    """Shadow replay of a log (:func:`adaptflight.scenarios.autopilot.replay_log`): per axis the
    logged rate, the logged torque setpoint ``u_b`` with what the augmentation would have added
    (``u_a``), and the prediction error."""
    plt = _pyplot()
    log, rep = out["log"], out["replay"]
    fig, axes = plt.subplots(3, 3, figsize=(11, 7), sharex=True)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        axes[0, k].plot(log.t, np.degrees(log.rates[:, k]), lw=0.8)
        axes[0, k].set_title(f"{name}: logged rate (deg/s)", fontsize=9)
        axes[1, k].plot(log.t, log.torque_sp[:, k], lw=0.8, label="u_b (logged)")
        axes[1, k].plot(log.t, rep.u_a[:, k], lw=0.8, label="u_a (shadow)")
        axes[1, k].set_title("torque setpoint (normalised)", fontsize=9)
        axes[2, k].plot(log.t, np.degrees(rep.e[:, k]), lw=0.8)
        axes[2, k].set_title("prediction error (deg/s)", fontsize=9)
        axes[2, k].set_xlabel("t (s)")
        for r in range(3):
            axes[r, k].grid(True, alpha=0.3)
    axes[1, 0].legend(fontsize=7)
    fig.suptitle(f"Shadow replay of {Path(log.path).name} at {log.rate} Hz", fontsize=10)
    fig.tight_layout()
    return _save(fig, path, svg)


def plot_boundary(results: dict, path, svg: bool = False, *, family: str, unit: str,
                  metric: str, limit: float) -> Path:  # fmt: skip
    """Survival fraction against the disturbance intensity, one curve per controller (label ->
    :class:`~adaptflight.analysis.boundary.BoundaryResult`), boundaries marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for label, r in results.items():
        x, f = np.array(r.tried).T
        (line,) = ax.plot(x, f, "o-", ms=3, label=f"{label}: {r.describe(unit)}")
        ax.axvline(r.boundary, color=line.get_color(), ls=":", lw=0.8)
    ax.set_xlabel(f"{family} intensity ({unit})" if unit else f"{family} intensity")
    ax.set_ylabel(f"fraction with {metric} <= {limit:g}")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Failure boundary (batched bisection)")
    return _save(fig, path, svg)
