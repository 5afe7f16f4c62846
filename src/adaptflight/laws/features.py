"""Feature maps for neural-network adaptive control (thesis Ch. 5) and the domain guard of Sec. 5.3.

Batched: ``x`` of shape ``(n_runs, m)`` gives features ``(n_runs, N)`` and Jacobians
``(n_runs, N, m)`` (needed by adaptive loop recovery, Eq. (6.51)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = ["ModulationFunction", "RBFNetwork", "SigmoidNN", "identity", "rbf_default_width"]


def identity(x):
    """The identity regressor / input map ``x -> x`` (the schemes' default ``psi`` and ``g``)."""
    return x


def rbf_default_width(centers) -> float:
    """``sigma = d_max / sqrt(2 N)`` (Sec. 5.2), ``d_max`` the largest distance between centres."""
    C = np.atleast_2d(np.asarray(centers, float))
    if C.shape[0] < 2:
        raise ParameterError(describe("centers", "at least two centres", C.shape))
    d = np.sqrt(((C[:, None, :] - C[None, :, :]) ** 2).sum(-1)).max()
    return float(d / np.sqrt(2 * C.shape[0]))


@dataclass(frozen=True, kw_only=True)
class RBFNetwork:
    """``psi_i(x) = exp(-|x - C_i|^2 / (2 sigma^2))`` plus a bias feature 1 (Eq. (5.7)).

    Parameters
    ----------
    centers : array_like, shape (N, m)
    width : float, optional
        ``sigma``; default :func:`rbf_default_width`.
    bias : bool
        Append the constant feature (the last row of ``Theta`` is the bias, Def. 5.2.1).
    """

    centers: object
    width: float | None = None
    bias: bool = True

    def __post_init__(self):
        C = np.atleast_2d(np.asarray(self.centers, float))
        if C.ndim != 2 or not np.all(np.isfinite(C)):
            raise ParameterError(describe("centers", "a finite (N, m) array", np.shape(C)))
        w = rbf_default_width(C) if self.width is None else positive("width", self.width)
        object.__setattr__(self, "_cw", (C, w))

    @property
    def n_features(self) -> int:
        return self._cw[0].shape[0] + int(self.bias)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        C, w = self._cw
        x = np.atleast_2d(x)
        if x.shape[1] != C.shape[1]:
            raise DimensionError(describe("x", f"with {C.shape[1]} columns", x.shape))
        d2 = ((x[:, None, :] - C[None]) ** 2).sum(-1)
        phi = np.exp(-d2 / (2 * w * w))
        return np.concatenate([phi, np.ones((x.shape[0], 1))], axis=1) if self.bias else phi

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        C, w = self._cw
        x = np.atleast_2d(x)
        phi = self(x)[:, : C.shape[0]]
        J = -(x[:, None, :] - C[None]) / (w * w) * phi[:, :, None]
        if self.bias:
            J = np.concatenate([J, np.zeros((x.shape[0], 1, x.shape[1]))], axis=1)
        return J


_ACT = {
    "logistic": (lambda v: 1 / (1 + np.exp(-v)), lambda s, v: s * (1 - s)),
    # Eq. (5.4) as printed: (1 - e^-v)/(1 + e^-v) = tanh(v/2) (spec erratum E12)
    "bipolar_sigmoid": (lambda v: np.tanh(v / 2), lambda s, v: 0.5 * (1 - s * s)),
    "tanh": (np.tanh, lambda s, v: 1 - s * s),
}


@dataclass(frozen=True, kw_only=True)
class SigmoidNN:
    """Single-hidden-layer features ``[sigma(V^T x + a); 1]`` (Def. 5.1.1, Eq. (5.1)).

    With fixed inner weights ``V (m, N)`` and ``a (N,)`` the network output ``W^T psi(x)`` is linear
    in the adapted outer weights. ``activation``: ``logistic`` (5.3), ``bipolar_sigmoid`` (5.4 as
    printed) or ``tanh``.
    """

    V: object
    a: object
    activation: str = "logistic"
    bias: bool = True

    def __post_init__(self):
        V = np.atleast_2d(np.asarray(self.V, float))
        a = np.asarray(self.a, float).reshape(-1)
        if a.shape[0] != V.shape[1]:
            raise DimensionError(describe("a", f"of length {V.shape[1]} (columns of V)", a.shape))
        if self.activation not in _ACT:
            raise ParameterError(describe("activation", f"one of {sorted(_ACT)}", self.activation))
        object.__setattr__(self, "_va", (V, a))

    @property
    def n_features(self) -> int:
        return self._va[0].shape[1] + int(self.bias)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        V, a = self._va
        s = _ACT[self.activation][0](np.atleast_2d(x) @ V + a)
        return np.concatenate([s, np.ones((s.shape[0], 1))], axis=1) if self.bias else s

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        V, a = self._va
        v = np.atleast_2d(x) @ V + a
        f, df = _ACT[self.activation]
        J = df(f(v), v)[:, :, None] * V.T[None]
        if self.bias:
            J = np.concatenate([J, np.zeros((J.shape[0], 1, V.shape[0]))], axis=1)
        return J


@dataclass(frozen=True, kw_only=True)
class ModulationFunction:
    """``mu(x) = clip((|x| - delta R)/((1 - delta) R), 0, 1)`` (Eq. (5.14)): 0 inside the
    approximation domain ``delta R``, 1 outside ``R``, linear between (the blend of the sliding-mode
    guard, Eq. (5.13); the same ramp as the smooth dead zone (6.4))."""

    R: float
    delta: float = 0.5

    def __post_init__(self):
        positive("R", self.R)
        if not 0 < self.delta < 1:
            raise ParameterError(describe("delta", "in (0, 1)", self.delta))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        n = np.linalg.norm(np.atleast_2d(x), axis=1)
        return np.clip((n - self.delta * self.R) / ((1 - self.delta) * self.R), 0.0, 1.0)
