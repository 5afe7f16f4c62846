"""Figures of the reproduction report (matplotlib, written to files; no display needed).

``reference_norm_curves`` / ``plot_reference_norms``: the augmented L1 reference-system gain
``||G_d G_1||_L1`` (``r -> x_ref``, Theorem 10.4.2) against the filter gain ``K`` of
``C(s) = K/(s + K)`` for the DC-8 cases of Figs. 10.1 and 10.2; ``inf`` where the reference system
is unstable, so each curve starts at its threshold (thesis: 223, 225.5, ~25).
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np

from adaptflight.analysis.augmentation import l1_reference_norms
from adaptflight.plants import dc8_short_period

__all__ = ["reference_norm_curves", "plot_reference_norms"]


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


def plot_reference_norms(path: str | Path, K: np.ndarray | None = None) -> Path:
    """Write the ``||G_d G_1||_L1``-vs-``K`` figure to ``path`` (any matplotlib format)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path
