"""Gain, phase and delay margins of loop transfer functions, with pure delays handled exactly.

One vectorised implementation serves one loop (:func:`loop_margins`) and many loops at once
(:func:`loop_margins_batch`, e.g. a Monte Carlo over uncertain parameters).

Method: the loop frequency response ``L(jw) e^{-jwT}`` is sampled on a grid that resolves every
pole/zero corner (log spacing) and the delay's phase (linear spacing with ``dw T <= pi/8``);
crossings are bracketed on the grid and refined by bisection in ``log w`` to ~1e-12 relative.
Conventions follow python-control's ``stability_margins``: ``PM = mod(angle(L), 360) - 180`` at
the gain crossover with the smallest ``|PM|``; ``GM = 1/|L|`` at the phase crossover with the
smallest ``|log GM|``. The delay margin (thesis Eq. (12.60)) is ``min_i PM_i / w_gc,i`` over *all*
gain crossovers, so it is a true bound when there are several.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.lti._convert import as_tf_siso

__all__ = [
    "OpenLoopUnstableWarning",
    "Margins",
    "MarginsBatch",
    "loop_margins",
    "loop_margins_batch",
]

_PER_DECADE = 200
_MAX_LINEAR = 200_000
_BATCH_CHUNK = 500
_GAIN_FLOOR = 1e-4  # phase crossovers where |L| < 1e-4 (GM > 80 dB) are not searched


@dataclass(frozen=True)
class Margins:
    """Stability margins of one loop.

    Attributes
    ----------
    gain_margin : float
        ``1/|L(j w_pc)|`` (absolute, not dB); ``inf`` if there is no phase crossover.
    phase_margin_deg : float
        Phase margin, degrees; ``inf`` if there is no gain crossover.
    w_gc : float
        Gain-crossover frequency of the reported phase margin, rad/s (``nan`` if none).
    w_pc : float
        Phase-crossover frequency of the reported gain margin, rad/s (``nan`` if none).
    delay_margin : float
        Extra pure delay that makes the loop marginally stable, s: ``min_i PM_i / w_gc,i``;
        negative if a crossover already has a negative phase margin; ``inf`` if no crossover.
    gain_crossovers, phase_margins_deg, phase_crossovers, gain_margins : tuple of float
        Every crossover found, ascending in frequency.
    """

    gain_margin: float
    phase_margin_deg: float
    w_gc: float
    w_pc: float
    delay_margin: float
    gain_crossovers: tuple[float, ...] = ()
    phase_margins_deg: tuple[float, ...] = ()
    phase_crossovers: tuple[float, ...] = ()
    gain_margins: tuple[float, ...] = ()

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB."""
        return 20 * math.log10(self.gain_margin) if self.gain_margin > 0 else -math.inf


@dataclass(frozen=True)
class MarginsBatch:
    """Margins of ``n`` loops, each field an array of shape ``(n,)`` (see :class:`Margins`)."""

    gain_margin: np.ndarray
    phase_margin_deg: np.ndarray
    w_gc: np.ndarray
    w_pc: np.ndarray
    delay_margin: np.ndarray

    def __len__(self) -> int:
        return self.gain_margin.shape[0]

    def __getitem__(self, i: int) -> Margins:
        return Margins(
            *(
                float(getattr(self, f)[i])
                for f in ("gain_margin", "phase_margin_deg", "w_gc", "w_pc", "delay_margin")
            )
        )


# --------------------------------------------------------------------------- evaluators


