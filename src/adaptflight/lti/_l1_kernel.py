"""The compiled chunk loop of :func:`adaptflight.lti._l1.impulse_l1` (numba).

One call integrates ``|c e^{At} b|`` over consecutive chunks of one grid step ``h``, from ``t``
until ``t_stop`` (the next mode's death) or until the tail bound meets the tolerance. Per grid
step: the exact segment integral, the sign-change test, the hidden-pair test on the Hermite cubic
of ``g, g'``, and for each zero a cubic bisection seed refined by Newton on the exact ``g``. The
algorithm and its reasons are in :mod:`adaptflight.lti._l1`; this module only runs it without
the interpreter (the numpy form spent 0.4 ms of a 1.5 ms ten-state norm in Python bookkeeping).

Every array is float64 and C-contiguous; states are rows (``X[k]`` is ``x(t + k h)``).
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight._numba import njit, sign

CHUNK = 1024  # grid points per block of the doubling propagation
MAX_STEPS = 20_000_000
TAU_TOL = 1e-10  # Newton stops when its step is below this (in units of the grid step)
_LEVELS = 11  # powers Phi^(2^i), i < 11, fill a chunk of CHUNK + 1 = 2^10 + 1 columns

CONTINUE, CONVERGED, STEP_LIMIT = 0, 1, 2


@njit(cache=True, error_model="numpy", inline="always")
def _signbit(v):
    return math.copysign(1.0, v) < 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _cubic(ca, cb, cc, cd, tau):
    return ((ca * tau + cb) * tau + cc) * tau + cd


@njit(cache=True, error_model="numpy")
def _bisect(ca, cb, cc, cd, lo, hi):
    """A sign change of the cubic on [lo, hi], to 2^-24 of the bracket: only Newton's seed."""
    flo = _cubic(ca, cb, cc, cd, lo)
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        fm = _cubic(ca, cb, cc, cd, mid)
        if sign(fm) == sign(flo):
            lo = mid
            flo = fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True, error_model="numpy")
def _substep(A, P, K, h, xs, tau, out, term, tmp):
    """``out = e^{A tau h} xs`` from the sub-step table ``P[j] = e^{A j h / M}`` and ``K`` Taylor
    terms of ``e^{A d}``, ``d = (tau - j/M) h`` (exact to round-off; see ``_SubstepExp``)."""
    n = xs.size
    M = P.shape[0] - 1
    j = min(max(int(math.floor(tau * M)), 0), M)
    d = (tau - j / M) * h
    for r in range(n):
        s = 0.0
        for q in range(n):
            s += P[j, r, q] * xs[q]
        out[r] = s
        term[r] = s
    for i in range(1, K + 1):
        f = d / i
        for r in range(n):
            s = 0.0
            for q in range(n):
                s += A[r, q] * term[q]
            tmp[r] = s * f
        for r in range(n):
            term[r] = tmp[r]
            out[r] += tmp[r]


@njit(cache=True, error_model="numpy")
def _refine(A, P, K, h, c, cA, xs, tau, lo, hi, X, term, tmp):
    """Newton on the exact ``g`` from ``tau`` within [lo, hi]; the state at the root in ``X``."""
    for _ in range(8):
        _substep(A, P, K, h, xs, tau, X, term, tmp)
        g = np.dot(X, c)
        dg = np.dot(X, cA) * h
        step = g / dg if dg != 0.0 else 0.0
        if abs(step) < TAU_TOL:
            return tau
        tau = min(max(tau - step, lo), hi)
    _substep(A, P, K, h, xs, tau, X, term, tmp)
    return tau


@njit(cache=True, error_model="numpy")
def _diff_dot(a, b, w):
    """``w . (a - b)``."""
    s = 0.0
    for r in range(w.size):
        s += w[r] * (a[r] - b[r])
    return s


