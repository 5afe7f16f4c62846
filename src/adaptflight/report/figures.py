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

from pathlib import Path

import control
import numpy as np

from adaptflight.analysis.augmentation import l1_reference_norms
from adaptflight.plants import dc8_short_period

__all__ = [
    "plot_case",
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
    sp = dc8_short_period()
    R = sp.thesis_baseline()
    K = np.asarray(K, float)
    out = {}
    for label, (lam, th) in _cases().items():
        out[label] = np.array(
            [
                l1_reference_norms(sp.A, sp.B, sp.C, R, control.tf([k], [1.0, k]), lam, th).GdG1
                for k in K
            ]
        )
    return out


def plot_reference_norms(path: str | Path, K: np.ndarray | None = None, svg: bool = False) -> Path:
    """Write the ``||G_d G_1||_L1``-vs-``K`` figure to ``path`` (any matplotlib format)."""
    plt = _pyplot()
    K = np.geomspace(10.0, 1000.0, 120) if K is None else np.asarray(K, float)
    curves = reference_norm_curves(K)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for label, g in curves.items():
        ax.loglog(K, np.where(np.isfinite(g), g, np.nan), label=label)
    ax.set_xlabel("filter gain K of C(s) = K/(s+K)")
    ax.set_ylabel("||G_d G_1||_L1  (r -> x_ref)")
    ax.set_title("Augmented L1 reference system, DC-8 (Thm 10.4.2; Figs. 10.1, 10.2)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    out = _save(fig, path, svg)
    plt.close(fig)
    return out


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, svg: bool = False) -> Path:
    """Write ``path`` (and the same figure as ``.svg`` beside it when ``svg``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    if svg:
        fig.savefig(path.with_suffix(".svg"), bbox_inches="tight")
    fig.clf()
    return path


def plot_l1_filter_design(path: str | Path, svg: bool = False) -> Path:
    """Fig. 13.6: ``||G_d G_1||_L1`` against ``K`` (inf where the reference system is unstable),
    with the chosen K = 9 and the stability limits of ``G_d G_1`` and of ``C(s)`` marked."""
    from adaptflight.scenarios.pitch_designs import l1_filter_design

    plt = _pyplot()
    sw = l1_filter_design(np.linspace(0.1, 70.0, 700))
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
    ax.set_xlabel("filter gain K")
    ax.set_ylabel("||G_d G_1||_L1")
    ax.set_title("Pitch L1 filter design (Fig. 13.6; alpha1 = -0.02, alpha2 = 0.21)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    out = _save(fig, path, svg)
    plt.close(fig)
    return out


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
    out = _save(fig, path, svg)
    plt.close(fig)
    return out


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
        axes[0].plot(r.t, scale * r["y"][0, :, 0], label="output (deg)")
        axes[0].plot(r.t, scale * r["r"][0, :, 0], "--", label="reference (deg)")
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
    for ax in axes:
        if onset is not None and getattr(sc, "disturbance", "x") is not None:
            ax.axvline(onset, color="k", ls=":", lw=0.8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{res.case.id} ({res.status})")
    axes[-1].set_xlabel("t (s)")
    out = _save(fig, path, svg)
    plt.close(fig)
    return out
