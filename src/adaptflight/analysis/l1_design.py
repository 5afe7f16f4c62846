"""Design checks of the L1 controller of Sec. 7.2: small-gain Lemma 7.2.1, the thesis's less
conservative Lemma 7.2.2, the performance bounds of Theorem 7.2.3 and the delay margin via L_0(s).

Notation: ``H(s) = (sI - A_n)^{-1} B``, ``C(s) = omega K D(s)/(1 + omega K D(s))`` (Eq. (7.23)),
``G(s) = H(s)(1 - C(s))`` (Eq. (7.27)).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import control
import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.lti import as_ss, l1_norm, loop_margins, spectral_abscissa

__all__ = [
    "ReferenceSystemCheck",
    "l1_filter",
    "l0_delay_margin",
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
