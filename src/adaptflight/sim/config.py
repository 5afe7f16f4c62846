"""Simulation configuration: integer rates, horizon, logging, divergence rule."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["CommandPath", "Measurement", "SimConfig"]


def _int_rate(name: str, v) -> int:
    if not (isinstance(v, int) and not isinstance(v, bool) and v > 0):
        raise ParameterError(describe(name, "a positive integer (Hz)", v))
    return v


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """Timing of a sampled-data simulation.

    Parameters
    ----------
    t_end : float
        Duration, s; must be a whole number of controller periods.
    controller_rate : int
        Controller rate, Hz (thesis: 100).
    plant_rate : int
        Plant integration rate, Hz; a multiple of ``controller_rate`` (default 2000). Linear plants
        are advanced exactly over each controller period whatever this rate; nonlinear plants take
        ``plant_rate / controller_rate`` RK4 steps per period.
    log_every : int
        Log every ``log_every``-th controller tick (decimation for large batches).
    log : tuple of str, optional
        Names of the signals to log (``None``: all; ``()``: none, only online metrics).
    divergence_limit : float
        A run whose plant state exceeds this magnitude is marked ``diverged`` and frozen.
    engine : {"auto", "numpy", "compiled"}
        ``auto`` (default): the compiled kernel of the loop's family where it covers the loop
        (:mod:`adaptflight.sim.fused`; numba installed), else the generic path with its
        covered per-axis augmentations and autopilot stacks compiled
        (:mod:`adaptflight.sim.compiled_parts`);
        ``numpy``: the generic path, every component on numpy; ``compiled``: the kernel,
        refused (naming the reason) for a loop it does not cover.
    """

    t_end: float
    controller_rate: int = 100
    plant_rate: int = 2000
    log_every: int = 1
    log: tuple[str, ...] | None = None
    divergence_limit: float = 1e6
    engine: str = "auto"

    def __post_init__(self):
        if self.engine not in ("numpy", "compiled", "auto"):
            raise ParameterError(
                describe("engine", "one of 'numpy', 'compiled', 'auto'", self.engine)
            )
        _int_rate("controller_rate", self.controller_rate)
        _int_rate("plant_rate", self.plant_rate)
        if self.plant_rate % self.controller_rate:
            raise ParameterError(
                describe(
                    "plant_rate",
                    f"a multiple of controller_rate = {self.controller_rate} Hz",
                    self.plant_rate,
                )
            )
        if not (
            isinstance(self.t_end, int | float) and math.isfinite(self.t_end) and self.t_end > 0
        ):
            raise ParameterError(describe("t_end", "a finite number > 0 (s)", self.t_end))
        k = self.t_end * self.controller_rate
        if abs(k - round(k)) > 1e-9 * max(1.0, k):
            raise ParameterError(
                describe(
                    "t_end",
                    f"a whole number of controller periods (1/{self.controller_rate} s)",
                    self.t_end,
                )
            )
        if not (isinstance(self.log_every, int) and self.log_every >= 1):
            raise ParameterError(describe("log_every", "an integer >= 1", self.log_every))
        if not (self.divergence_limit > 0):
            raise ParameterError(describe("divergence_limit", "> 0", self.divergence_limit))

    @property
    def ts(self) -> float:
        """Controller period, s."""
        return 1.0 / self.controller_rate

    @property
    def n_ticks(self) -> int:
        """Number of controller ticks."""
        return int(round(self.t_end * self.controller_rate))

    @property
    def substeps(self) -> int:
        """Plant steps per controller period."""
        return self.plant_rate // self.controller_rate


@dataclass(frozen=True, kw_only=True)
class CommandPath:
    """Controller output -> saturation -> ``delay_samples`` computation delay -> plant input.

    ``delay_samples`` is the thesis's ``n`` (nominal 1, range [1, 2], Sec. 12.1.2). A delay-margin
    search adds its delay here (``extra_delay_samples``, a scalar or one value per run), never
    inside a controller.
    """

    saturation: float | None = None
    delay_samples: int = 1
    extra_delay_samples: object = 0

    def __post_init__(self):
        if not (isinstance(self.delay_samples, int) and self.delay_samples >= 0):
            raise ParameterError(describe("delay_samples", "an integer >= 0", self.delay_samples))
        extra = np.asarray(self.extra_delay_samples)
        if not (np.issubdtype(extra.dtype, np.integer) and extra.ndim <= 1 and np.all(extra >= 0)):
            raise ParameterError(
                describe(
                    "extra_delay_samples",
                    "an integer >= 0 or one per run (n_runs,)",
                    self.extra_delay_samples,
                )
            )
        if self.saturation is not None and not self.saturation > 0:
            raise ParameterError(describe("saturation", "None or > 0", self.saturation))


@dataclass(frozen=True, kw_only=True)
class Measurement:
    """Measurement path: ``delay_samples`` of delay and white noise of std ``noise_std`` per output.

    ``noise_std`` is a scalar or one value per plant output (units of the outputs). Noise is drawn
    from one stream per run (spawned from the simulation's seed), so run ``i`` of a batch equals a
    single run with stream ``i``.
    """

    delay_samples: int = 0
    noise_std: float | tuple[float, ...] = 0.0

    def __post_init__(self):
        if not (isinstance(self.delay_samples, int) and self.delay_samples >= 0):
            raise ParameterError(describe("delay_samples", "an integer >= 0", self.delay_samples))
        std = self.noise_std if isinstance(self.noise_std, tuple) else (self.noise_std,)
        if not all(isinstance(s, int | float) and math.isfinite(s) and s >= 0 for s in std):
            raise ParameterError(describe("noise_std", "finite and >= 0", self.noise_std))
