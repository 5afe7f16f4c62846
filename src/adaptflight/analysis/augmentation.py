"""Stability analysis of the augmented L1 reference system (thesis Sec. 10.4, Thm 10.4.1/10.4.2).

Reference system (Eq. (10.13), ``sigma = 0`` for stability, [C]: ``x`` is ``x_ref``)::

    x'      = A x + B u_b + B (omega u_a + lambda~ u_b + theta~^T x)
    omega u_a = C(s) (-theta~^T x - lambda~ u_b)
    u_b     = R(s) (r - C_out x)

Theorem 10.4.2 (``G_d`` BIBO stable for all admissible ``lambda~, theta~``) holds iff this loop
(plant + ``R(s)`` + filter states) is internally stable, which is what :func:`l1_reference_check`
tests (spec part 3 Sec. 3.5). ``lambda~ = Lambda - 1``, ``theta~ = Lambda theta`` (Eq. (10.4)).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from adaptflight.errors import ParameterError, describe
from adaptflight.lti import as_ss, spectral_abscissa

__all__ = ["L1ReferenceThreshold", "l1_reference_matrix", "l1_reference_threshold"]


def l1_reference_matrix(A, B, C_out, R, C_filter, lambda_t: float, theta_t) -> np.ndarray:
    """Closed-loop state matrix of the reference system, states ``[x, x_R, x_C]``."""
    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    Bv = np.asarray(B, float).reshape(n, 1)
    Co = np.asarray(C_out, float).reshape(1, n)
    th = np.asarray(theta_t, float).reshape(1, n)
    Ar, Br, Cr, Dr = as_ss(R, "R")
    Ac, Bc, Cc, Dc = as_ss(C_filter, "C_filter")
    if np.any(Dc != 0):
        raise ParameterError(describe("C_filter", "strictly proper", C_filter))
    lam = float(lambda_t)
    # u_b = Cr x_R - Dr Co x (r = 0)
    ub_x, ub_r = -Dr @ Co, Cr
    nr, nc = Ar.shape[0], Ac.shape[0]
    Ax = A + (1 + lam) * Bv @ ub_x + Bv @ th
    top = np.hstack([Ax, (1 + lam) * Bv @ ub_r, Bv @ Cc])
    mid = np.hstack([-Br @ Co, Ar, np.zeros((nr, nc))])
    bot = np.hstack([Bc @ (-th - lam * ub_x), -lam * Bc @ ub_r, Ac])
    return np.vstack([top, mid, bot])


@dataclass(frozen=True)
class L1ReferenceThreshold:
    """The smallest filter gain ``K`` above which the reference system is stable on the grid.

    Attributes
    ----------
    K_min : float
        Threshold (refined by bisection between grid points); ``nan`` if stable on the whole grid
        or never.
    K : ndarray
        Grid.
    max_real : ndarray
        Spectral abscissa of the reference loop at each ``K`` (the curve behind Figs. 10.1-10.2).
    """

    K_min: float
    K: np.ndarray
    max_real: np.ndarray


def l1_reference_threshold(
    A, B, C_out, R, lambda_t: float, theta_t, K_grid, filter_form: str = "K"
) -> L1ReferenceThreshold:
    """Sweep ``C(s) = K/(s + K)`` (the example's form, Eq. (10.26); ``filter_form="K"``) and return
    the stability curve and threshold of the reference system (Theorem 10.4.2)."""
    if filter_form != "K":
        raise ParameterError(describe("filter_form", "'K' (C = K/(s + K))", filter_form))
    K_grid = np.asarray(K_grid, float)

    def sa(K):
        return spectral_abscissa(
            l1_reference_matrix(A, B, C_out, R, control.tf([K], [1, K]), lambda_t, theta_t)
        )

    mr = np.array([sa(K) for K in K_grid])
    stable = mr < 0
    K_min = np.nan
    if stable[-1] and not stable.all():
        i = int(np.flatnonzero(~stable)[-1])  # last unstable grid point
        K_min = float(brentq(sa, K_grid[i], K_grid[i + 1], xtol=1e-6))
    return L1ReferenceThreshold(K_min=K_min, K=K_grid, max_real=mr)
