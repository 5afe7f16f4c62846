"""Delays and the zero-order hold: exact frequency responses and rational approximations."""

from __future__ import annotations

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import ParameterError, describe

__all__ = ["delay_response", "pade", "zoh_lag", "zoh_response"]


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    ok = isinstance(value, int | float | np.floating) and np.isfinite(value)
    ok = ok and (value >= 0 if allow_zero else value > 0)
    if not ok:
        rule = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise ParameterError(describe(name, rule, value))
    return float(value)


def pade(T: float, n: int = 3) -> control.TransferFunction:
    """Order-``n`` Pade approximant of ``e^{-sT}`` as a transfer function.

    Parameters
    ----------
    T : float
        Delay, s (>= 0).
    n : int
        Order, 1 to 10 (the thesis uses 3, Sec. 12.3).
    """
    T = _positive("T", T, allow_zero=True)
    if not (isinstance(n, int) and 1 <= n <= 10):
        raise ParameterError(describe("n", "an integer in [1, 10]", n))
    num, den = control.pade(T, n)
    return control.tf(num, den)


def delay_response(T: float, w) -> np.ndarray:
    """Exact frequency response ``e^{-j w T}`` of a pure delay, shape of ``w``."""
    T = _positive("T", T, allow_zero=True)
    return np.exp(-1j * np.asarray(w, dtype=float) * T)


def zoh_response(ts: float, w) -> np.ndarray:
    """Exact frequency response of the zero-order hold, ``(1 - e^{-j w ts}) / (j w ts)``.

    Thesis Eq. (12.64) prints ``e^{+s t_s}``; the sign is a typo (spec part 4, erratum 2).
    """
    ts = _positive("ts", ts)
    x = np.asarray(w, dtype=float) * ts
    # (1 - e^{-jx})/(jx) = e^{-jx/2} sinc(x/2); np.sinc(y) = sin(pi y)/(pi y)
    return np.exp(-0.5j * x) * np.sinc(x / (2 * np.pi))


def zoh_lag(ts: float) -> control.TransferFunction:
    """First-order rational ZOH model ``1 / (ts/2 s + 1)`` (thesis Eq. (13.45): 200/(s+200))."""
    ts = _positive("ts", ts)
    return control.tf([1.0], [ts / 2, 1.0])
