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

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import as_ss, as_tf_siso, l1_norm, spectral_abscissa

__all__ = [
    "BaselineAssumptions",
    "ObserverL1FilterSweep",
    "L1ReferenceNorms",
    "L1ReferenceThreshold",
    "baseline_assumptions",
    "first_order_filter_ss",
    "l1_reference_matrix",
    "l1_reference_gain",
    "l1_reference_norms",
    "l1_reference_threshold",
    "observer_l1_filter_sweep",
]


def first_order_filter_ss(K: float) -> tuple:
    """``C(s) = K/(s + K)`` (thesis Eq. (10.26)) as ``(A, B, C, D)``, the realisation
    ``control.tf2ss`` gives (``A = -K, B = 1, C = K``), written out: a sweep over ``K`` spent
    half its time converting the transfer function (1 ms an evaluation)."""
    return np.array([[-K]]), np.array([[1.0]]), np.array([[K]]), np.array([[0.0]])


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
    R_ss = as_ss(R, "R")  # converted once, not at each of the ~400 evaluations

    def sa(K):
        c_ss = first_order_filter_ss(K)
        return spectral_abscissa(l1_reference_matrix(A, B, C_out, R_ss, c_ss, lambda_t, theta_t))

    mr = np.array([sa(K) for K in K_grid])
    stable = mr < 0
    K_min = np.nan
    if stable[-1] and not stable.all():
        i = int(np.flatnonzero(~stable)[-1])  # last unstable grid point
        K_min = float(_brentq(sa, K_grid[i], K_grid[i + 1], xtol=1e-6))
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


def _plant_arrays(A, B, C_out, theta_t):
    """``A (n, n)``, ``n``, ``B (n, 1)``, ``C_out (1, n)``, ``theta~ (n,)`` as float arrays."""
    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    return (A, n, np.asarray(B, float).reshape(n, 1), np.asarray(C_out, float).reshape(1, n),
            np.asarray(theta_t, float).reshape(n))  # fmt: skip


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

    A, n, Bv, Co, th = _plant_arrays(A, B, C_out, theta_t)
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
    return L1ReferenceNorms(
        G1=float(nG1),
        G2=float(nG2),
        G3=float(nG3),
        small_gain=float(nG2 * Ll + nG3 * Lt),
        GdG1=l1_reference_gain(A, Bv, Co, R, C_filter, lambda_t, th),
    )


def l1_reference_gain(A, B, C_out, R, C_filter, lambda_t: float, theta_t) -> float:
    """``||G_d G_1||_L1`` (``r -> x`` of the reference system, Thm 10.4.2; Figs. 10.1/10.2), or
    ``inf`` where the reference system is unstable: the one norm of
    :func:`l1_reference_norms` a sweep over ``K`` needs."""
    from adaptflight.lti import l1_norm

    A, n, Bv, Co, th = _plant_arrays(A, B, C_out, theta_t)
    R, C_filter = as_ss(R, "R"), as_ss(C_filter, "C_filter")  # once: a sweep calls this often
    _, Br, _, Dr = R
    Acl = l1_reference_matrix(A, Bv, Co, R, C_filter, lambda_t, th)
    if spectral_abscissa(Acl) >= 0:
        return np.inf
    # r -> x of the reference system: u_b gets D_r r, x_R gets B_r r
    _, Bc, _, _ = C_filter
    lam = float(lambda_t)
    Bcl = np.vstack([(1 + lam) * Bv @ Dr, Br, -lam * Bc @ Dr])
    Ccl = np.hstack([np.eye(n), np.zeros((n, Acl.shape[0] - n))])
    return float(l1_norm((Acl, Bcl, Ccl, np.zeros((n, 1)))))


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


