"""Sensors and attitude estimation in the loop: an IMU model and a Mahony filter, so a
controller sees measured rates and estimated attitude, as on a real vehicle.

:class:`Estimated` wraps any controller of the 6-DOF outputs: per tick it forms the IMU's
readings from the true state (gyro ``omega + b_g + n_g``; accelerometer the specific force
``f_B = V_b' + omega x V_b - g_B + b_a + n_a``, ``V_b'`` by the difference of two ticks), runs
the estimator, and hands the controller ``y`` with the estimated attitude (6:9) and the
bias-corrected measured rates (9:12); position and velocity pass unchanged (GPS and the
velocity estimate are out of scope [A]). Noise and bias random walks come from one stream per
run (child ``i`` of ``SeedSequence(seed)``), drawn in blocks.

Mahony's filter (Mahony, Hamel, Pflimlin, IEEE TAC 53(5), 2008, the explicit complementary
filter; PX4's ``attitude_estimator_q`` has the same form)::

    e      = a_hat x v_hat  (+ k_h/k_p (psi_m - psi_hat) e_z,B: heading, if given)
    omega  = omega_m + k_p e + k_i int e
    q_hat' = 1/2 q_hat (0, omega)

with ``a_hat`` the normalised accelerometer reading and ``v_hat = R_hat^T (0, 0, -1)`` the
direction it should read at rest (FRD: ``-z``, up). For small errors the roll/pitch error is a
first-order low-pass of bandwidth ``k_p`` between the accelerometer angle and the integrated
gyro: its variance is ``(sigma_a/g)^2 k_p dt / 2 + sigma_g^2 dt / (2 k_p)`` at sample time
``dt`` (the test uses it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight._random import run_streams
from adaptflight.errors import ParameterError, describe
from adaptflight.quaternion import cross3, quat_conj, quat_from_euler, quat_mul, quat_rotate
from adaptflight.rigid_body import dcm_body_from_earth

__all__ = ["Estimated", "IMUModel", "MahonyFilter", "quat_to_euler"]

_BLOCK = 256


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """3-2-1 Euler angles (n_runs, 3) of ``q``."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([phi, theta, psi], axis=1)


def _nonneg(name, v):
    if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
        raise ParameterError(describe(name, "a finite number >= 0", v))


@dataclass(frozen=True, kw_only=True)
class IMUModel:
    """Gyro and accelerometer white noise (1 sigma per sample: rad/s, m/s^2) and bias random
    walks (rad/s/sqrt(s), m/s^2/sqrt(s)); ``heading_noise`` (rad) of a heading reference
    (magnetometer/GNSS yaw; None: none); ``scale`` multiplies all of them, a scalar or one
    value per run (a batch can sweep the sensor quality)."""

    gyro_noise: float = 0.0008726646
    accel_noise: float = 0.00637
    gyro_bias_walk: float = 0.0
    accel_bias_walk: float = 0.0
    heading_noise: float | None = 0.02
    seed: int = 0
    scale: object = 1.0

    def __post_init__(self):
        for name in ("gyro_noise", "accel_noise", "gyro_bias_walk", "accel_bias_walk"):
            _nonneg(name, getattr(self, name))
        if self.heading_noise is not None:
            _nonneg("heading_noise", self.heading_noise)
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ParameterError(describe("seed", "an integer >= 0", self.seed))
        sc = np.asarray(self.scale, float)
        if sc.ndim > 1 or not np.all(np.isfinite(sc)) or np.any(sc < 0):
            raise ParameterError(describe("scale", ">= 0, a scalar or one per run", self.scale))


@dataclass(frozen=True, kw_only=True)
class MahonyFilter:
    """Gains ``k_p`` (1/s), ``k_i`` (1/s^2) and ``k_heading`` (1/s) of the filter above."""

    k_p: float = 1.0
    k_i: float = 0.05
    k_heading: float = 0.5

    def __post_init__(self):
        for name in ("k_p", "k_i", "k_heading"):
            _nonneg(name, getattr(self, name))


