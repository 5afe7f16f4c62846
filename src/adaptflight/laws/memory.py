"""Memory terms of the adaptive law: Q-modification (thesis Sec. 6.2.7) and concurrent learning
(Sec. 6.2.10), as options of :class:`~adaptflight.laws.AdaptiveLaw` (``memory=``).

Both fit the estimate to recorded data of the plant's *identification equation*, which the scheme
using the law supplies once per sampling period in ``ctx["ident"]``::

    B^+ (z' - g - h) = theta^T psi     z, g, h: (n_runs, n);  B^+: (m, n) or (n_runs, m, n)

``g`` is the part that varies smoothly with the state, ``h`` the part held over the period after
the sample (the zero-order-held input; optional). For direct MRAC with ``Lambda = I`` this is
``z = x``, ``g = A_n x``, ``h = B u`` (Eq. (6.56), the Chowdhary form of spec Sec. 6.11); each
scheme documents its own. Keeping ``h`` apart makes the sampled data exact to second order in the
period: the integrals take the trapezoid rule for ``g`` and ``psi`` and the rectangle rule for
the held ``h``; the centred difference is paired with the mean of the two held values around
the point (a first-order error in the period otherwise, 2-4 % of the data in the conformance
test). Regressor components that are held inputs (``u_a``, ``u_b`` of the augmented L1) are
named by the boolean mask ``ident["psi_held"]`` ``(N,)`` and treated the same way.

The Q-modification integrates the equation over a moving window (Eq. (6.39)-(6.42))::

    c = B^+ [ z(t) - z(t - T_w) - int g ],   q = int psi,   c = theta^T q
    theta' += -Gamma k q (theta_hat^T q - c)^T                      (6.43)-(6.45), sign of E20

concurrent learning records points ``(psi_j, Delta_j = B^+ (z'_j - g_j))`` in a history stack and
adds (Eq. (6.57)-(6.59), sign of E23)::

    theta' += -F_perp Gamma sum_j psi_j (theta_hat^T psi_j - Delta_j)^T
    F_perp = I - Gamma psi psi^T Gamma / (psi^T Gamma^T Gamma psi)      (I when psi = 0)

with the law's current ``Gamma`` (constant, matrix or time-varying). ``z'_j`` comes from a centred
difference or from a fixed-lag Kalman smoother (:class:`KalmanSmoother`, the "forward + backward
KF" the thesis suggests).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = [
    "CentredDifference",
    "ConcurrentLearning",
    "KalmanSmoother",
    "QModification",
    "min_singular_value",
]


def _project(v: np.ndarray, Bp: np.ndarray) -> np.ndarray:
    """``B^+ v`` per run; ``Bp`` is ``(m, n)`` or per run ``(n_runs, m, n)``."""
    return v @ Bp.T if Bp.ndim == 2 else np.einsum("rn,rmn->rm", v, Bp)


def _projected(ident: dict, psi: np.ndarray):
    """``(name, value)`` of one sample: ``B^+ z``, ``B^+ g``, ``B^+ h`` and ``psi``."""
    Bp = ident["Bp"]
    h = ident.get("h")
    z = _project(ident["z"], Bp)
    yield "z", z
    yield "g", _project(ident["g"], Bp)
    yield "h", np.zeros_like(z) if h is None else _project(h, Bp)
    yield "p", psi


def min_singular_value(X: np.ndarray) -> np.ndarray:
    """Smallest singular value of each stack ``X`` ``(..., p, N)`` (the rank condition that
    matters is rank = N, the regressor dimension, spec Sec. 6.11)."""
    return np.linalg.svd(X, compute_uv=False)[..., -1]


@dataclass(frozen=True, kw_only=True)
class QModification:
    """Q-modification memory term (Eq. (6.39)-(6.45), the k-term's sign of E20).

    Parameters
    ----------
    k : float
        Weight of the memory term (``k = 0`` leaves the law unchanged).
    window_samples : int
        ``T_w`` in sampling periods (>= 2); the integrals are trapezoidal over its ``W + 1``
        samples and the term is zero until the window is full.
    """

    k: float
    window_samples: int

    def __post_init__(self):
        positive("k", self.k, allow_zero=True)
        if not (isinstance(self.window_samples, int) and self.window_samples >= 2):
            raise ParameterError(describe("window_samples", "an integer >= 2", self.window_samples))

    def init(self, n_runs: int, N: int, m: int) -> dict:
        W = self.window_samples
        return {  # z, g and h are kept as B^+ z, B^+ g, B^+ h (m columns)
            "z": np.zeros((n_runs, W + 1, m)),
            "g": np.zeros((n_runs, W + 1, m)),
            "h": np.zeros((n_runs, W + 1, m)),
            "p": np.zeros((n_runs, W + 1, N)),
            "k": 0,
        }

    def observe(self, ms: dict, psi: np.ndarray, ident: dict) -> dict:
        slot = ms["k"] % (self.window_samples + 1)
        new = {"k": ms["k"] + 1}
        for name, val in _projected(ident, psi):
            b = ms[name].copy()
            b[:, slot] = val
            new[name] = b
        if ident.get("psi_held") is not None:
            new["held"] = np.asarray(ident["psi_held"], bool)
        return new

    def signals(self, ms: dict, theta: np.ndarray, ts: float):
        """``q`` ``(n_runs, N)``, ``c`` and the residual ``theta_hat^T q - c`` ``(n_runs, m)``;
        None until the window is full."""
        W, kk = self.window_samples, ms["k"]
        if kk < W + 1:
            return None
        i_new, i_old = (kk - 1) % (W + 1), kk % (W + 1)
        trap = np.full(W + 1, ts)
        trap[[i_new, i_old]] = ts / 2  # trapezoid over the W + 1 samples of the window
        rect = np.full(W + 1, ts)
        rect[i_new] = 0.0  # the held h of the newest sample acts after the window's end
        q = np.einsum("k,rkn->rn", trap, ms["p"])
        held = ms.get("held")
        if held is not None:
            q = np.where(held, np.einsum("k,rkn->rn", rect, ms["p"]), q)
        gi = np.einsum("k,rkn->rn", trap, ms["g"]) + np.einsum("k,rkn->rn", rect, ms["h"])
        c = ms["z"][:, i_new] - ms["z"][:, i_old] - gi
        resid = np.einsum("rn,rnm->rm", q, theta) - c
        return q, c, resid

    def term(self, theta, psi, ms, gain, ts):
        s = self.signals(ms, theta, ts)
        if s is None:
            return None, True
        q, _, resid = s
        return -self.k * q[:, :, None] * resid[:, None, :], True


@dataclass(frozen=True, kw_only=True)
class CentredDifference:
    """``z'_j = (z_{j+1} - z_{j-1}) / (2 ts)``: one sample of lag."""

    lag = 1

    def weights(self, ts: float) -> np.ndarray:
        return np.array([-1.0, 0.0, 1.0]) / (2 * ts)


@dataclass(frozen=True, kw_only=True)
class KalmanSmoother:
    """Fixed-lag Kalman smoother of the state derivative (the forward + backward KF the thesis
    suggests for the recorded points, Sec. 6.2.10).

    Each component of ``z`` is modelled as a triple integrator of white jerk (power spectral
    density ``jerk_psd``) measured with white noise of standard deviation ``noise_std``; a forward
    Kalman filter from a diffuse prior over the ``2 lag + 1`` samples around the point and the
    Rauch-Tung-Striebel backward pass give the derivative at the centre. The model is linear and
    time-invariant, so the smoothed derivative is a fixed linear combination of the window's
    samples: the weights are computed once (:meth:`weights`).

    Parameters
    ----------
    lag : int
        Samples on each side of the point (>= 1); the point is recorded ``lag`` periods late.
    jerk_psd : float
        Process noise PSD of the model's third derivative (units of z^2 / s^5).
    noise_std : float
        Measurement noise standard deviation (units of z).
    """

    lag: int = 5
    jerk_psd: float = 1e3
    noise_std: float = 1e-3

    def __post_init__(self):
        if not (isinstance(self.lag, int) and 1 <= self.lag <= 500):
            raise ParameterError(describe("lag", "an integer in [1, 500]", self.lag))
        positive("jerk_psd", self.jerk_psd)
        positive("noise_std", self.noise_std)

    def weights(self, ts: float) -> np.ndarray:
        """Weights ``w`` ``(2 lag + 1,)`` with ``z'_centre = sum_i w_i z_i`` (oldest first)."""
        return _smoother_weights(self.lag, self.jerk_psd, self.noise_std, float(ts))


@functools.lru_cache(maxsize=64)
def _smoother_weights(lag: int, jerk_psd: float, noise_std: float, ts: float) -> np.ndarray:
    n_w = 2 * lag + 1
    F = np.array([[1.0, ts, ts * ts / 2], [0.0, 1.0, ts], [0.0, 0.0, 1.0]])
    Qd = jerk_psd * np.array(
        [
            [ts**5 / 20, ts**4 / 8, ts**3 / 6],
            [ts**4 / 8, ts**3 / 3, ts**2 / 2],
            [ts**3 / 6, ts**2 / 2, ts],
        ]
    )  # exact discretisation of white jerk
    H = np.array([[1.0, 0.0, 0.0]])
    R = noise_std**2
    # the smoother is linear in the measurements: run it on the n_w unit impulses at once
    xf, Pf, xp, Pp = [], [], [], []
    x = np.zeros((3, n_w))
    P = np.eye(3) * 1e8 * max(1.0, R)  # diffuse prior
    Y = np.eye(n_w)
    for i in range(n_w):
        if i:
            x, P = F @ x, F @ P @ F.T + Qd
        xp.append(x)
        Pp.append(P)
        K = (P @ H.T) / (P[0, 0] + R)
        x = x + K @ (Y[i : i + 1] - H @ x)
        P = (np.eye(3) - K @ H) @ P
        xf.append(x)
        Pf.append(P)
    xs = xf[-1]
    for i in range(n_w - 2, lag - 1, -1):  # Rauch-Tung-Striebel pass back to the centre
        C = Pf[i] @ F.T @ np.linalg.inv(Pp[i + 1])
        xs = xf[i] + C @ (xs - xp[i + 1])
    return xs[1].copy()


@dataclass(frozen=True, kw_only=True)
class ConcurrentLearning:
    """Concurrent-learning history term (Eq. (6.57)-(6.59), the history sign of E23).

    Parameters
    ----------
    stack_size : int
        ``p``, the number of recorded points (> N for the rank condition).
    threshold : float
        Relative novelty ``|psi - psi_last|^2 / |psi|^2`` needed to record a point. A full stack
        keeps the set that maximises its minimum singular value (refs [8, 9, 11, 12] of the thesis).
    derivative : CentredDifference or KalmanSmoother
        Estimate of ``z'`` at the recorded points.
    """

    stack_size: int = 10
    threshold: float = 0.05
    derivative: object = CentredDifference()

    def __post_init__(self):
        if not (isinstance(self.stack_size, int) and self.stack_size >= 1):
            raise ParameterError(describe("stack_size", "an integer >= 1", self.stack_size))
        positive("threshold", self.threshold)
        if not isinstance(self.derivative, CentredDifference | KalmanSmoother):
            raise ParameterError(
                describe("derivative", "CentredDifference() or KalmanSmoother(...)",
                         self.derivative)
            )  # fmt: skip

    def init(self, n_runs: int, N: int, m: int) -> dict:
        p, w = self.stack_size, 2 * self.derivative.lag + 1
        return {  # the sample windows keep B^+ z, B^+ g, B^+ h (m columns)
            "X": np.zeros((n_runs, p, N)),
            "D": np.zeros((n_runs, p, m)),
            "count": np.zeros((n_runs, 1)),
            "z": np.zeros((n_runs, w, m)),
            "g": np.zeros((n_runs, w, m)),
            "h": np.zeros((n_runs, w, m)),
            "p": np.zeros((n_runs, w, N)),
            "seen": np.zeros((n_runs, 1)),
        }

    def observe(self, ms: dict, psi: np.ndarray, ident: dict) -> dict:
        """Shift the sample windows and record the centre point if it is new enough."""
        win = {
            name: np.concatenate([ms[name][:, 1:], val[:, None]], axis=1)
            for name, val in _projected(ident, psi)
        }
        L = self.derivative.lag
        zdot = np.einsum("k,rkn->rn", self.derivative.weights(ident["ts"]), win["z"])
        delta = zdot - win["g"][:, L] - 0.5 * (win["h"][:, L - 1] + win["h"][:, L])
        phi = win["p"][:, L]
        if ident.get("psi_held") is not None:
            phi = np.where(ident["psi_held"], 0.5 * (win["p"][:, L - 1] + phi), phi)
        X, D, count = self._update_stack(ms, phi, delta, ms["seen"][:, 0] + 1 >= 2 * L + 1)
        return {**win, "X": X, "D": D, "count": count, "seen": ms["seen"] + 1}

    def _update_stack(self, ms, phi, delta, valid):
        X, D, count = ms["X"], ms["D"], ms["count"][:, 0].astype(int)
        p = X.shape[1]
        n_runs = X.shape[0]
        last = X[np.arange(n_runs), np.maximum(count - 1, 0)]
        novel = (
            np.sum((phi - last) ** 2, axis=1)
            >= self.threshold * np.maximum(np.sum(phi * phi, axis=1), 1e-12)
        ) | (count == 0)
        novel &= valid
        X, D = X.copy(), D.copy()
        room = novel & (count < p)
        idx = np.flatnonzero(room)
        X[idx, count[idx]] = phi[idx]
        D[idx, count[idx]] = delta[idx]
        full = np.flatnonzero(novel & (count >= p))
        if full.size:
            # try the new point in every slot; keep the best minimum singular value
            cand = np.repeat(X[full][:, None], p, axis=1)
            ar = np.arange(p)
            cand[:, ar, ar] = phi[full][:, None, :]
            sv = min_singular_value(cand)  # (n_full, p)
            best = np.argmax(sv, axis=1)
            better = sv[np.arange(full.size), best] > min_singular_value(X[full])
            rows = full[better]
            X[rows, best[better]] = phi[rows]
            D[rows, best[better]] = delta[rows]
        count = np.minimum(count + room, p)
        return X, D, count[:, None].astype(float)

    def term(self, theta, psi, ms, gain, ts):
        """``-F_perp Gamma sum_j psi_j e~_j^T`` ``(n_runs, N, m)`` with the gain ``(n_runs, N, N)``;
        it enters ``theta'`` directly (not through ``Gamma`` and the projection)."""
        X, D = ms["X"], ms["D"]
        mask = (np.arange(X.shape[1])[None, :] < ms["count"])[:, :, None]
        err = (np.einsum("rpn,rnm->rpm", X, theta) - D) * mask  # e~_j
        Fp = -np.einsum("rij,rjm->rim", gain, np.einsum("rpn,rpm->rnm", X, err))
        Gpsi = np.einsum("rij,rj->ri", gain, psi)
        nrm = np.sum(Gpsi * Gpsi, axis=1)[:, None, None]
        outer = Gpsi[:, :, None] * Gpsi[:, None, :]
        Fperp = np.eye(psi.shape[1])[None] - np.where(nrm > 0, outer / np.where(nrm > 0, nrm, 1), 0)
        return np.einsum("rij,rjm->rim", Fperp, Fp), False


def memory_signals(law, law_state: dict) -> dict:
    """Logged signals of a law's memory term (empty without one).

    Concurrent learning: the stack's size, its minimum singular value, the RMS of the recorded
    ``Delta_j`` and of the residuals ``theta_hat^T psi_j - Delta_j`` over the recorded points.
    Q-modification: the residual ``theta_hat^T q - c`` and ``c`` (zero until the window is full).
    """
    mem = getattr(law, "memory", None)
    if mem is None:
        return {}
    ms = law_state["memory"]
    theta = law_state["theta"]
    if isinstance(mem, ConcurrentLearning):
        X, D, cnt = ms["X"], ms["D"], np.maximum(ms["count"], 1)
        mask = (np.arange(X.shape[1])[None, :] < ms["count"])[:, :, None]
        err = (np.einsum("rpn,rnm->rpm", X, theta) - D) * mask
        return {
            "stack_size": ms["count"],
            "stack_min_sv": min_singular_value(X)[:, None],
            "stack_rms": np.sqrt(np.sum(D * D * mask, axis=(1, 2)) / cnt[:, 0])[:, None],
            "stack_residual_rms": np.sqrt(np.sum(err * err, axis=(1, 2)) / cnt[:, 0])[:, None],
        }
    s = None if ms["ts"] is None else mem.signals(ms, theta, ms["ts"])
    if s is None:
        z = np.zeros((theta.shape[0], theta.shape[2]))
        return {"q_residual": z, "c": z}
    return {"q_residual": s[2], "c": s[1]}
