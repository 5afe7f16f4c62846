"""L1 norm of the impulse response of a stable SISO channel, with a certified error bound.

The integral ``int_0^inf |c e^{At} b| dt`` is computed as a sum of *exact* integrals of
``g(t) = c e^{At} b`` between consecutive zeros of ``g``:

* between zeros ``g`` keeps its sign, and ``int_{t1}^{t2} g = c A^{-1} (x(t2) - x(t1))`` with
  ``x(t) = e^{At} b`` is exact, so there is no quadrature error;
* zeros are detected on a grid fine enough for every mode still alive (step ``0.25/|lambda|``),
  including pairs hidden inside one step (cubic Hermite check on ``g, g'``), and refined by
  Newton iterations on the exact ``g``;
* the integration stops when the Cauchy-Schwarz tail bound of thesis Sec. 17.4,
  ``int_T^inf |g| <= sqrt(x(T)^T Q_a x(T) / (2a))`` with
  ``(A + aI)^T Q_a + Q_a (A + aI) + c^T c = 0``, is below the requested tolerance.

Hence the returned error bound is a true bound on the truncated tail plus round-off; it is not a
heuristic "integrate to 50 time constants".

The grid loop is compiled (:mod:`adaptflight.lti._l1_kernel`); this module prepares what it
reads: the balanced realisation, the Gramian, and per grid step the sub-step table.
"""

from __future__ import annotations

import numpy as np

from adaptflight._lazy import scipy_linalg as sla

__all__ = ["impulse_l1"]

_DEAD = 50.0  # a mode is negligible after 50 of its time constants (e^-50 ~ 2e-22)


class _SubstepExp:
    """The table for ``e^{A tau h} x``, ``tau`` in [0, 1]: sub-steps plus a short Taylor series.

    ``e^{A tau h} = E^j e^{A d}`` with ``E = e^{A h / M}``, ``j = floor(tau M)`` and
    ``||A d|| <= r``: ``r = 1/8`` unless the table is capped (4096 sub-steps), and as many
    Taylor terms as make the remainder ``r^(K+1) / (K+1)! e^r`` below 1e-17 (10 terms at
    ``r = 1/8``; at most 14): exact to round-off.
    """

    def __init__(self, A: np.ndarray, h: float):
        self.h = h
        norm = np.linalg.norm(A * h, 1)
        self.M = int(min(4096, max(1, np.ceil(norm / 0.125))))
        r = norm / self.M
        # bound: the remainder after K terms; a capped table (||A d|| > 1/8) keeps the 14 terms
        # it always had (its Taylor core is then not exact; only the zero refinement uses it)
        self.K, bound = 0, r * np.exp(min(r, 50.0))
        while bound > 1e-17 and self.K < 14:
            self.K += 1
            bound *= r / (self.K + 1)
        E = sla.expm(A * (h / self.M))
        # the table E^0..E^M by doubling: E^{k + 2^i} = E^k E^{2^i}, one stacked product per i
        P = np.eye(A.shape[0])[None]
        Ek = E
        while P.shape[0] < self.M + 1:
            P = np.concatenate([P, P @ Ek])
            Ek = Ek @ Ek
        self.P = P[: self.M + 1]  # (M + 1, n, n)


class IllConditionedRealisation(ArithmeticError):
    """The state-space realisation is too ill-conditioned for a certified L1 norm."""


def impulse_l1(A: np.ndarray, b: np.ndarray, c: np.ndarray, rtol: float, eig=None):
    """L1 norm of ``g(t) = c e^{At} b`` for Hurwitz ``A``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Hurwitz state matrix.
    b, c : ndarray, shape (n,)
        Input and output vectors.
    rtol : float
        Relative accuracy wanted.
    eig : ndarray, shape (n,), optional
        Eigenvalues of ``A`` if the caller has them (balancing does not change them).

    Returns
    -------
    value : float
        ``int_0^inf |g(t)| dt``.
    error_bound : float
        Bound on ``|value - true value|`` (tail bound plus round-off).
    t_end : float
        Horizon integrated, s.
    n_zeros : int
        Number of sign changes of ``g`` found.
    """
    from adaptflight.lti import _l1_kernel as kern  # numba: imported when first needed

    n = A.shape[0]
    if n == 0 or not np.any(b) or not np.any(c):
        return 0.0, 0.0, 0.0, 0
    # Balancing improves the conditioning of expm, the Gramian and the zero search.
    Ab, T = sla.matrix_balance(A, permute=False, separate=True)
    s = T[0]
    A, b, c = Ab, b / s, c * s
    eig = np.linalg.eigvals(A) if eig is None else np.asarray(eig)
    alpha = -float(np.max(eig.real))
    a = 0.5 * alpha
    Qa = sla.solve_continuous_lyapunov((A + a * np.eye(n)).T, -np.outer(c, c))
    Qa = 0.5 * (Qa + Qa.T)
    ev = np.linalg.eigvalsh(Qa) if np.all(np.isfinite(Qa)) else np.array([-np.inf])
    if ev[0] < -1e-8 * max(abs(ev[-1]), 1e-300):
        # the shifted observability Gramian must be PSD; it is not when the realisation is too
        # ill-conditioned (e.g. a companion form with coefficients over 1e20): never guess
        raise IllConditionedRealisation(
            f"the tail bound's Gramian is indefinite (min eigenvalue {ev[0]:.3g}, max {ev[-1]:.3g})"
        )

    def tail(x):
        return float(np.sqrt(max(x @ Qa @ x, 0.0) / (2 * a)))

    total_bound = tail(b)
    if total_bound == 0.0:
        return 0.0, 0.0, 0.0, 0
    w = np.linalg.solve(A.T, c)  # c A^{-1} as a row: exact segment integrals
    cA = c @ A
    # Grid steps: each mode needs ~25 points per radian of its |lambda| while it is alive.
    mag = np.abs(eig)
    death = _DEAD / (-eig.real)
    t = 0.0
    x = np.array(b, dtype=float)  # advanced in place by the kernel
    acc = np.zeros(5)  # value, sign changes, steps, max |segment integral|, tail bound
    table = None
    Ac, cc, cAc, wc, Qc = (np.ascontiguousarray(v, dtype=float) for v in (A, c, cA, w, Qa))
    while True:
        alive = death > t
        rho = float(np.max(mag[alive])) if np.any(alive) else float(np.min(mag))
        h = 0.25 / rho
        # this step holds until the next mode dies
        t_stop = float(np.min(death[alive])) if np.any(alive) else np.inf
        if table is None or table.h != h:
            table = _SubstepExp(A, h)
        t, status = kern.l1_chunks(Ac, table.P, table.K, h, cc, cAc, wc, Qc, a, rtol, x, t, t_stop,
                                   acc)  # fmt: skip
        if status == kern.CONVERGED:
            break
        if status == kern.STEP_LIMIT:
            raise RuntimeError(
                f"L1 norm did not converge within {kern.MAX_STEPS} steps (t = {t:.3g} s, tail "
                f"bound {acc[4]:.3g}); the system may be too stiff or too lightly damped"
            )
    value, n_zeros = float(acc[0]), int(acc[1])
    # each split at a zero rounds like one segment integral: the largest of them bounds it
    roundoff = 64 * np.finfo(float).eps * (value + n_zeros * acc[3])
    return value, float(acc[4]) + roundoff, t, n_zeros
