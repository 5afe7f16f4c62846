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

__all__ = [
    "BaselineAssumptions",
    "L1ReferenceNorms",
    "L1ReferenceThreshold",
    "baseline_assumptions",
    "l1_reference_matrix",
    "l1_reference_norms",
    "l1_reference_threshold",
]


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


@dataclass(frozen=True)
class L1ReferenceNorms:
    """Norms of Theorems 10.4.1/10.4.2 for one design point.

    Attributes
    ----------
    G1, G2, G3 : float
        ``||H R + H M R lambda~||_L1``, ``||H M R C||_L1``, ``||H M||_L1``.
    small_gain : float
        ``||G2|| L_lambda + ||G3|| L_theta`` (Eq. (10.15); < 1 is sufficient).
    GdG1 : float
        ``||G_d G_1||_L1``, the ``r -> x_ref`` gain of the reference system (Thm 10.4.2's bound;
        ``inf`` when the reference system is unstable).
    """

    G1: float
    G2: float
    G3: float
    small_gain: float
    GdG1: float


def l1_reference_norms(
    A,
    B,
    C_out,
    R,
    C_filter,
    lambda_t: float,
    theta_t,
    *,
    L_lambda: float | None = None,
    L_theta: float | None = None,
) -> L1ReferenceNorms:
    """Norms of the augmented L1 reference system (Sec. 10.4) with ``H = (sI - A + B R C)^-1 B``,
    ``M = 1 - C(s)``; ``L_lambda``, ``L_theta`` default to ``|lambda~|``, ``||theta~||_1``."""
    from adaptflight.lti import l1_norm

    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    Bv = np.asarray(B, float).reshape(n, 1)
    Co = np.asarray(C_out, float).reshape(1, n)
    th = np.asarray(theta_t, float).reshape(n)
    Ar, Br, Cr, Dr = as_ss(R, "R")
    # H: input d at the plant input, output x, with u_b = R(-C x)
    Ah = np.block([[A - Bv @ Dr @ Co, Bv @ Cr], [-Br @ Co, Ar]])
    Bh = np.vstack([Bv, np.zeros((Ar.shape[0], 1))])
    H = control.ss(Ah, Bh, np.hstack([np.eye(n), np.zeros((n, Ar.shape[0]))]), 0)
    M = 1 - control.ss(C_filter)
    MR = control.ss(control.minreal(control.tf(M) * control.tf(R), verbose=False))
    G3 = H * M
    G2p = H * MR
    G1 = H * control.ss(R) + lambda_t * G2p
    G2 = G2p * control.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((1, 0)), Co)
    nG1, nG2, nG3 = l1_norm(G1), l1_norm(G2), l1_norm(G3)
    Ll = abs(lambda_t) if L_lambda is None else L_lambda
    Lt = float(np.abs(th).sum()) if L_theta is None else L_theta
    Acl = l1_reference_matrix(A, Bv, Co, R, C_filter, lambda_t, th)
    # r -> x of the reference system: u_b gets D_r r, x_R gets B_r r
    Ac_, Bc_, _, _ = as_ss(C_filter, "C_filter")
    lam = float(lambda_t)
    Bcl = np.vstack([(1 + lam) * Bv @ Dr, Br, -lam * Bc_ @ Dr])
    Ccl = np.hstack([np.eye(n), np.zeros((n, Acl.shape[0] - n))])
    GdG1 = l1_norm((Acl, Bcl, Ccl, np.zeros((n, 1)))) if spectral_abscissa(Acl) < 0 else np.inf
    return L1ReferenceNorms(
        G1=float(nG1),
        G2=float(nG2),
        G3=float(nG3),
        small_gain=float(nG2 * Ll + nG3 * Lt),
        GdG1=float(GdG1),
    )


@dataclass(frozen=True)
class BaselineAssumptions:
    """Assumptions of Ch. 8 for a linear baseline ``u_b = R(s)(r - C x)``.

    Attributes
    ----------
    T_xr, T_ur, HR : float
        ``||T_xr||_L1``, ``||T_ur||_L1`` (Theorem 8.1.1), ``||H R||_L1`` (Theorem 8.1.3).
    closed_loop_stable : bool
        The nominal closed loop (plant + ``R`` states) is internally stable, which is what the three
        finite norms amount to for a linear ``R`` (spec part 3 Sec. 1.2).
    """

    T_xr: float
    T_ur: float
    HR: float
    closed_loop_stable: bool

    @property
    def satisfied(self) -> bool:
        """Assumptions 8.1.1 and 8.1.2 hold."""
        return bool(np.isfinite(self.T_xr) and np.isfinite(self.T_ur) and np.isfinite(self.HR))


def baseline_assumptions(A, B, C, R) -> BaselineAssumptions:
    """Check Theorems 8.1.1 and 8.1.3 for the plant ``(A, B, C)`` and the baseline ``R(s)``."""
    from adaptflight.analysis.closed_loop import baseline_loop
    from adaptflight.lti import l1_norm

    loop = baseline_loop(A, B, C, R)
    stable = spectral_abscissa(np.asarray(loop.T_xr.A)) < 0
    return BaselineAssumptions(
        T_xr=l1_norm(loop.T_xr),
        T_ur=l1_norm(loop.T_ur),
        HR=l1_norm(loop.HR),
        closed_loop_stable=bool(stable),
    )