@njit(cache=True, error_model="numpy")
def l1_chunks(A, P, K, h, c, cA, w, Qa, a, rtol, x, t, t_stop, acc):
    """Integrate from ``t`` with grid step ``h`` until ``t >= t_stop`` or convergence.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Balanced Hurwitz state matrix.
    P : ndarray, shape (M + 1, n, n)
        ``e^{A j h / M}``, ``j = 0..M``; ``P[M]`` is the grid step's transition matrix.
    K : int
        Taylor terms of the sub-step remainder.
    h : float
        Grid step, s.
    c, cA, w : ndarray, shape (n,)
        Output row, ``c A`` and ``c A^{-1}`` (the exact segment integral's row).
    Qa : ndarray, shape (n, n)
        The tail bound's shifted Gramian; ``a`` its shift, 1/s.
    rtol : float
        Relative accuracy wanted.
    x : ndarray, shape (n,)
        State at ``t``, updated in place.
    t, t_stop : float
        Start, and the time at which the grid step changes (``inf`` if never), s.
    acc : ndarray, shape (5,)
        Running ``[value, sign changes, steps, max |segment integral|, tail bound]``, updated.

    Returns
    -------
    t : float
        Time reached, s.
    status : int
        ``CONTINUE`` (``t >= t_stop``), ``CONVERGED`` or ``STEP_LIMIT``.
    """
    n = x.size
    PT = np.empty((_LEVELS, n, n))  # (Phi^(2^i))^T: row states advance as X[k:k+w] = X[:w] @ PT
    PT[0] = P[P.shape[0] - 1].T
    for i in range(1, _LEVELS):
        PT[i] = np.dot(PT[i - 1], PT[i - 1])
    X = np.empty((CHUNK + 1, n))
    g = np.empty(CHUNK + 1)
    dg = np.empty(CHUNK + 1)
    xz = np.empty(n)
    xa = np.empty(n)
    xb = np.empty(n)
    term = np.empty(n)
    tmp = np.empty(n)
    while True:
        steps_left = (t_stop - t) / h
        m = CHUNK if steps_left >= CHUNK else max(1, int(math.ceil(steps_left)))
        X[0] = x
        k = 1
        lev = 0
        while k < m + 1:
            wd = min(k, m + 1 - k)
            np.dot(X[:wd], PT[lev], X[k : k + wd])
            k += wd
            lev += 1
        for k in range(m + 1):
            g[k] = np.dot(X[k], c)
            dg[k] = np.dot(X[k], cA) * h
        chunk_sum = 0.0
        max_seg = acc[3]
        zeros = 0
        for k in range(m):
            g0 = g[k]
            g1 = g[k + 1]
            seg = _diff_dot(X[k + 1], X[k], w)
            max_seg = max(max_seg, abs(seg))
            contrib = abs(seg)
            flip = (_signbit(g0) != _signbit(g1)) and (g0 != 0.0 or g1 != 0.0)
            # the Hermite cubic on tau in [0, 1] through g0, g1 with slopes dg[k], dg[k + 1]
            ca = 2.0 * g0 - 2.0 * g1 + dg[k] + dg[k + 1]
            cb = -3.0 * g0 + 3.0 * g1 - 2.0 * dg[k] - dg[k + 1]
            cc = dg[k]
            if flip:
                tau = _bisect(ca, cb, cc, g0, 0.0, 1.0)
                _refine(A, P, K, h, c, cA, X[k], tau, 0.0, 1.0, xz, term, tmp)
                contrib = abs(_diff_dot(xz, X[k], w)) + abs(_diff_dot(X[k + 1], xz, w))
                zeros += 1
            else:
                # hidden pair: an interior extremum of the cubic near zero or of the other sign
                qa = 3.0 * ca
                qb = 2.0 * cb
                disc = qb * qb - 4.0 * qa * cc
                sq = math.sqrt(max(disc, 0.0))
                cand = False
                te = 0.5
                for sgn in (-1.0, 1.0):
                    r = -cc / qb if qa == 0.0 else (-qb + sgn * sq) / (2.0 * qa)
                    if disc >= 0.0 and math.isfinite(r) and 0.0 < r < 1.0:
                        pv = _cubic(ca, cb, cc, g0, r)
                        near = abs(pv) <= 0.05 * max(abs(g0), abs(g1))
                        if (near or _signbit(pv) != _signbit(g0)) and not cand:
                            te = r
                            cand = True
                if cand:
                    # the exact g at the extremum decides whether two zeros hide in the step
                    _substep(A, P, K, h, X[k], te, xz, term, tmp)
                    if _signbit(np.dot(xz, c)) != _signbit(g0):
                        za = _bisect(ca, cb, cc, g0, 0.0, te)
                        _refine(A, P, K, h, c, cA, X[k], za, 0.0, te, xa, term, tmp)
                        zb = _bisect(ca, cb, cc, g0, te, 1.0)
                        _refine(A, P, K, h, c, cA, X[k], zb, te, 1.0, xb, term, tmp)
                        contrib = (
                            abs(_diff_dot(xa, X[k], w))
                            + abs(_diff_dot(xb, xa, w))
                            + abs(_diff_dot(X[k + 1], xb, w))
                        )
                        zeros += 2
            chunk_sum += contrib
        acc[0] += chunk_sum
        acc[1] += zeros
        acc[2] += m
        acc[3] = max_seg
        x[:] = X[m]
        t += m * h
        q = 0.0
        for r in range(n):
            q += x[r] * np.dot(Qa[r], x)
        tb = math.sqrt(max(q, 0.0) / (2.0 * a))
        acc[4] = tb
        if tb <= 0.25 * rtol * acc[0] or tb == 0.0:
            return t, CONVERGED
        if acc[2] > MAX_STEPS:
            return t, STEP_LIMIT
        if t >= t_stop:
            return t, CONTINUE
