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
"""

from __future__ import annotations

import numpy as np

from adaptflight._lazy import scipy_linalg as sla

__all__ = ["impulse_l1"]

_CHUNK = 1024  # grid points per block of the doubling propagation
_DEAD = 50.0  # a mode is negligible after 50 of its time constants (e^-50 ~ 2e-22)
_MAX_STEPS = 20_000_000


def _propagate(Phi: np.ndarray, x0: np.ndarray, m: int) -> np.ndarray:
    """States ``Phi^k x0`` for ``k = 0..m`` by doubling, shape ``(n, m + 1)``."""
    X = np.empty((x0.size, m + 1))
    X[:, 0] = x0
    P = Phi
    k = 1  # columns filled
    while k < m + 1:
        w = min(k, m + 1 - k)
        np.matmul(P, X[:, :w], out=X[:, k : k + w])
        k += w
        P = P @ P
    return X


def _cubic_hermite(g0, g1, d0, d1):
    """Coefficients of the cubic on tau in [0, 1] with values g0, g1 and slopes d0, d1."""
    a = 2 * g0 - 2 * g1 + d0 + d1
    b = -3 * g0 + 3 * g1 - 2 * d0 - d1
    return a, b, d0, g0


def _cubic_eval(coef, tau):
    a, b, c, d = coef
    return ((a * tau + b) * tau + c) * tau + d


def _bisect_cubic(coef, lo, hi, iters=24):
    """Vectorised bisection for a sign change of the cubic on [lo, hi].

    The cubic only seeds Newton on the exact ``g`` (:func:`_refine_zeros`): it differs from
    ``g`` by O(h^4) anyway, so a bracket of 2^-24 is all the seed needs."""
    flo = _cubic_eval(coef, lo)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        fm = _cubic_eval(coef, mid)
        left = np.sign(fm) == np.sign(flo)
        lo = np.where(left, mid, lo)
        flo = np.where(left, fm, flo)
        hi = np.where(left, hi, mid)
    return 0.5 * (lo + hi)


class _SubstepExp:
    """``e^{A tau h} x`` for many ``tau`` in [0, 1]: a sub-step table plus a short Taylor series.

    ``e^{A tau h} = E^j e^{A d}`` with ``E = e^{A h / M}``, ``j = floor(tau M)`` and
    ``||A d|| <= r``: ``r = 1/8`` unless the table is capped (4096 sub-steps), and as many
    Taylor terms as make the remainder ``r^(K+1) / (K+1)! e^r`` below 1e-17 (10 terms at
    ``r = 1/8``; at most 14): exact to round-off.
    """

    def __init__(self, A: np.ndarray, h: float):
        self.A, self.h = A, h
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

    def __call__(self, x_start: np.ndarray, tau: np.ndarray) -> np.ndarray:
        j = np.clip(np.floor(tau * self.M).astype(int), 0, self.M)
        d = (tau - j / self.M) * self.h  # in [0, h/M]
        y = np.einsum("kij,kj->ki", self.P[j], x_start)
        term = y
        out = y.copy()
        At = self.A.T
        for i in range(1, self.K + 1):
            term = (term @ At) * (d[:, None] / i)
            out += term
        return out


_TAU_TOL = 1e-10  # Newton stops when every step is below this (in units of the grid step)


def _refine_zeros(expa, c, cA, x_start, h, tau, lo, hi):
    """Newton on the exact ``g`` for zeros at ``t_k + tau h``; returns tau and the states there.

    The sum of the two exact integrals either side of a split point is stationary at the true
    zero (its derivative is ``|g|`` there), so a split ``delta h`` off the zero costs only
    ``O(|g'| (delta h)^2)``: ``delta = 1e-10`` is far below round-off, and the states returned
    are those at the last iterate (no extra evaluation).
    """
    for _ in range(8):
        X = expa(x_start, tau)
        g = X @ c
        dg = (X @ cA) * h
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(dg != 0, g / dg, 0.0)
        if np.all(np.abs(step) < _TAU_TOL):
            break
        tau = np.clip(tau - step, lo, hi)
    else:
        X = expa(x_start, tau)
    return tau, X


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
    order = np.argsort(death)
    t = 0.0
    x = b.copy()
    value = 0.0
    n_zeros = 0
    steps = 0
    expa = None
    while True:
        alive = death[order] > t
        rho = float(np.max(mag[order][alive])) if np.any(alive) else float(np.min(mag))
        h = 0.25 / rho
        # Stay on this step until the next mode dies, at most one chunk.
        nxt = death[order][alive]
        horizon = float(np.min(nxt)) - t if nxt.size else np.inf
        m = int(min(_CHUNK, max(1, np.ceil(horizon / h))))
        if expa is None or expa.h != h:  # the step changes only when a mode dies
            expa = _SubstepExp(A, h)
        Phi = expa.P[-1]
        X = _propagate(Phi, x, m)  # (n, m+1)
        g = c @ X
        dg = (cA @ X) * h
        seg = w @ (X[:, 1:] - X[:, :-1])  # exact integral of g over each step
        g0, g1 = g[:-1], g[1:]
        flip = np.signbit(g0) != np.signbit(g1)
        flip &= (g0 != 0) | (g1 != 0)
        # Hidden pairs: the Hermite cubic has an interior extremum of the other sign.
        coef = _cubic_hermite(g0, g1, dg[:-1], dg[1:])
        qa, qb, qc = 3 * coef[0], 2 * coef[1], coef[2]
        disc = qb * qb - 4 * qa * qc
        cand = np.zeros_like(flip)
        tau_ext = np.full(g0.shape, 0.5)
        with np.errstate(divide="ignore", invalid="ignore"):
            sq = np.sqrt(np.maximum(disc, 0.0))
            for r in ((-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)):
                r = np.where(qa == 0, -qc / qb, r)
                ok = (disc >= 0) & np.isfinite(r) & (r > 0) & (r < 1)
                pv = _cubic_eval(coef, np.where(ok, r, 0.5))
                near = ok & ~flip & (np.abs(pv) <= 0.05 * np.maximum(np.abs(g0), np.abs(g1)))
                near |= ok & ~flip & (np.signbit(pv) != np.signbit(g0))
                tau_ext = np.where(near & ~cand, r, tau_ext)
                cand |= near
        contrib = np.abs(seg)
        k1 = np.flatnonzero(flip)
        if k1.size:
            tau0 = _bisect_cubic(tuple(q[k1] for q in coef), np.zeros(k1.size), np.ones(k1.size))
            _, xz = _refine_zeros(expa, c, cA, X[:, k1].T, h, tau0, 0.0, 1.0)
            left = (xz - X[:, k1].T) @ w
            right = (X[:, k1 + 1].T - xz) @ w
            contrib[k1] = np.abs(left) + np.abs(right)
            n_zeros += k1.size
        k2 = np.flatnonzero(cand)
        if k2.size:
            # Exact value at the cubic's extremum decides whether two zeros hide in the step.
            te = tau_ext[k2]
            xe = expa(X[:, k2].T, te)
            ge = xe @ c
            two = np.signbit(ge) != np.signbit(g0[k2])
            if np.any(two):
                kk = k2[two]
                xs = X[:, kk].T
                cf = tuple(q[kk] for q in coef)
                za, xa = _refine_zeros(
                    expa, c, cA, xs, h, _bisect_cubic(cf, np.zeros(kk.size), te[two]), 0.0, te[two]
                )
                zb, xb = _refine_zeros(
                    expa, c, cA, xs, h, _bisect_cubic(cf, te[two], np.ones(kk.size)), te[two], 1.0
                )
                contrib[kk] = (
                    np.abs((xa - xs) @ w)
                    + np.abs((xb - xa) @ w)
                    + np.abs((X[:, kk + 1].T - xb) @ w)
                )
                n_zeros += 2 * kk.size
        value += float(np.sum(contrib))
        x = X[:, -1]
        t += m * h
        steps += m
        tb = tail(x)
        if tb <= 0.25 * rtol * value or tb == 0.0:
            break
        if steps > _MAX_STEPS:
            raise RuntimeError(
                f"L1 norm did not converge within {_MAX_STEPS} steps (t = {t:.3g} s, tail bound "
                f"{tb:.3g}); the system may be too stiff or too lightly damped"
            )
    roundoff = 64 * np.finfo(float).eps * (value + n_zeros * np.max(np.abs(seg), initial=0.0))
    return value, tb + roundoff, t, n_zeros
