"""The projection operator (thesis Sec. 6.2.5, Eq. (6.14)-(6.26), App. 16) in consistent forms.

Convex function of a ball of radius ``theta_max`` around a centre ``c`` (the thesis's translated
centre, Eq. (6.20)-(6.26), written directly in ``theta``)::

    f(theta) = ((1 + eps) |theta - c|^2 - theta_max^2) / (eps theta_max^2)
    grad f   = 2 (1 + eps) (theta - c) / (eps theta_max^2)

``Omega_0 = {f <= 0}`` (radius ``theta_max/sqrt(1+eps)``, where ``y`` passes unchanged) and
``Omega_1 = {f <= 1}`` (radius ``theta_max``, never left). The Gamma-weighted operator::

    Proj_G(theta, y) = G y - G grad f grad f^T G y f / (grad f^T G grad f)
                                                     if f > 0 and y^T G grad f > 0
                     = G y                                                     otherwise

(the printed Eq. (6.14) mixes the weighted and unweighted forms, spec erratum E16). The law is
``theta' = Proj_G(theta, y)`` with ``y = -psi e^T P B``: the minus goes *inside* (E22).

Matrix parameters ``theta`` of shape ``(N, m)`` are projected column by column, each column with its
own set. :class:`IntervalProjection` treats every element as its own 1-D set (the thesis's quadrotor
bounds, e.g. Eq. (13.27)); it requires a diagonal gain.

A discrete law step (:meth:`~adaptflight.laws.AdaptiveLaw.step`) integrates
``theta + ts Proj(theta, y)`` and then :meth:`contain` maps a result outside ``Omega_1`` back onto
its boundary, so a sampled estimate can never leave the set whatever the step size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = ["BallProjection", "IntervalProjection"]


def _eps(eps) -> float:
    e = positive("eps", eps)
    if e > 1:
        raise ParameterError(describe("eps", "in (0, 1]", eps))
    return e


@dataclass(frozen=True, kw_only=True)
class BallProjection:
    """Projection onto balls (one per column of ``theta``).

    Parameters
    ----------
    radius : float or array_like (m,)
        ``theta_max`` of each column's ball.
    center : array_like, shape (N, m) or (N,), optional
        Centre ``c`` (default 0).
    eps : float
        Width of the transition band, in (0, 1] (thesis: (0, 1); 0.9 in Ch. 14).
    mode : str
        ``estimate_in_prior`` (thesis: the estimate stays in the ball of ``radius``) or
        ``truth_in_prior`` (``radius`` scaled by ``sqrt(1+eps)`` so that every true value in the
        prior ball lies in ``Omega_0``, which the stability argument needs; spec Sec. 6.6).
    """

    radius: object
    center: object = 0.0
    eps: float = 0.1
    mode: str = "estimate_in_prior"

    def __post_init__(self):
        _eps(self.eps)
        r = np.atleast_1d(np.asarray(self.radius, float))
        if r.ndim != 1 or not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise ParameterError(
                describe("radius", "positive and finite (one per column)", self.radius)
            )
        if self.mode not in ("estimate_in_prior", "truth_in_prior"):
            raise ParameterError(
                describe("mode", "'estimate_in_prior' or 'truth_in_prior'", self.mode)
            )
        if not np.all(np.isfinite(np.asarray(self.center, float))):
            raise ParameterError(describe("center", "finite", self.center))

    @property
    def theta_max(self) -> np.ndarray:
        """Radius of ``Omega_1`` per column."""
        r = np.atleast_1d(np.asarray(self.radius, float))
        return r * np.sqrt(1 + self.eps) if self.mode == "truth_in_prior" else r

    def geometry(self, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre ``(N, m)``, ``theta_max`` and ``theta_max^2`` per column for an estimate of
        ``shape`` (the numbers the numpy step and the C module project with)."""
        return self._geometry(tuple(shape))

    def _geometry(self, shape: tuple[int, int]):
        """Centre ``(N, m)``, ``theta_max`` and ``theta_max^2`` per column, cached per shape."""
        cache = self.__dict__.setdefault("_cache", {})
        if shape not in cache:
            c = np.asarray(self.center, float)
            if c.ndim == 1:
                c = c[:, None]
            tm = np.broadcast_to(self.theta_max, (shape[1],)).copy()
            cb = np.broadcast_to(c, shape).copy()
            cache[shape] = (cb, tm, tm * tm, not cb.any())
        return cache[shape][:3]

    def _offset(self, theta: np.ndarray) -> np.ndarray:
        self._geometry(theta.shape[-2:])
        c, _, _, zero = self.__dict__["_cache"][theta.shape[-2:]]
        return theta if zero else theta - c

    def f(self, theta: np.ndarray) -> np.ndarray:
        """Convex function per column, shape ``(..., m)``."""
        c, _, tm2 = self._geometry(theta.shape[-2:])
        d = theta - c
        return ((1 + self.eps) * np.sum(d * d, axis=-2) - tm2) / (self.eps * tm2)

    def grad(self, theta: np.ndarray) -> np.ndarray:
        """Gradient of :meth:`f`, shape of ``theta``."""
        c, _, tm2 = self._geometry(theta.shape[-2:])
        return 2 * (1 + self.eps) * (theta - c) / (self.eps * tm2)

    def apply(self, theta: np.ndarray, y: np.ndarray, gamma) -> np.ndarray:
        """``Proj_Gamma(theta, y)`` for ``theta, y`` of shape ``(n_runs, N, m)``; ``gamma`` a float
        or an ``(N, N)`` matrix."""
        c, _, tm2 = self._geometry(theta.shape[-2:])
        d = self._offset(theta)
        n2 = np.einsum("rnm,rnm->rm", d, d)
        if not (n2 * (1 + self.eps) > tm2).any():  # f <= 0 everywhere: y passes unchanged
            return gamma * y if np.ndim(gamma) == 0 else np.einsum("ij,rjk->rik", gamma, y)
        f = ((1 + self.eps) * n2 - tm2) / (self.eps * tm2)
        gf = (2 * (1 + self.eps) / (self.eps * tm2)) * d
        if np.ndim(gamma) == 0:
            gy, ggf = gamma * y, gamma * gf
        else:
            gy = np.einsum("ij,rjk->rik", gamma, y)
            ggf = np.einsum("ij,rjk->rik", gamma, gf)
        push = np.sum(y * ggf, axis=-2)  # y^T G grad f per column
        den = np.sum(gf * ggf, axis=-2)
        active = (f > 0) & (push > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = np.where(active, push * f / np.where(den > 0, den, 1.0), 0.0)
        return gy - ggf * corr[:, None, :]

    def contain(self, theta: np.ndarray) -> np.ndarray:
        """Map points outside ``Omega_1`` radially onto its boundary (inside points unchanged)."""
        c, tm, tm2 = self._geometry(theta.shape[-2:])
        d = self._offset(theta)
        n2 = np.einsum("rnm,rnm->rm", d, d)
        if not (n2 > tm2).any():
            return theta
        scale = np.where(n2 > tm2, tm / np.sqrt(np.maximum(n2, 1e-300)), 1.0)
        return c + d * scale[..., None, :]

    def check_shape(self, shape: tuple[int, int]) -> None:
        N, m = shape
        if self.theta_max.size not in (1, m):
            raise DimensionError(
                describe("radius", f"a scalar or one per column ({m})", self.theta_max.size)
            )
        c = np.asarray(self.center, float)
        if c.ndim and c.shape not in ((N,), (N, m)):
            raise DimensionError(describe("center", f"of shape ({N},) or ({N}, {m})", c.shape))


@dataclass(frozen=True, kw_only=True)
class IntervalProjection:
    """Element-wise projection onto intervals ``[low, high]`` (translated centre, Eq. 6.21-6.26).

    Each element is a scalar projection with centre ``(low + high)/2`` and ``theta_max =
    (high - low)/2`` (``mode="estimate_in_prior"``: the estimate stays in ``[low, high]``).
    Requires a diagonal adaptation gain.
    """

    low: object
    high: object
    eps: float = 0.1
    mode: str = "estimate_in_prior"

    def __post_init__(self):
        _eps(self.eps)
        lo, hi = np.asarray(self.low, float), np.asarray(self.high, float)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ParameterError(describe("low/high", "finite", (self.low, self.high)))
        if np.any(
            np.broadcast_to(hi, np.broadcast_shapes(lo.shape, hi.shape))
            <= np.broadcast_to(lo, np.broadcast_shapes(lo.shape, hi.shape))
        ):
            raise ParameterError(
                describe("interval [low, high]", "non-empty (low < high)", (self.low, self.high))
            )
        if self.mode not in ("estimate_in_prior", "truth_in_prior"):
            raise ParameterError(
                describe("mode", "'estimate_in_prior' or 'truth_in_prior'", self.mode)
            )

    def bounds(self, shape) -> tuple[np.ndarray, ...]:
        """``(centre, half-width, low, high, inner half-width)`` broadcast to ``shape`` (the
        estimate's ``(N, m)``): the numbers the numpy step, the compiled step and the C module
        all project with."""
        return self._cm(tuple(shape))

    def _cm(self, shape):
        cache = self.__dict__.setdefault("_cache", {})
        if shape not in cache:
            cache[shape] = self._centre_radius(shape)
        return cache[shape]

    def _centre_radius(self, shape):
        lo = np.broadcast_to(
            np.asarray(self.low, float).reshape(
                np.asarray(self.low).shape + (1,) * (2 - np.ndim(self.low))
            ),
            shape,
        )
        hi = np.broadcast_to(
            np.asarray(self.high, float).reshape(
                np.asarray(self.high).shape + (1,) * (2 - np.ndim(self.high))
            ),
            shape,
        )
        c = 0.5 * (lo + hi)
        tm = 0.5 * (hi - lo)
        if self.mode == "truth_in_prior":
            tm = tm * np.sqrt(1 + self.eps)
            return c, tm, c - tm, c + tm, tm / np.sqrt(1 + self.eps)
        # the set's own end points, not c -+ tm: rounding would move them by an ulp and refuse
        # a valid estimate that sits on a bound (e.g. 1.31 in [1.31, 9.54])
        return c, tm, lo, hi, tm / np.sqrt(1 + self.eps)

    def apply(self, theta: np.ndarray, y: np.ndarray, gamma) -> np.ndarray:
        """Element-wise ``Proj``; ``gamma`` a float, the diagonal ``(N,)`` or a diagonal matrix."""
        nd = np.ndim(gamma)
        g = gamma if nd == 0 else (gamma[:, None] if nd == 1 else np.diag(gamma)[:, None])
        c, tm, lo, hi, inner = self._cm(theta.shape[-2:])
        d = theta - c
        gy = g * y
        if (np.abs(d) <= inner).all():  # inside Omega_0 everywhere (f <= 0): no correction
            return gy
        f = ((1 + self.eps) * d * d - tm * tm) / (self.eps * tm * tm)
        active = (f > 0) & (y * d > 0)
        return np.where(active, gy * (1 - f), gy)

    def contain(self, theta: np.ndarray) -> np.ndarray:
        _, _, lo, hi, _ = self._cm(theta.shape[-2:])
        return np.minimum(np.maximum(theta, lo), hi)

    def check_shape(self, shape: tuple[int, int]) -> None:
        for name, v in (("low", self.low), ("high", self.high)):
            a = np.asarray(v, float)
            try:
                np.broadcast_to(
                    a.reshape(a.shape + (1,) * (2 - a.ndim)) if a.ndim < 2 else a, shape
                )
            except ValueError:
                raise DimensionError(
                    describe(name, f"broadcastable to theta's shape {shape}", a.shape)
                ) from None
