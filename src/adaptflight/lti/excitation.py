"""Persistency of excitation of a regressor (thesis Sec. 17.3)."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = ["excitation", "excitation_profile"]


def _validate(signal, dt, window):
    psi = np.asarray(signal, dtype=float)
    if psi.ndim < 2:
        raise DimensionError(describe("signal", "of shape (..., n_steps, N)", psi.shape))
    if not np.all(np.isfinite(psi)):
        raise ParameterError(describe("signal", "finite (no NaN or inf samples)", "NaN/inf"))
    if not (isinstance(dt, int | float) and dt > 0 and np.isfinite(dt)):
        raise ParameterError(describe("dt", "a finite number > 0 (s)", dt))
    n_win = int(round(window / dt)) if isinstance(window, int | float) else -1
    if not (np.isfinite(window) and window > 0 and 1 <= n_win < psi.shape[-2]):
        raise ParameterError(
            describe(
                "window",
                f"in (0, {(psi.shape[-2] - 1) * dt:g}] s and at least one sample dt",
                window,
            )
        )
    return psi, n_win


def excitation_profile(signal, dt: float, window: float) -> np.ndarray:
    """Smallest eigenvalue of the windowed Gram matrix for every window start.

    Parameters
    ----------
    signal : array_like, shape (..., n_steps, N)
        Regressor ``psi`` sampled every ``dt`` (batch first, then time, then channel).
    dt : float
        Sample time, s.
    window : float
        Window length ``T``, s (rounded to a whole number of samples).

    Returns
    -------
    ndarray, shape (..., n_steps - n_win)
        ``lambda_min( int_t^{t+T} psi psi^T dtau )`` (trapezoidal rule), in signal units^2 * s.

    Notes
    -----
    Thesis Definition 17.3.2/17.3.3 (Tao) with the spec's correction: the integrand is the outer
    product ``psi psi^T`` (the thesis prints ``psi^T psi``), and ``T, gamma`` are fixed for all
    ``t``.
    """
    psi, n_win = _validate(signal, dt, window)
    outer = psi[..., :, None] * psi[..., None, :]
    # cumulative trapezoid: C[k] = int_0^{t_k}
    inc = 0.5 * dt * (outer[..., 1:, :, :] + outer[..., :-1, :, :])
    C = np.concatenate([np.zeros_like(outer[..., :1, :, :]), np.cumsum(inc, axis=-3)], axis=-3)
    G = C[..., n_win:, :, :] - C[..., :-n_win, :, :]
    return np.linalg.eigvalsh(0.5 * (G + np.swapaxes(G, -1, -2)))[..., 0]


def excitation(signal, dt: float, window: float) -> float | np.ndarray:
    """Persistency-of-excitation level ``gamma``: minimum over windows of the profile.

    Returns a float for a single signal ``(n_steps, N)`` and an array of shape ``(...)`` for a batch
    ``(..., n_steps, N)``. A level near 0 means the regressor is not exciting over windows of
    length ``window``.
    """
    prof = excitation_profile(signal, dt, window).min(axis=-1)
    return float(prof) if np.ndim(prof) == 0 else prof
