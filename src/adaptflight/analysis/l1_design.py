"""Design checks of the L1 controller of Sec. 7.2: small-gain Lemma 7.2.1, the thesis's less
conservative Lemma 7.2.2, the performance bounds of Theorem 7.2.3 and the delay margin via L_0(s).

Notation: ``H(s) = (sI - A_n)^{-1} B``, ``C(s) = omega K D(s)/(1 + omega K D(s))`` (Eq. (7.23)),
``G(s) = H(s)(1 - C(s))`` (Eq. (7.27)).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import (
    as_ss,
    as_tf_siso,
    l1_norm,
    l1_norm_info,
    loop_margins,
    spectral_abscissa,
)

__all__ = [
    "FilterCheck",
    "PerformanceBounds",
    "actuator_recast",
    "filter_check",
    "ReferenceSystemCheck",
    "l0_delay_margin",
    "l1_filter",
    "performance_bounds",
    "pwc_design_norms",
    "reference_system_check",
    "small_gain_condition",
]


def l1_filter(omega: float, K: float, D=None) -> control.TransferFunction:
    """``C(s) = omega K D/(1 + omega K D)`` (Eq. (7.23)); default ``D = 1/s``."""
    D = control.tf([1.0], [1.0, 0.0]) if D is None else control.tf(D)
    return control.minreal(control.feedback(omega * K * D, 1), verbose=False)


def _G(A_n, B, C_f):
    H = control.ss(A_n, B, np.eye(np.shape(A_n)[0]), 0)
    return H * (1 - control.ss(C_f))


@dataclass(frozen=True)
class SmallGain:
    """Lemma 7.2.1: ``lambda = ||G||_L1 L_theta < 1`` (Eq. (7.32))."""

    norm_G: float
    L_theta: float

    @property
    def lam(self) -> float:
        return self.norm_G * self.L_theta

    @property
    def satisfied(self) -> bool:
        return self.lam < 1.0


def small_gain_condition(A_n, B, C_filter, L_theta: float) -> SmallGain:
    """Small-gain condition of Lemma 7.2.1; ``L_theta = max_{theta in Theta} ||theta||_1``
    (Eq. (7.30); not the predictor gain, spec erratum E27)."""
    if not L_theta >= 0:
        raise ParameterError(describe("L_theta", ">= 0", L_theta))
    return SmallGain(norm_G=l1_norm(_G(A_n, B, C_filter)), L_theta=float(L_theta))


@dataclass(frozen=True)
class ReferenceSystemCheck:
    """Lemma 7.2.2 over a set of ``theta``: the reference-system matrix ``A_cl(theta)`` Hurwitz.

    Attributes
    ----------
    stable : bool
        Every sampled ``theta`` gives a stable reference system.
    max_real : float
        Largest real part of the closed-loop eigenvalues over the samples.
    worst_theta : ndarray
        The sample attaining ``max_real``.
    """

    stable: bool
    max_real: float
    worst_theta: np.ndarray


def reference_system_check(A_n, B, C_filter, thetas: Iterable) -> ReferenceSystemCheck:
    """Lemma 7.2.2 (``G_d = (I - G theta^T)^{-1}`` BIBO stable) for each ``theta`` in ``thetas``.

    Parameters
    ----------
    A_n, B : array_like
    C_filter : LTI
        Strictly proper ``C(s)`` (for one ``omega``; call once per ``omega`` in ``Omega``).
    thetas : iterable of array_like (n,)
        Samples of ``Theta`` (the condition is not convex in ``theta``: include a grid, not only
        the vertices, spec Sec. 7.1 caveat 4).

    Notes
    -----
    By Sherman-Morrison, ``G_d`` is stable iff the zeros of ``1 - theta^T G(s)`` are stable, i.e.
    iff
    ``A_cl = [[A_n + B theta^T, B C_c], [-B_c theta^T, A_c]]`` is Hurwitz, with ``(A_c, B_c, C_c)``
    a realisation of ``C(s)`` (spec Sec. 7.1 [D]). Exact for constant ``theta`` only (frozen-
    parameter caveat 1 of the spec).
    """
    A = np.atleast_2d(np.asarray(A_n, float))
    n = A.shape[0]
    Bv = np.asarray(B, float).reshape(n, 1)
    Ac, Bc, Cc, Dc = as_ss(C_filter, "C_filter")
    if np.any(Dc != 0):
        raise ParameterError(describe("C_filter", "strictly proper", C_filter))
    worst, wt = -np.inf, None
    for th in thetas:
        t = np.asarray(th, float).reshape(1, n)
        Acl = np.block([[A + Bv @ t, Bv @ Cc], [-Bc @ t, Ac]])
        sa = spectral_abscissa(Acl)
        if sa > worst:
            worst, wt = sa, t[0]
    if wt is None:
        raise ParameterError(describe("thetas", "non-empty", thetas))
    return ReferenceSystemCheck(stable=bool(worst < 0), max_real=float(worst), worst_theta=wt)


def l0_delay_margin(A_n, B, C_filter, theta) -> float:
    """Delay margin of ``L_0(s) = C/(1 - C) (1 + theta^T Hbar(s))``,
    ``Hbar = (sI - A_n - B theta^T)^-1 B``
    (Eq. (7.37)), as phase margin over gain-crossover frequency (the printed
    ``tau* = phi_m/g_m`` of Eq. (7.38) is a slip, spec erratum E30)."""
    A = np.atleast_2d(np.asarray(A_n, float))
    n = A.shape[0]
    Bv = np.asarray(B, float).reshape(n, 1)
    t = np.asarray(theta, float).reshape(1, n)
    Hbar = control.ss(A + Bv @ t, Bv, t, 0)
    Cf = control.ss(C_filter)
    L0 = control.ss2tf(Cf * control.feedback(1, Cf, sign=1) * (1 + Hbar))
    return loop_margins(control.minreal(L0, verbose=False)).delay_margin


@dataclass(frozen=True)
class PerformanceBounds:
    """Theorem 7.2.3: ``|x_ref - x| <= gamma_1/sqrt(Gamma)`` and
    ``|u_ref - u| <= gamma_2/sqrt(Gamma)``."""

    theta_m: float
    gamma_1: float
    gamma_2: float

    def state_bound(self, Gamma: float) -> float:
        return self.gamma_1 / np.sqrt(Gamma)

    def control_bound(self, Gamma: float) -> float:
        return self.gamma_2 / np.sqrt(Gamma)


def performance_bounds(
    A_n,
    B,
    C_filter,
    *,
    L_theta: float,
    theta_max: float,
    delta: float,
    omega_bounds: tuple[float, float],
    d_theta: float = 0.0,
    d_sigma: float = 0.0,
    P=None,
    Q=None,
    c0=None,
) -> PerformanceBounds:
    """Constants of Theorem 7.2.3 (Eq. (7.35)-(7.36)) and ``theta_m`` of Eq. (7.15).

    Parameters
    ----------
    A_n, B, C_filter : the design (``C_filter`` for the worst ``omega``).
    L_theta : float
        ``max ||theta||_1`` over ``Theta``.
    theta_max : float
        ``max ||theta||_2`` over ``Theta``.
    delta : float
        Bound of the projection set of ``sigma_hat``.
    omega_bounds : (float, float)
        ``Omega = [omega_l, omega_u]``.
    d_theta, d_sigma : float
        Rate bounds of Assumption 7.2.2.
    P, Q : array_like, optional
        Lyapunov pair of the predictor error (default ``Q = I`` and ``P`` of ``A_n``).
    c0 : array_like, optional
        Vector making ``H_1 = C(s) c0^T / (c0^T H(s))`` proper and BIBO stable (default all
        ones); a bad choice is rejected.

    Raises
    ------
    ParameterError
        If the small-gain condition (7.32) fails (the bounds need it).
    """
    from adaptflight.lti import lyapunov

    A = np.atleast_2d(np.asarray(A_n, float))
    n = A.shape[0]
    Bv = np.asarray(B, float).reshape(n, 1)
    Qm = np.eye(n) if Q is None else np.atleast_2d(np.asarray(Q, float))
    Pm = lyapunov(A, Qm) if P is None else np.atleast_2d(np.asarray(P, float))
    sg = small_gain_condition(A, Bv, C_filter, L_theta)
    if not sg.satisfied:
        raise ParameterError(
            describe("design", "satisfying ||G||_L1 L < 1 (Eq. (7.32))", f"lambda = {sg.lam:.4g}")
        )
    wl, wu = omega_bounds
    lmax, lmin = np.linalg.eigvalsh(Pm).max(), np.linalg.eigvalsh(Pm).min()
    theta_m = (
        4 * theta_max**2
        + 4 * delta**2
        + (wu - wl) ** 2
        + 4 * lmax / np.linalg.eigvalsh(Qm).min() * (d_theta * theta_max + d_sigma * delta)
    )
    base = np.sqrt(theta_m / lmin)
    normC = l1_norm(C_filter)
    g1 = normC / (1 - sg.lam) * base
    c = np.ones(n) if c0 is None else np.asarray(c0, float).reshape(n)
    cH = control.ss(A, Bv, c[None, :], 0)  # c0^T H(s)
    num_c, den_c = as_tf_siso(C_filter)
    num_h, den_h = as_tf_siso(cH)
    if len(np.polymul(num_c, den_h)) > len(np.polymul(den_c, num_h)):
        raise ParameterError(describe("c0", "such that H_1 = C(s)/(c0^T H(s)) is proper", c))
    H1 = control.minreal(
        control.tf(np.polymul(num_c, den_h), np.polymul(den_c, num_h)), verbose=False
    )
    nH1 = l1_norm(H1) * np.abs(c).max()  # ||H_1 c0^T||_L1: each row scales by |c0_j|
    if not np.isfinite(nH1):
        raise ParameterError(
            describe(
                "c0", "such that H_1 = C(s)/(c0^T H(s)) is BIBO stable (c0^T H minimum phase)", c
            )
        )
    g2 = normC / wl * L_theta * g1 + nH1 / wl * base
    return PerformanceBounds(theta_m=float(theta_m), gamma_1=float(g1), gamma_2=float(g2))


def pwc_design_norms(A_n, B_m, B_um, C, C_filter) -> tuple[float, float]:
    """``||G_m||_L1`` and ``||G_um||_L1`` of the piecewise-constant design (Eq. (7.63)-(7.64)),
    for a single regulated output: ``G_m = H_xm (1 - C)`` and
    ``G_um = (I - H_xm C H_m^-1 c) H_xum``."""
    A = np.atleast_2d(np.asarray(A_n, float))
    n = A.shape[0]
    Bm = np.asarray(B_m, float).reshape(n, 1)
    Bum = np.asarray(B_um, float).reshape(n, -1)
    Cy = np.asarray(C, float).reshape(1, n)
    Hxm = control.ss(A, Bm, np.eye(n), 0)
    Cf = control.ss(C_filter)
    Gm = l1_norm(Hxm * (1 - Cf))
    Hm = control.ss2tf(control.ss(A, Bm, Cy, 0))
    out = 0.0
    rows = np.zeros(n)
    for j in range(Bum.shape[1]):
        Hxum = control.ss(A, Bum[:, j : j + 1], np.eye(n), 0)
        Hum = control.ss2tf(control.ss(A, Bum[:, j : j + 1], Cy, 0))
        ratio = control.minreal(control.ss2tf(Cf) * Hum / Hm, verbose=False)  # C H_m^-1 H_um
        G = control.ss(Hxum) - control.ss(Hxm) * control.ss(ratio)
        rows = rows + l1_norm_info(G).entries[:, 0]
    out = float(rows.max()) if Bum.shape[1] else 0.0
    return float(Gm), out


def actuator_recast(
    F, omega_l: float, omega_u: float, rho_u: float, d_u: float
) -> tuple[float, float]:
    """Recast unmodelled actuator dynamics ``mu = F(s) u`` as ``omega u + sigma_mu`` (Sec. 7.2.5).

    Returns ``(Delta_mu, d_sigma_mu)`` of Eq. (7.47)-(7.48):
    ``||F - (omega_l + omega_u)/2||_L1 rho_u`` and ``... d_u``; the projection bound of
    ``sigma_hat`` must include ``Delta_mu``. The L1 norm counts the feedthrough of ``F - c``.
    """
    if not (0 < omega_l < omega_u):
        raise ParameterError(
            describe("omega_l, omega_u", "0 < omega_l < omega_u", (omega_l, omega_u))
        )
    for name, v in (("rho_u", rho_u), ("d_u", d_u)):
        if not (np.isfinite(v) and v >= 0):
            raise ParameterError(describe(name, "a finite number >= 0", v))
    c = 0.5 * (omega_l + omega_u)
    n = l1_norm(control.tf(F) - c)
    return float(n * rho_u), float(n * d_u)


@dataclass(frozen=True)
class FilterCheck:
    """Result of :func:`filter_check` for ``C(s) = omega K D/(1 + omega K D)`` over ``Omega``."""

    strictly_proper: bool
    stable: bool
    unit_dc_gain: bool
    worst_pole_real: float

    @property
    def ok(self) -> bool:
        return self.strictly_proper and self.stable and self.unit_dc_gain


def filter_check(K: float, omegas, D=None) -> FilterCheck:
    """Check the requirements of Eq. (7.23): ``C(s)`` strictly proper, stable and ``C(0) = 1`` for
    every ``omega`` in ``omegas`` (a grid of ``Omega``; ``D(s)`` needs a pole at 0 for the last)."""
    sp = st = dc = True
    worst = -np.inf
    for w in np.atleast_1d(np.asarray(omegas, float)):
        C = l1_filter(float(w), K, D)
        num, den = as_tf_siso(C)
        sp &= len(np.trim_zeros(num, "f")) < len(den)
        poles = np.roots(den)
        worst = max(worst, float(np.max(poles.real)) if poles.size else -np.inf)
        st &= bool(np.all(poles.real < 0))
        dc &= bool(abs(np.polyval(num, 0) / np.polyval(den, 0) - 1) < 1e-9) if st else False
    return FilterCheck(bool(sp), bool(st), bool(dc), worst)