@dataclass(frozen=True, kw_only=True)
class Estimated:
    """``controller`` fed by ``imu`` through ``estimator`` at the controller period ``ts``."""

    controller: object
    imu: IMUModel
    estimator: MahonyFilter
    ts: float
    g: float = 9.81

    def __post_init__(self):
        if not callable(getattr(self.controller, "step", None)):
            raise ParameterError(
                describe("controller", "a controller with step()", self.controller)
            )
        if not (isinstance(self.ts, int | float) and self.ts > 0):
            raise ParameterError(describe("ts", "> 0 s", self.ts))

    @property
    def n_outputs(self) -> int:
        return self.controller.n_outputs

    def init(self, n_runs: int) -> dict:
        gens = run_streams(self.imu.seed, range(n_runs))
        return {
            "inner": self.controller.init(n_runs), "q": None, "int": np.zeros((n_runs, 3)),
            "bg": np.zeros((n_runs, 3)), "ba": np.zeros((n_runs, 3)), "v_last": None,
            "gens": gens, "noise": None, "k": 0,
        }  # fmt: skip

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        n = y.shape[0]
        dt, imu, est = self.ts, self.imu, self.estimator
        k = state["k"]
        noise = state["noise"]
        if k % _BLOCK == 0:  # gyro 3, accel 3, bias walks 6, heading 1
            noise = np.stack([g.standard_normal((_BLOCK, 13)) for g in state["gens"]])
        z = noise[:, k % _BLOCK] * np.broadcast_to(np.asarray(imu.scale, float), (n,))[:, None]
        ang, vel, w = y[:, 6:9], y[:, 3:6], y[:, 9:12]
        T = dcm_body_from_earth(ang[:, 0], ang[:, 1], ang[:, 2])
        g_b = self.g * T[:, :, 2]
        v_last = vel if state["v_last"] is None else state["v_last"]
        f = (vel - v_last) / dt + cross3(w, vel) - g_b
        bg = state["bg"] + imu.gyro_bias_walk * math.sqrt(dt) * z[:, 6:9]
        ba = state["ba"] + imu.accel_bias_walk * math.sqrt(dt) * z[:, 9:12]
        gyro = w + bg + imu.gyro_noise * z[:, :3]
        acc = f + ba + imu.accel_noise * z[:, 3:6]
        q = quat_from_euler(ang[:, 0], ang[:, 1], ang[:, 2]) if state["q"] is None else state["q"]
        a_hat = acc / np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-9)
        v_hat = quat_rotate(quat_conj(q), np.broadcast_to([0.0, 0.0, -1.0], (n, 3)))
        e = cross3(a_hat, v_hat)
        euler_hat = quat_to_euler(q)
        if imu.heading_noise is not None and est.k_p > 0:
            psi_m = ang[:, 2] + imu.heading_noise * z[:, 12]
            psi_hat = euler_hat[:, 2]
            dpsi = np.angle(np.exp(1j * (psi_m - psi_hat)))
            ez_b = quat_rotate(quat_conj(q), np.broadcast_to([0.0, 0.0, 1.0], (n, 3)))
            e = e + (est.k_heading / est.k_p) * dpsi[:, None] * ez_b
        integ = state["int"] + e * dt
        omega = gyro + est.k_p * e + est.k_i * integ
        half = 0.5 * dt * omega
        dq = np.concatenate([np.ones((n, 1)), half], axis=1)
        q_new = quat_mul(q, dq)
        q_new /= np.linalg.norm(q_new, axis=1, keepdims=True)
        y_est = y.copy()
        y_est[:, 6:9] = euler_hat
        y_est[:, 9:12] = gyro + est.k_i * integ  # the bias estimate is -k_i int e
        inner, u, ex = self.controller.step(state["inner"], t, r, y_est)
        new = {**state, "inner": inner, "q": q_new, "int": integ, "bg": bg, "ba": ba,
               "v_last": vel, "noise": noise, "k": k + 1}  # fmt: skip
        err = np.angle(np.exp(1j * (y_est[:, 6:9] - ang)))
        return new, u, {**ex, "attitude_est_error": err}
