"""System norms: L1 (peak-to-peak), H2, H-infinity, and the L1 bound of thesis Sec. 17.4.

Conventions
-----------
``||G||_L1`` is thesis Definition 17.1.5: the maximum over outputs of the sum over inputs of the
L1 norms of the impulse responses, i.e. the induced L-infinity gain (Lemma 17.1.9). A feedthrough
``D`` contributes ``|D_ij|`` (its impulse ``D delta(t)``). The thesis's "L2 norm" (Def. 17.1.6) is
the *square* of the usual H2 norm; :func:`h2_norm_sq` gives it, :func:`h2_norm` the usual one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptflight._lazy import control
from adaptflight._lazy import scipy_linalg as sla
from adaptflight._lazy import scipy_signal as signal
from adaptflight._threads import with_limited_blas
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.lti._convert import as_ss, is_hurwitz, minimal_siso, spectral_abscissa
from adaptflight.lti._l1 import IllConditionedRealisation, impulse_l1

__all__ = [
    "L1Norm",
    "h2_norm",
    "h2_norm_sq",
    "hinf_norm",
    "l1_norm",
    "l1_norm_bound",
    "l1_norm_info",
]


@dataclass(frozen=True)
class L1Norm:
    """Result of :func:`l1_norm_info`.

    Attributes
    ----------
    value : float
        ``||G||_L1`` (``inf`` if not BIBO stable).
    error_bound : float
        Upper bound on ``|value - ||G||_L1|``, from the tail bound and round-off.
    entries : ndarray, shape (l, m)
        ``|D_ij| + ||g_ij||_L1`` for every channel.
    t_end : float
        Longest horizon integrated, s.
    n_sign_changes : int
        Sign changes of the impulse responses found (all channels).
    """

    value: float
    error_bound: float
    entries: np.ndarray
    t_end: float
    n_sign_changes: int


def _check_rtol(rtol: float) -> None:
    if not (isinstance(rtol, int | float) and 1e-12 <= rtol <= 0.1):
        raise ParameterError(describe("rtol", "a number in [1e-12, 0.1]", rtol))


@with_limited_blas
def l1_norm_info(sys: Any, *, rtol: float = 1e-6) -> L1Norm:
    """L1 norm of an LTI system with its accuracy (thesis Definition 17.1.5).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or (A, B, C, D)
        Continuous-time, proper system with ``l`` outputs and ``m`` inputs.
    rtol : float, optional
        Relative accuracy of every channel's impulse-response integral, in [1e-12, 0.1].

    Returns
    -------
    L1Norm
        Value, error bound and per-channel values.

    Notes
    -----
    ``||G||_L1 = max_i sum_j (|D_ij| + int_0^inf |C_i e^{At} B_j| dt)``. The integral is a sum of
    exact integrals between zeros of the impulse response, with the tail bounded by the
    Cauchy-Schwarz argument of thesis Eq. (17.25)-(17.26); see :mod:`adaptflight.lti._l1`.
    A channel whose minimal realisation has a pole with ``Re >= 0`` has an infinite norm.
    """
    _check_rtol(rtol)
    try:
        return _l1_info(as_ss(sys), rtol)
    except IllConditionedRealisation as exc:
        if not (isinstance(sys, control.TransferFunction) and sys.ninputs == sys.noutputs == 1):
            raise ParameterError(
                describe("sys", "a well-conditioned realisation (balance it first)", str(exc))
            ) from None
    # a high-order transfer function: its companion realisation is hopeless, a cascade of
    # second-order sections (same poles and zeros) is well conditioned
    return _l1_info(_sos_realisation(sys), rtol)


def _sos_realisation(sys) -> tuple:
    """Series of second-order sections of a SISO transfer function, as ``(A, B, C, D)``."""
    num = np.asarray(sys.num[0][0], float)
    den = np.asarray(sys.den[0][0], float)
    z, p, k = signal.tf2zpk(num, den)
    sos = signal.zpk2sos(z, p, k, analog=True)
    out = None
    for row in sos:
        sec = control.tf2ss(control.tf(np.trim_zeros(row[:3], "f"), np.trim_zeros(row[3:], "f")))
        out = sec if out is None else control.series(out, sec)
    return out.A, out.B, out.C, out.D


def _marginal_margin(A: np.ndarray) -> tuple[float, np.ndarray]:
    """How far left of the imaginary axis a computed pole must be to count as stable.

    The round-off of each eigenvalue is bounded by its condition number times the backward
    error of the (balanced) eigensolver, ``kappa_i * 100 eps ||A_bal||``; a pole closer to the
    axis than that is indistinguishable from a marginal one. Unlike a margin relative to the
    spectral radius, this does not misfire on widely separated poles (``s^2 + 1e5 s + 1``: poles
    -1e-5 and -1e5, both exact to ~1e-11) nor on companion forms with huge entries.
    Returns the margin and the eigenvalues it was computed from.
    """
    if A.shape[0] == 0:
        return 0.0, np.zeros(0)
    Ab, _ = sla.matrix_balance(A)
    w, vl, vr = sla.eig(Ab, left=True, right=True)
    with np.errstate(divide="ignore"):
        kappa = 1.0 / np.abs(np.sum(vl.conj() * vr, axis=0))
    # ||A||_2 <= sqrt(||A||_1 ||A||_inf): the bound instead of an SVD (a quarter of the time)
    aa = np.abs(Ab)
    n2 = np.sqrt(aa.sum(axis=0).max() * aa.sum(axis=1).max())
    tol = 100 * np.finfo(float).eps * max(n2, np.finfo(float).tiny)
    near = kappa * tol  # per eigenvalue; only the right-most matters
    i = int(np.argmax(w.real))
    return float(min(near[i], 1e-6 * max(1.0, float(np.abs(w).max())))), w


def _l1_info(abcd, rtol: float) -> L1Norm:
    A, B, C, D = abcd
    ell, m = D.shape
    entries = np.abs(D).astype(float)
    err = np.zeros_like(entries)
    t_end = 0.0
    zeros = 0
    # a pole within round-off of the imaginary axis (e.g. an integrator left by a cancellation)
    # counts as marginal: the impulse response is not integrable in practice
    margin, eig = _marginal_margin(A)  # eig: the eigenvalues of A (balanced, same spectrum)
    stable = bool(eig.size == 0 or eig.real.max() < -margin)
    for i in range(ell):
        for j in range(m):
            Ai, b, c = A, B[:, j], C[i]
            if not stable:
                # hidden unstable modes do not count
                Ai, b, c = minimal_siso(A, b, c)
                if Ai.shape[0] == 0 and abs(C[i] @ B[:, j]) > 0:
                    raise IllConditionedRealisation(
                        "the minimal realisation lost a channel with a nonzero Markov parameter"
                    )
                if Ai.shape[0] and spectral_abscissa(Ai) >= -margin:
                    entries[i, j] = math.inf
                    continue
            val, e, te, nz = impulse_l1(Ai, b, c, rtol, eig if stable else None)
            entries[i, j] += val
            err[i, j] = e
            t_end = max(t_end, te)
            zeros += nz
    if entries.size == 0:
        return L1Norm(0.0, 0.0, entries, 0.0, 0)
    rows = entries.sum(axis=1)
    k = int(np.argmax(rows))
    return L1Norm(float(rows[k]), float(err[k].sum()), entries, t_end, zeros)


def l1_norm(sys: Any, *, rtol: float = 1e-6) -> float:
    """L1 norm ``||G||_L1`` of thesis Definition 17.1.5; ``math.inf`` if not BIBO stable.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or (A, B, C, D)
        Continuous-time proper system.
    rtol : float, optional
        Relative accuracy, in [1e-12, 0.1].

    Returns
    -------
    float

    Examples
    --------
    >>> import control
    >>> round(l1_norm(control.tf([1], [1, 1])), 6)
    1.0
    """
    return l1_norm_info(sys, rtol=rtol).value


def _siso_strict(sys: Any, name: str = "sys"):
    A, B, C, D = as_ss(sys, name)
    if D.shape != (1, 1):
        raise DimensionError(describe(name, "SISO", D.shape))
    if D[0, 0] != 0.0:
        raise ParameterError(describe(name, "strictly proper (D = 0)", D[0, 0]))
    return A, B, C


def _h2_sq(A, B, C) -> float:
    W = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.trace(C @ W @ C.T))


def h2_norm_sq(sys: Any) -> float:
    """The thesis's ``||G||_L2`` of Definition 17.1.6, ``int_0^inf Tr[g^T g] dt`` (squared H2).

    Returns ``inf`` if ``sys`` is not strictly proper or not stable.
    """
    A, B, C, D = as_ss(sys)
    if np.any(D != 0) or not is_hurwitz(A):
        return math.inf
    return _h2_sq(A, B, C)


def h2_norm(sys: Any) -> float:
    """H2 norm ``sqrt(trace(C W C^T))`` with ``A W + W A^T + B B^T = 0`` (``inf`` if none)."""
    return math.sqrt(h2_norm_sq(sys))


def hinf_norm(sys: Any, *, rtol: float = 1e-9) -> float:
    """H-infinity norm ``sup_w sigma_max(G(jw))`` (thesis Definition 17.1.7).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or (A, B, C, D)
    rtol : float, optional
        Relative accuracy of the two-step (Bruinsma-Steinbuch) iteration.

    Returns
    -------
    float
        ``inf`` if ``A`` is not Hurwitz.
    """
    A, B, C, D = as_ss(sys)
    if A.shape[0] == 0:
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    if not is_hurwitz(A):
        return math.inf
    n = A.shape[0]
    eig = np.linalg.eigvals(A)

    def sigma(w):
        G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
        return float(np.linalg.norm(G, 2))

    # Lower bound from the DC value, the asymptote and the modal frequencies.
    cands = [0.0, *np.abs(eig.imag), *np.abs(eig)]
    lb = max(float(np.linalg.norm(D, 2)), *(sigma(w) for w in cands))
    wpeak = max(cands, key=sigma)
    for _ in range(60):
        gam = (1 + 2 * rtol) * lb
        R = D.T @ D - gam**2 * np.eye(D.shape[1])
        S = D @ D.T - gam**2 * np.eye(D.shape[0])
        Ri = np.linalg.inv(R)
        H = np.block(
            [
                [A - B @ Ri @ D.T @ C, -gam * B @ Ri @ B.T],
                [gam * C.T @ np.linalg.inv(S) @ C, -(A - B @ Ri @ D.T @ C).T],
            ]
        )
        ev = np.linalg.eigvals(H)
        tol = 1e-8 * max(1.0, np.max(np.abs(ev)))
        wi = np.sort(ev.imag[(np.abs(ev.real) < tol) & (ev.imag >= 0)])
        if wi.size < 2:
            return max(lb, sigma(wpeak))
        mids = 0.5 * (wi[:-1] + wi[1:])
        vals = [sigma(w) for w in mids]
        k = int(np.argmax(vals))
        if vals[k] <= lb * (1 + rtol):
            return lb
        lb, wpeak = vals[k], mids[k]
    return lb


def l1_norm_bound(sys: Any, a: float | None = None) -> float:
    """Upper bound on the L1 norm of a stable, strictly proper SISO system (thesis Sec. 17.4).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or (A, B, C, D)
        Strictly proper SISO system with spectral abscissa ``-alpha < 0``.
    a : float, optional
        Shift in ``(0, alpha)``. ``None`` minimises the bound over ``a``.

    Returns
    -------
    float
        ``sqrt(||H(s - a)||_H2^2 / (2 a))``; ``inf`` if the system is not stable.

    Notes
    -----
    Eq. (17.25)-(17.26) with the corrections of the spec: ``||e^{-at}||_L2^2 = 1/(2a)``, the shift
    moves the poles *right* (so ``a < alpha``), and the bound blows up at both ends of the interval,
    so ``a`` is optimised rather than taken "as large as possible". Eq. (17.27) is false as printed
    (an all-pass factor keeps ``|H(jw)|`` and changes ``||h||_L1``) and is not offered.
    """
    A, B, C = _siso_strict(sys)
    alpha = -spectral_abscissa(A)
    if not alpha > 0:
        return math.inf
    n = A.shape[0]

    def bound(x):
        return math.sqrt(_h2_sq(A + x * np.eye(n), B, C) / (2 * x))

    if a is not None:
        if not (isinstance(a, int | float) and 0 < a < alpha):
            raise ParameterError(describe("a", f"in (0, alpha) = (0, {alpha:.6g})", a))
        return bound(float(a))
    res = _minimize_scalar(
        bound,
        bounds=(1e-9 * alpha, alpha * (1 - 1e-9)),
        method="bounded",
        options={"xatol": 1e-10 * alpha},
    )
    return float(res.fun)


def _minimize_scalar(*args, **kwargs):
    from scipy.optimize import minimize_scalar  # imported on first use (start-up time)

    return minimize_scalar(*args, **kwargs)