@dataclass(frozen=True)
class ObserverL1FilterSweep:
    """Result of :func:`observer_l1_filter_sweep` (the curve of Fig. 13.6).

    Attributes
    ----------
    K : ndarray (n,)
        Filter gains.
    norm : ndarray (n,)
        ``||G_d G_1||_L1`` (``inf`` where ``G_d G_1`` is not BIBO stable).
    filter_stable : ndarray of bool (n,)
        ``C(s) = K F D/(1 + K F D)`` itself stable (the ``G_d`` test does not see it).
    K_unstable : float
        Smallest grid ``K`` (refined by bisection) where ``G_d G_1`` loses stability; ``nan`` if
        stable on the whole grid.
    K_filter_unstable : float
        Same for ``C(s)``.
    """

    K: np.ndarray
    norm: np.ndarray
    filter_stable: np.ndarray
    K_unstable: float
    K_filter_unstable: float


def observer_l1_filter_sweep(
    kn: float, knan: float, R, F, alpha1: float, alpha2: float, K_grid, D=None
) -> ObserverL1FilterSweep:
    """``||G_d G_1||_L1`` against the filter gain ``K`` for the augmented L1 of Sec. 13.3.1.

    With ``R(s)`` the baseline seen by the rate loop (actuator, ZOH and delay included),
    ``H = (s - K_n A_n + K_n R)^-1 K_n``, ``C = K F D/(1 + K F D)``, ``M = 1 - C`` (Eq. (13.40)):
    ``G_1 = H R + H M R alpha2``, ``G_2 = H M R``, ``G_3 = H M``, ``G_d = (1 + G_2 alpha2 -
    G_3 alpha1)^-1`` (Eq. (13.41)-(13.44)). Exact polynomial form::

        G_d G_1 = K_n n_R (d_M + alpha2 n_M) / (d_H d_M + K_n n_M (alpha2 n_R - alpha1 d_R))

    Parameters
    ----------
    kn, knan : float
        ``K_n`` (1/(kg m^2)) and ``K_n A_n`` (1/s).
    R, F : LTI-like (SISO)
        Baseline with its actuator/ZOH/delay model (Eq. (13.45)), and the actuator model ``F``.
    alpha1, alpha2 : float
        Uncertainty point (Sec. 13.3.1 worst case: -0.02, 0.21).
    K_grid : array_like
        Increasing gains, rad/s.
    D : LTI-like, optional
        Default ``1/s`` (so ``C(0) = 1``).
    """
    nR, dR = as_tf_siso(R, "R")
    nF, dF = as_tf_siso(F, "F")
    nD, dD = (np.array([1.0]), np.array([1.0, 0.0])) if D is None else as_tf_siso(D, "D")
    pm, pa = np.polymul, np.polyadd
    dH = pa(pm([1.0, -knan], dR), kn * nR)
    base_n, base_d = pm(nF, nD), pm(dF, dD)  # F D

    def parts(K):
        nM = base_d
        dM = pa(base_d, K * base_n)
        num = kn * pm(nR, pa(dM, alpha2 * nM))
        den = pa(pm(dH, dM), kn * pm(nM, pa(alpha2 * nR, -alpha1 * dR)))
        return num, den, dM

    def stable(p):
        return bool(np.all(np.roots(p).real < 0))

    Ks = np.asarray(K_grid, float)
    norm, fst = np.empty(Ks.size), np.empty(Ks.size, bool)
    for i, K in enumerate(Ks):
        num, den, dM = parts(K)
        fst[i] = stable(dM)
        norm[i] = l1_norm(control.tf(num, den)) if stable(den) else np.inf
    ok = np.isfinite(norm)

    def first_loss(flags, test):
        bad = np.flatnonzero(~flags)
        if bad.size == 0 or bad[0] == 0:
            return float("nan") if bad.size == 0 else float(Ks[0])
        lo, hi = Ks[bad[0] - 1], Ks[bad[0]]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if test(mid) else (lo, mid)
        return float(hi)

    return ObserverL1FilterSweep(
        K=Ks,
        norm=norm,
        filter_stable=fst,
        K_unstable=first_loss(ok, lambda K: stable(parts(K)[1])),
        K_filter_unstable=first_loss(fst, lambda K: stable(parts(K)[2])),
    )


def _brentq(*args, **kwargs):
    from scipy.optimize import brentq  # imported on first use (start-up time)

    return brentq(*args, **kwargs)
