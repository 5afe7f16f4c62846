"""Wind: constant, steps, 1-cosine gusts and Dryden turbulence, earth frame (NED), m/s.

Every model has ``init(n_runs, ts) -> state`` and ``step(state, t) -> (state, wind)`` with
``wind`` of shape ``(n_runs, 3)`` held over one period, so a plant can carry it as explicit
state. Magnitudes may be one per run (``(n_runs,)``): a batch can sweep an intensity.
``heading_deg`` is the direction the air moves toward, from North, clockwise.

Dryden turbulence (MIL-F-8785C, low altitude; the forms of MIL-HDBK-1797), with ``h`` the
altitude in ft (at least 10 ft) and ``W20`` the wind speed at 20 ft::

    L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2         (ft)
    sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
    H_u(s) = sigma_u sqrt(2 L_u/(pi V)) / (1 + (L_u/V) s)
    H_v(s) = sigma_v sqrt(L_v/(pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2   (w alike)

driven by unit white noise (one-sided PSD 1, intensity ``pi``), so that the one-sided PSD of
``u`` is ``Phi_u(w) = sigma_u^2 (2 L_u/(pi V)) / (1 + (L_u w/V)^2)``. ``V`` is the speed that
carries the frozen field past the vehicle: a hovering multirotor sees it at the mean wind speed
(Taylor's hypothesis), so ``mean_speed`` must be > 0. Each filter is discretised exactly
(Van Loan), the noise drawn from one stream per run: run ``i`` uses child ``i`` of
``SeedSequence(seed)``, in blocks of 512 periods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight._random import run_streams
from adaptflight.errors import ParameterError, describe

__all__ = [
    "ConstantWind",
    "DrydenTurbulence",
    "OneMinusCosineGust",
    "WindStep",
    "WindSum",
    "dryden_psd",
    "dryden_scales",
]

_FT = 0.3048
_BLOCK = 512


def _magnitude(name, v):
    a = np.asarray(v, float)
    if a.ndim > 1 or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ParameterError(describe(name, "finite and >= 0 (m/s), scalar or one per run", v))
    return a


def _direction(heading_deg: float, vertical: float = 0.0) -> np.ndarray:
    h = math.radians(heading_deg)
    return np.array([math.cos(h), math.sin(h), vertical])


def _per_run(a: np.ndarray, n_runs: int, name: str) -> np.ndarray:
    if a.ndim == 1 and a.size != n_runs:
        raise ParameterError(describe(name, f"a scalar or one value per run ({n_runs})", a.size))
    return np.broadcast_to(a, (n_runs,)).astype(float)


@dataclass(frozen=True, kw_only=True)
class ConstantWind:
    """``speed`` (m/s) toward ``heading_deg``, always."""

    speed: object = 0.0
    heading_deg: float = 0.0

    def __post_init__(self):
        _magnitude("speed", self.speed)

    def init(self, n_runs: int, ts: float) -> dict:
        s = _per_run(_magnitude("speed", self.speed), n_runs, "speed")
        return {"w": s[:, None] * _direction(self.heading_deg)}

    def step(self, state, t):
        return state, state["w"]


@dataclass(frozen=True, kw_only=True)
class WindStep:
    """From ``time`` (s) on, ``speed`` (m/s) toward ``heading_deg``."""

    time: float
    speed: object
    heading_deg: float = 0.0

    def __post_init__(self):
        _magnitude("speed", self.speed)
        if not (isinstance(self.time, int | float) and self.time >= 0):
            raise ParameterError(describe("time", ">= 0 s", self.time))

    def init(self, n_runs: int, ts: float) -> dict:
        s = _per_run(_magnitude("speed", self.speed), n_runs, "speed")
        return {"w": s[:, None] * _direction(self.heading_deg)}

    def step(self, state, t):
        return state, state["w"] * float(t >= self.time - 1e-9)


@dataclass(frozen=True, kw_only=True)
class OneMinusCosineGust:
    """The discrete gust of MIL-F-8785C: ``A/2 (1 - cos(2 pi (t - t0)/duration))`` for
    ``t0 <= t <= t0 + duration``, toward ``heading_deg`` (``vertical``: the vertical component
    of the unit direction, positive down)."""

    time: float
    duration: float
    amplitude: object
    heading_deg: float = 0.0
    vertical: float = 0.0

    def __post_init__(self):
        _magnitude("amplitude", self.amplitude)
        if not (isinstance(self.duration, int | float) and self.duration > 0):
            raise ParameterError(describe("duration", "> 0 s", self.duration))
        if not (isinstance(self.time, int | float) and self.time >= 0):
            raise ParameterError(describe("time", ">= 0 s", self.time))

    def init(self, n_runs: int, ts: float) -> dict:
        a = _per_run(_magnitude("amplitude", self.amplitude), n_runs, "amplitude")
        d = _direction(self.heading_deg, self.vertical)
        return {"w": a[:, None] * d / np.linalg.norm(d)}

    def step(self, state, t):
        x = (t - self.time) / self.duration
        shape = 0.5 * (1 - math.cos(2 * math.pi * x)) if 0.0 <= x <= 1.0 else 0.0
        return state, state["w"] * shape


def dryden_scales(altitude: float, w20: float) -> dict:
    """``L_u, L_v, L_w`` (m) and ``sigma_u, sigma_v, sigma_w`` (m/s) of MIL-F-8785C low
    altitude (module docstring) at ``altitude`` (m) and 20-ft wind ``w20`` (m/s)."""
    h = max(altitude / _FT, 10.0)
    c = 0.177 + 0.000823 * h
    L_uv = h / c**1.2 * _FT
    sw = 0.1 * w20
    suv = sw / c**0.4
    return {"L_u": L_uv, "L_v": L_uv, "L_w": h * _FT, "sigma_u": suv, "sigma_v": suv, "sigma_w": sw}


def dryden_psd(omega, L: float, sigma: float, V: float, longitudinal: bool) -> np.ndarray:
    """One-sided PSD (m/s)^2/(rad/s) of a Dryden component at ``omega`` rad/s."""
    x = (L * np.asarray(omega, float) / V) ** 2
    if longitudinal:
        return sigma**2 * 2 * L / (math.pi * V) / (1 + x)
    return sigma**2 * L / (math.pi * V) * (1 + 3 * x) / (1 + x) ** 2


def _filters(sc: dict, V: float, ts: float):
    """Per component: exact discrete ``(Phi, chol(Q_d), C)`` of the shaping filter."""
    out = []
    for comp in ("u", "v", "w"):
        L, s = sc[f"L_{comp}"], sc[f"sigma_{comp}"]
        tau = L / V
        if comp == "u":
            A = np.array([[-1 / tau]])
            B = np.array([[1.0]])
            C = np.array([s * math.sqrt(2 * L / (math.pi * V)) / tau])
        else:
            K = s * math.sqrt(L / (math.pi * V))
            A = np.array([[0.0, 1.0], [-1 / tau**2, -2 / tau]])
            B = np.array([[0.0], [1.0]])
            C = np.array([K / tau**2, K * math.sqrt(3) / tau])
        n = A.shape[0]
        M = np.zeros((2 * n, 2 * n))  # Van Loan: Q_d = int e^{A r} B q B^T e^{A^T r} dr
        M[:n, :n] = -A
        M[:n, n:] = math.pi * (B @ B.T)
        M[n:, n:] = A.T
        import scipy.linalg  # on first use: `adaptflight list` imports this module

        E = scipy.linalg.expm(M * ts)
        Phi = E[n:, n:].T
        Q = Phi @ E[:n, n:]
        Q = 0.5 * (Q + Q.T)
        out.append((Phi, np.linalg.cholesky(Q + 1e-300 * np.eye(n)), C))
    return out


@dataclass(frozen=True, kw_only=True)
class DrydenTurbulence:
    """Mean wind ``mean_speed`` toward ``heading_deg`` plus Dryden turbulence of 20-ft wind
    ``w20`` (m/s) at ``altitude`` (m); the turbulence is scaled by ``intensity`` (scalar or one
    per run; 1 = MIL-F-8785C's sigma), so a batch can sweep it. Components: along the mean wind
    (u), across it (v), vertical (w, positive down)."""

    w20: float
    mean_speed: float
    altitude: float = 10.0
    heading_deg: float = 0.0
    intensity: object = 1.0
    seed: int = 0

    def __post_init__(self):
        for name in ("w20", "mean_speed", "altitude"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(describe(name, "a finite number > 0", v))
        _magnitude("intensity", self.intensity)
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ParameterError(describe("seed", "an integer >= 0", self.seed))

    @property
    def scales(self) -> dict:
        return dryden_scales(self.altitude, self.w20)

    def init(self, n_runs: int, ts: float) -> dict:
        gens = run_streams(self.seed, range(n_runs))
        filt = _filters(self.scales, self.mean_speed, ts)
        return {
            "x": [np.zeros((n_runs, f[0].shape[0])) for f in filt],
            "filters": filt,
            "gens": gens,
            "noise": None,
            "k": 0,
            "gain": _per_run(_magnitude("intensity", self.intensity), n_runs, "intensity"),
        }

    def step(self, state, t):
        k = state["k"]
        noise = state["noise"]
        j = k % _BLOCK
        if j == 0:  # 1 + 2 + 2 noise inputs per period, one stream per run
            noise = np.stack([g.standard_normal((_BLOCK, 5)) for g in state["gens"]])
        cols = ((0, 1), (1, 3), (3, 5))
        xs, comps = [], []
        for (Phi, Lq, C), x, (a, b) in zip(state["filters"], state["x"], cols, strict=True):
            comps.append(x @ C)
            xs.append(x @ Phi.T + noise[:, j, a:b] @ Lq.T)
        u, v, w = (c * state["gain"] for c in comps)
        d = _direction(self.heading_deg)
        cross = np.array([-d[1], d[0], 0.0])
        wind = (self.mean_speed + u)[:, None] * d + v[:, None] * cross
        wind[:, 2] += w
        return {**state, "x": xs, "noise": noise, "k": k + 1}, wind


@dataclass(frozen=True)
class WindSum:
    """The sum of wind models (e.g. a mean wind, a gust and turbulence)."""

    parts: tuple

    def init(self, n_runs: int, ts: float) -> dict:
        return {str(i): p.init(n_runs, ts) for i, p in enumerate(self.parts)}

    def step(self, state, t):
        new, total = {}, 0.0
        for i, p in enumerate(self.parts):
            new[str(i)], w = p.step(state[str(i)], t)
            total = total + w
        return new, total