class _PolyLoops:
    """``n`` rational loops ``num_k(s)/den_k(s)`` with delays ``T_k``."""

    def __init__(self, num: np.ndarray, den: np.ndarray, delay: np.ndarray):
        self.num, self.den, self.delay = num, den, delay

    def __call__(self, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        s = 1j * w
        n = np.zeros(w.shape, complex)
        for k in range(self.num.shape[1]):
            n = n * s + self.num[idx, k]
        d = np.zeros(w.shape, complex)
        for k in range(self.den.shape[1]):
            d = d * s + self.den[idx, k]
        with np.errstate(divide="ignore", invalid="ignore"):
            return n / d * np.exp(-s * self.delay[idx])

    def corners(self) -> tuple[float, float]:
        """Smallest and largest nonzero |root| over all loops, and the asymptotic crossing."""
        mags = []
        for P in (self.num, self.den):
            for row in P:
                r = np.roots(np.trim_zeros(row, "f")) if np.count_nonzero(row) > 1 else []
                mags.extend(np.abs(r))
        mags = np.array([m for m in mags if m > 1e-12]) if mags else np.array([])
        lo = float(mags.min()) if mags.size else 1.0
        hi = float(mags.max()) if mags.size else 1.0
        # Where |L| ~ 1 on the high- and low-frequency asymptotes c w^e.
        for nrow, drow in zip(self.num, self.den, strict=True):
            nn, dd = np.trim_zeros(nrow, "f"), np.trim_zeros(drow, "f")
            if nn.size == 0:
                continue
            rel = (dd.size - 1) - (nn.size - 1)
            if rel > 0:
                hi = max(hi, abs(nn[0] / dd[0]) ** (1.0 / rel))
            nb, db = np.trim_zeros(nn, "b"), np.trim_zeros(dd, "b")
            e = (nn.size - nb.size) - (dd.size - db.size)  # zeros at 0 minus poles at 0
            if e != 0:
                wc = abs(nb[-1] / db[-1]) ** (-1.0 / e)
                lo, hi = min(lo, wc), max(hi, wc)
        return lo, hi


class _FnLoops:
    """``n`` loops given by one vectorised callable ``f(idx, s)`` (``idx``: loop index array)."""

    def __init__(self, f: Callable, delay: np.ndarray, omega_range: tuple[float, float]):
        self.f, self.delay, self.range = f, delay, omega_range

    def __call__(self, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.asarray(self.f(idx, 1j * w), complex) * np.exp(-1j * w * self.delay[idx])

    def corners(self) -> tuple[float, float]:
        return self.range[0] * 100, self.range[1] / 100


class _CallableLoop:
    def __init__(self, f: Callable, delay: float, omega_range: tuple[float, float]):
        self.f, self.delay, self.range = f, np.array([delay]), omega_range

    def __call__(self, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.asarray(self.f(1j * w), complex) * np.exp(-1j * w * self.delay[idx])

    def corners(self) -> tuple[float, float]:
        return self.range[0] * 100, self.range[1] / 100


# --------------------------------------------------------------------------- core


def _grid(loops, n_loops: int, w_range: tuple[float, float] | None) -> np.ndarray:
    if w_range is None:
        lo, hi = loops.corners()
        w_lo, w_hi = lo / 100, hi * 100
    else:
        w_lo, w_hi = w_range
    T = float(np.max(loops.delay))
    if T > 0:
        # A delay adds phase crossovers up to where the loop gain falls below the floor;
        # beyond w_top none is relevant. Probe coarsely, far past the corners.
        top = w_hi if w_range is not None else w_hi * 1e6
        probe = np.logspace(math.log10(w_lo), math.log10(top), 20 * int(math.log10(top / w_lo)) + 2)
        idx = np.repeat(np.arange(n_loops)[:, None], probe.size, 1)
        mag = np.abs(loops(idx, np.broadcast_to(probe, (n_loops, probe.size))))
        above = np.nonzero(np.any(mag >= _GAIN_FLOOR, axis=0))[0]
        w_top = min(top, float(probe[above[-1]]) * 1.5) if above.size else w_lo
        w_hi = max(w_hi, w_top)
    decades = math.log10(w_hi / w_lo)
    w = np.logspace(math.log10(w_lo), math.log10(w_hi), int(decades * _PER_DECADE) + 2)
    if T > 0:
        n_lin = min(_MAX_LINEAR, int(math.ceil(w_top * T / (np.pi / 8))) + 2)
        w = np.union1d(w, np.linspace(w_lo, w_top, n_lin))
    return w


def _bisect(fun, idx, a, b, iters=50):
    """Vectorised bisection in log w of a sign change of real ``fun(idx, w)`` on [a, b]."""
    la, lb = np.log(a), np.log(b)
    fa = fun(idx, a)
    for _ in range(iters):
        lm = 0.5 * (la + lb)
        fm = fun(idx, np.exp(lm))
        left = np.signbit(fm) == np.signbit(fa)
        la = np.where(left, lm, la)
        fa = np.where(left, fm, fa)
        lb = np.where(left, lb, lm)
    return np.exp(0.5 * (la + lb))


def _crossings(loops, n_loops: int, w: np.ndarray):
    W = np.broadcast_to(w, (n_loops, w.size))
    idx = np.repeat(np.arange(n_loops)[:, None], w.size, 1)
    Lw = loops(idx, W)
    with np.errstate(divide="ignore"):
        logmag = np.log(np.abs(Lw))

    def f_gain(i, x):
        with np.errstate(divide="ignore"):
            return np.log(np.abs(loops(i, x)))

    def f_phase(i, x):
        return loops(i, x).imag

    # Gain crossovers: sign changes of log|L|.
    gi, gk = np.nonzero(
        np.diff(np.signbit(logmag), axis=1)
        & np.isfinite(logmag[:, 1:])
        & np.isfinite(logmag[:, :-1])
    )
    wg = _bisect(f_gain, gi, w[gk], w[gk + 1]) if gi.size else np.zeros(0)
    # Phase crossovers: L crosses the negative real axis (Im changes sign with Re < 0).
    im, re = Lw.imag, Lw.real
    cross = np.diff(np.signbit(im), axis=1) & ((re[:, 1:] < 0) | (re[:, :-1] < 0))
    cross &= (np.abs(Lw[:, 1:]) >= _GAIN_FLOOR) | (np.abs(Lw[:, :-1]) >= _GAIN_FLOOR)
    pi_, pk = np.nonzero(cross)
    wp = _bisect(f_phase, pi_, w[pk], w[pk + 1]) if pi_.size else np.zeros(0)
    if wp.size:
        keep = loops(pi_, wp).real < 0
        pi_, wp = pi_[keep], wp[keep]
    return gi, wg, pi_, wp


def _assemble(loops, n_loops, gi, wg, pi_, wp):
    gm = np.full(n_loops, np.inf)
    pm = np.full(n_loops, np.inf)
    wgc = np.full(n_loops, np.nan)
    wpc = np.full(n_loops, np.nan)
    dm = np.full(n_loops, np.inf)
    detail = [([], [], [], []) for _ in range(n_loops)]
    if wg.size:
        pm_all = np.remainder(np.angle(loops(gi, wg), deg=True), 360.0) - 180.0
        for i, w_, p in zip(gi, wg, pm_all, strict=True):
            detail[i][0].append(float(w_))
            detail[i][1].append(float(p))
            if abs(p) < abs(pm[i]):
                pm[i], wgc[i] = p, w_
            dm[i] = min(dm[i], np.deg2rad(p) / w_)
    if wp.size:
        gm_all = 1.0 / np.abs(loops(pi_, wp))
        for i, w_, g in zip(pi_, wp, gm_all, strict=True):
            detail[i][2].append(float(w_))
            detail[i][3].append(float(g))
            if abs(np.log(g)) < abs(np.log(gm[i])):
                gm[i], wpc[i] = g, w_
    return (gm, pm, wgc, wpc, dm), detail


def _check_delay(delay, n: int) -> np.ndarray:
    d = np.asarray(delay, dtype=float)
    if d.ndim == 0:
        d = np.full(n, float(d))
    if d.shape != (n,):
        raise DimensionError(describe("delay", f"a scalar or of shape ({n},)", d.shape))
    if not np.all(np.isfinite(d) & (d >= 0)):
        raise ParameterError(describe("delay", "finite and >= 0 (seconds)", delay))
    return d


def loop_margins(
    L: Any, *, delay: float = 0.0, omega_range: tuple[float, float] | None = None
) -> Margins:
    """Gain, phase and delay margins of a SISO loop ``L(s) e^{-s delay}``.

    Parameters
    ----------
    L : control.TransferFunction, control.StateSpace, (A, B, C, D) or callable
        Loop transfer function (SISO, continuous, proper). A callable ``L(s)`` taking an array of
        complex ``s = jw`` is evaluated directly, which keeps delays *inside* the loop exact
        (e.g. an outer loop around a delayed inner loop); then ``omega_range`` is required.
    delay : float, optional
        Pure delay in the loop, s, handled exactly (``e^{-jw delay}``), never by Pade.
    omega_range : (float, float), optional
        Frequency range searched, rad/s. Default: two decades beyond the corners of ``L``.

    Returns
    -------
    Margins

    Notes
    -----
    Thesis Eq. (12.58)-(12.62): ``phi_m = pi - |angle L(j w_gc)|``, ``g_m = 1/|L(j w_pc)|``,
    ``tau_m = phi_m / w_gc``. The margins are meaningful only if the closed loop is stable.
    """
    if callable(L) and not hasattr(L, "dt"):
        if omega_range is None:
            raise ParameterError(describe("omega_range", "given when L is a callable", None))
        loops = _CallableLoop(L, float(_check_delay(delay, 1)[0]), _check_range(omega_range))
    else:
        num, den = as_tf_siso(L, "L")
        _warn_if_open_loop_unstable(den)
        loops = _PolyLoops(num[None, :], den[None, :], _check_delay(delay, 1))
    w_range = _check_range(omega_range) if omega_range is not None else None
    grid = _grid(loops, 1, w_range)
    (gm, pm, wgc, wpc, dm), detail = _assemble(loops, 1, *_crossings(loops, 1, grid))
    g, p, pc, gms = detail[0]
    return Margins(
        float(gm[0]),
        float(pm[0]),
        float(wgc[0]),
        float(wpc[0]),
        float(dm[0]),
        tuple(g),
        tuple(p),
        tuple(pc),
        tuple(gms),
    )


class OpenLoopUnstableWarning(UserWarning):
    """The loop has open-loop poles in the right half plane: its classical margins do not
    imply closed-loop stability (Nyquist needs encirclements, not crossings)."""


def _warn_if_open_loop_unstable(den: np.ndarray) -> None:
    d = np.trim_zeros(np.asarray(den, float), "f")
    if d.size <= 1:
        return
    poles = np.roots(d)
    tol = 1e-9 * max(1.0, float(np.abs(poles).max()))
    n_rhp = int(np.sum(poles.real > tol))
    if n_rhp:
        warnings.warn(
            OpenLoopUnstableWarning(
                f"L has {n_rhp} open-loop pole(s) in the right half plane: the gain, phase and "
                "delay margins do not imply closed-loop stability; check the closed loop's "
                "poles (or the Nyquist encirclements) too"
            ),
            stacklevel=3,
        )


def _check_range(r) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in r)
    except (TypeError, ValueError):
        raise ParameterError(describe("omega_range", "a pair (w_min, w_max)", r)) from None
    if not (0 < lo < hi < math.inf):
        raise ParameterError(describe("omega_range", "0 < w_min < w_max < inf (rad/s)", r))
    return lo, hi


def loop_margins_batch(
    loops: Sequence[Any] | tuple[np.ndarray, np.ndarray] | Callable,
    *,
    delay: float | np.ndarray = 0.0,
    omega_range: tuple[float, float] | None = None,
    n_loops: int | None = None,
) -> MarginsBatch:
    """Margins of many SISO loops at once (vectorised over the loops).

    Parameters
    ----------
    loops : sequence of LTI systems, or (num, den) arrays
        Either python-control systems, or coefficient arrays ``num`` of shape ``(n, p)`` and
        ``den`` of shape ``(n, q)``, highest power first (zero-padded on the left).
    delay : float or ndarray, shape (n,)
        Pure loop delay of each loop, s.
    omega_range : (float, float), optional
        Frequency range searched, rad/s; default from the corners of all loops.

    n_loops : int, optional
        With a callable ``loops(idx, s)`` (vectorised over loop indices ``idx`` and complex
        ``s``, e.g. outer loops around delayed inner loops): the number of loops; then
        ``omega_range`` is required.

    Returns
    -------
    MarginsBatch
        Arrays of shape ``(n,)``; ``batch[i]`` gives loop ``i`` as :class:`Margins`.
    """
    if callable(loops):
        if not (isinstance(n_loops, int) and n_loops >= 1):
            raise ParameterError(describe("n_loops", "an integer >= 1 with a callable", n_loops))
        if omega_range is None:
            raise ParameterError(describe("omega_range", "given when loops is a callable", None))
        ev = _FnLoops(loops, _check_delay(delay, n_loops), _check_range(omega_range))
        grid = _grid(ev, n_loops, ev.range)
        fields, _ = _assemble(ev, n_loops, *_crossings(ev, n_loops, grid))
        return MarginsBatch(*fields)
    if (
        isinstance(loops, tuple)
        and len(loops) == 2
        and all(isinstance(x, np.ndarray) for x in loops)
    ):
        num, den = (np.atleast_2d(np.asarray(x, float)) for x in loops)
        if num.shape[0] != den.shape[0]:
            raise DimensionError(
                describe(
                    "loops", "num and den with the same number of rows", (num.shape, den.shape)
                )
            )
        for name, P in (("num", num), ("den", den)):
            if not np.all(np.isfinite(P)):
                raise ParameterError(describe(f"loops {name}", "finite", "NaN or inf entries"))
        deg_d = den.shape[1] - 1 - np.argmax(den != 0, axis=1)
        deg_n = num.shape[1] - 1 - np.argmax(num != 0, axis=1)
        if np.any(~np.any(den != 0, axis=1)):
            raise ParameterError(describe("loops den", "nonzero in every row", "a zero row"))
        bad = np.flatnonzero(np.any(num != 0, axis=1) & (deg_n > deg_d))
        if bad.size:
            raise ParameterError(
                describe(
                    "loops", "proper (deg num <= deg den)", f"improper loop at index {int(bad[0])}"
                )
            )
    else:
        pairs = [as_tf_siso(L, f"loops[{k}]") for k, L in enumerate(loops)]
        p = max(len(a) for a, _ in pairs)
        q = max(len(b) for _, b in pairs)
        num = np.array([np.pad(a, (p - len(a), 0)) for a, _ in pairs])
        den = np.array([np.pad(b, (q - len(b), 0)) for _, b in pairs])
    n = num.shape[0]
    d = _check_delay(delay, n)
    w_range = _check_range(omega_range) if omega_range is not None else None
    parts = []
    # Chunks bound the memory of the (loops x frequencies) response matrix.
    for s in range(0, n, _BATCH_CHUNK):
        sl = slice(s, min(n, s + _BATCH_CHUNK))
        ev = _PolyLoops(num[sl], den[sl], d[sl])
        k = ev.num.shape[0]
        fields, _ = _assemble(ev, k, *_crossings(ev, k, _grid(ev, k, w_range)))
        parts.append(fields)
    return MarginsBatch(*(np.concatenate([p[f] for p in parts]) for f in range(5)))
