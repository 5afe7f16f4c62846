"""PX4's multicopter attitude and rate controllers and its control allocation, as baselines.

The same equations as PX4's public sources, written anew (PX4-Autopilot, the versions read for
this module: ``src/lib/rate_control/rate_control.cpp`` @c9ecd08, ``src/modules/mc_rate_control/
MulticopterRateControl.cpp`` @8ab295e, ``mc_rate_control_params.yaml`` @0227117 (defaults,
with ``MC_YAW_TQ_CUTOFF`` 2 Hz), ``src/modules/mc_att_control/AttitudeControl/
AttitudeControl.cpp``, ``src/modules/sensors/vehicle_angular_velocity/
VehicleAngularVelocity.cpp`` @4201200 (the gyro and D-term filters), ``src/modules/
control_allocator/ActuatorEffectiveness/ActuatorEffectivenessRotors.cpp`` @f929353,
``ControlAllocation/ControlAllocationPseudoInverse.cpp`` @0de3396 (the normalisation, kept
after a failure), ``ControlAllocationSequentialDesaturation.cpp`` @1bdcb16,
``ControlAllocation.cpp`` @30f7a2c).

Signals are PX4's normalised units: torque setpoint ``tau`` in [-1, 1] per axis, collective
thrust in [0, 1], motor commands in [0, 1]. What PX4 computes elsewhere is modelled as stated:
the gyro low-pass (``IMU_GYRO_CUTOFF``) and the angular-acceleration low-pass
(``IMU_DGYRO_CUTOFF``) of ``VehicleAngularVelocity`` run at the rate-loop rate here (PX4 runs
them at the gyro rate) [A]; the attitude comes from the plant (no estimator) [A]; the position
loops are this library's :class:`~adaptflight.controllers.baseline.PositionLoops` [A].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from adaptflight.controllers.baseline._axes import EZ, vec3
from adaptflight.controllers.baseline.filters import Butterworth2, alpha_lowpass
from adaptflight.controllers.baseline.position import PositionLoops
from adaptflight.controllers.baseline.px4_land import PX4LandDetector
from adaptflight.errors import ParameterError, describe
from adaptflight.quaternion import (
    quat_canonical,
    quat_conj,
    quat_from_euler,
    quat_from_two_vectors,
    quat_mul,
    quat_rotate,
)
from adaptflight.validate import integer
from adaptflight.vehicle.geometry import RotorGeometry

__all__ = [
    "PX4Allocator",
    "PX4AttitudeControl",
    "PX4Multicopter",
    "PX4RateControl",
]

_FLT_EPSILON = 1.1920929e-07


@dataclass(frozen=True, kw_only=True)
class PX4RateControl:
    """PX4's body-rate PID (``RateControl::update``) with its gyro filters.

    Parameters (PX4 names; per axis roll, pitch, yaw)
    ----------
    p, i, d, ff : (float, float, float)
        ``MC_*RATE_P/I/D/FF`` (defaults 0.15/0.2/0.003/0 roll and pitch, 0.2/0.1/0/0 yaw).
    k : (float, float, float)
        ``MC_*RATE_K``: multiplies P, I and D (ideal form), not FF (default 1).
    int_lim : (float, float, float)
        ``MC_RR/PR/YR_INT_LIM``, the integrator's bound (default 0.3).
    gyro_cutoff, dgyro_cutoff : float
        ``IMU_GYRO_CUTOFF`` (40 Hz): 2nd-order Butterworth (``LowPassFilter2p``) on the rate;
        ``IMU_DGYRO_CUTOFF`` (30 Hz up to PX4 1.15, 20 Hz since): first-order ``AlphaFilter`` on
        the finite difference of that *filtered* rate, the D term's angular acceleration
        (``VehicleAngularVelocity::FilterAngularAcceleration``: ``FilterAngularVelocity`` filters
        the samples in place before they are differentiated); 0 disables.
    yaw_torque_cutoff : float
        ``MC_YAW_TQ_CUTOFF`` (2 Hz): first-order low-pass of the yaw torque; 0 disables.
    rate : int
        Loop rate, Hz.

    Notes
    -----
    With ``e = omega_sp - omega_f`` (``omega_f`` the filtered rate) and ``alpha`` the low-passed
    difference ``(omega_f[k] - omega_f[k-1]) / dt``::

        tau = K P e + I_int - K D alpha + FF omega_sp
        I_int += i_f K I e' dt,   i_f = max(0, 1 - (e'/400 deg/s)^2),   |I_int| <= int_lim

    where ``e' = min(e, 0)`` on an axis the allocator saturated positively in the previous tick
    and ``max(e, 0)`` on one saturated negatively (the integrator freeze).
    """

    p: tuple[float, float, float] = (0.15, 0.15, 0.2)
    i: tuple[float, float, float] = (0.2, 0.2, 0.1)
    d: tuple[float, float, float] = (0.003, 0.003, 0.0)
    ff: tuple[float, float, float] = (0.0, 0.0, 0.0)
    k: tuple[float, float, float] = (1.0, 1.0, 1.0)
    int_lim: tuple[float, float, float] = (0.3, 0.3, 0.3)
    gyro_cutoff: float = 40.0
    dgyro_cutoff: float = 30.0
    yaw_torque_cutoff: float = 2.0
    rate: int = 1000

    def __post_init__(self):
        for name in ("p", "i", "d", "ff", "int_lim"):
            object.__setattr__(self, name, vec3(name, getattr(self, name)))
        object.__setattr__(self, "k", vec3("k", self.k, lo=1e-6))
        integer("rate", self.rate, lo=1, hi=100_000)
        for name in ("gyro_cutoff", "dgyro_cutoff", "yaw_torque_cutoff"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0 <= v < self.rate / 2):
                raise ParameterError(
                    describe(name, f"in [0, {self.rate / 2:g}) Hz (0 disables)", v)
                )
        object.__setattr__(self, "_gyro", Butterworth2(self.rate, self.gyro_cutoff))
        object.__setattr__(self, "_dgyro_alpha", alpha_lowpass(self.dgyro_cutoff, self.ts))

    @property
    def gyro_filter(self) -> Butterworth2:
        """The rate loop's filter of the measured rate (``gyro_cutoff``)."""
        return self._gyro

    @property
    def dgyro_alpha(self) -> float:
        """The smoothing factor of the D term's first-order filter (``dgyro_cutoff``; 1: none)."""
        return self._dgyro_alpha

    @property
    def ts(self) -> float:
        return 1.0 / self.rate

    @property
    def gains(self) -> dict[str, np.ndarray]:
        """The parallel-form gains PX4 hands to ``RateControl`` (``K`` applied), shape (3,)."""
        k = np.asarray(self.k)
        return {"P": k * self.p, "I": k * self.i, "D": k * self.d, "FF": np.asarray(self.ff)}

    def init(self, n_runs: int) -> dict:
        z = np.zeros((n_runs, 3))
        return {
            "int": z.copy(),
            "gyro": self._gyro.init(n_runs, 3),
            "dgyro": z.copy(),
            "w_last": z.copy(),
            "yaw_tq": np.zeros(n_runs),
            "reset": np.ones(n_runs, bool),
        }

    def step(self, state: dict, rate_sp, rates, sat_pos, sat_neg, landed=None):
        """One tick. ``rate_sp``, ``rates`` (n_runs, 3) rad/s; ``sat_pos``/``sat_neg`` (n_runs, 3)
        bool, the allocator's saturation of the previous tick; ``landed`` (n_runs,) bool, the
        land detector's ``maybe_landed or landed`` (None: flying): the integrator holds
        (``RateControl::update``: ``if (!landed) updateIntegral``). On a run's first tick the
        gyro filters start at that sample (``VehicleAngularVelocity::ResetFilters``: the
        Butterworth at ``x / (b0 + b1 + b2)`` so it outputs ``x``, the derivative at 0). Returns
        ``(state, tau (n_runs, 3), extras)``."""
        g = self.gains
        dt = self.ts
        first = state["reset"][:, None, None]
        b = self._gyro.coefficients
        seed = np.repeat((rates / (b[0] + b[1] + b[2]))[:, None, :], 2, axis=1)
        gyro, w_f = self._gyro.step(np.where(first, seed, state["gyro"]), rates)
        w_last = np.where(first[:, 0], w_f, state["w_last"])
        d_last = np.where(first[:, 0], 0.0, state["dgyro"])
        acc = d_last + self._dgyro_alpha * ((w_f - w_last) / dt - d_last)
        err = rate_sp - w_f
        tau = g["P"] * err + state["int"] - g["D"] * acc + g["FF"] * rate_sp
        e_i = np.where(sat_pos, np.minimum(err, 0.0), err)
        e_i = np.where(sat_neg, np.maximum(e_i, 0.0), e_i)
        i_factor = np.maximum(0.0, 1.0 - (e_i / math.radians(400.0)) ** 2)
        rate_i = state["int"] + i_factor * g["I"] * e_i * dt
        lim = np.asarray(self.int_lim)
        integ = np.where(np.isfinite(rate_i), np.clip(rate_i, -lim, lim), state["int"])
        if landed is not None:
            integ = np.where(np.asarray(landed, bool)[:, None], state["int"], integ)
        a = alpha_lowpass(self.yaw_torque_cutoff, dt)
        yaw = state["yaw_tq"] + a * (tau[:, 2] - state["yaw_tq"])
        tau = np.concatenate([tau[:, :2], yaw[:, None]], axis=1)
        new = {"int": integ, "gyro": gyro, "dgyro": acc, "w_last": w_f, "yaw_tq": yaw,
               "reset": np.zeros_like(state["reset"])}  # fmt: skip
        return new, tau, {"rate_integral": integ}


@dataclass(frozen=True, kw_only=True)
class PX4AttitudeControl:
    """PX4's quaternion attitude controller (``AttitudeControl::update``).

    Parameters
    ----------
    p : (float, float, float)
        ``MC_ROLL_P``, ``MC_PITCH_P``, ``MC_YAW_P`` (defaults 4.0, 4.0, 2.8:
        ``mc_att_control_params.yaml`` @4f0eb72), 1/s.
    yaw_weight : float
        ``MC_YAW_WEIGHT`` in [0, 1] (default 0.4); the yaw gain is divided by it.
    rate_max : (float, float, float)
        ``MC_ROLLRATE_MAX``, ``MC_PITCHRATE_MAX``, ``MC_YAWRATE_MAX`` (220, 220, 200 deg/s), rad/s.

    Notes
    -----
    The reduced attitude ``q_red`` turns the body z axis onto the desired one by the shortest
    rotation; the yaw part of the remaining rotation is scaled by ``yaw_weight``; with
    ``q_e = q^-1 q_d`` (canonical) the rate setpoint is ``2 Im(q_e) * p``, plus the yaw-rate
    feed-forward about the earth z axis, clipped to ``rate_max``.
    """

    p: tuple[float, float, float] = (4.0, 4.0, 2.8)
    yaw_weight: float = 0.4
    rate_max: tuple[float, float, float] = tuple(math.radians(v) for v in (220.0, 220.0, 200.0))

    def __post_init__(self):
        object.__setattr__(self, "p", vec3("p", self.p))
        object.__setattr__(self, "rate_max", vec3("rate_max", self.rate_max, lo=1e-9))
        if not (isinstance(self.yaw_weight, int | float) and 0 <= self.yaw_weight <= 1):
            raise ParameterError(describe("yaw_weight", "in [0, 1]", self.yaw_weight))

    @property
    def gains(self) -> np.ndarray:
        """The proportional gains as PX4 stores them (yaw divided by the yaw weight)."""
        p = np.array(self.p)
        if self.yaw_weight > 1e-4:
            p[2] /= self.yaw_weight
        return p

    def rate_setpoint(self, q: np.ndarray, qd: np.ndarray, yawspeed_sp=0.0) -> np.ndarray:
        """Rate setpoint (n_runs, 3), rad/s, of attitude ``q`` and setpoint ``qd`` (n_runs, 4)."""
        e_z = quat_rotate(q, np.broadcast_to(EZ, q[:, 1:].shape))
        e_z_d = quat_rotate(qd, np.broadcast_to(EZ, q[:, 1:].shape))
        qd_red = quat_from_two_vectors(e_z, e_z_d)
        corner = (np.abs(qd_red[:, 1]) > 1 - 1e-5) | (np.abs(qd_red[:, 2]) > 1 - 1e-5)
        qd_red = np.where(corner[:, None], qd, quat_mul(qd_red, q))
        q_mix = quat_canonical(quat_mul(quat_conj(qd_red), qd))
        w = self.yaw_weight
        c0 = np.clip(q_mix[:, 0], -1.0, 1.0)
        c3 = np.clip(q_mix[:, 3], -1.0, 1.0)
        z = np.zeros_like(c0)
        qd = quat_mul(
            qd_red, np.stack([np.cos(w * np.arccos(c0)), z, z, np.sin(w * np.arcsin(c3))], 1)
        )
        qe = quat_canonical(quat_mul(quat_conj(q), qd))
        rate_sp = 2.0 * qe[:, 1:] * self.gains
        rate_sp = rate_sp + quat_rotate(quat_conj(q), np.broadcast_to(EZ, rate_sp.shape)) * (
            np.asarray(yawspeed_sp, float).reshape(-1, 1)
        )
        lim = np.asarray(self.rate_max)
        return np.clip(rate_sp, -lim, lim)


def _allocation_scale(mix: np.ndarray) -> np.ndarray:
    """``_control_allocation_scale`` of a pseudo-inverse ``mix`` (n x 6): PX4
    ``ControlAllocationPseudoInverse::updateControlAllocationMatrixScale`` -- roll and pitch by
    ``sqrt(|col|^2 / (m / 2))`` over the ``m`` actuators with a non-zero entry (the larger of
    the two), yaw by its largest entry, each thrust axis by ``sum |col| / m``."""
    scale = np.ones(6)
    rp = []
    for k in (0, 1):
        m = int(np.sum(np.abs(mix[:, k]) > 1e-3))
        rp.append(math.sqrt(np.sum(mix[:, k] ** 2) / (m / 2.0)) if m else 1.0)
    scale[:2] = max(rp)
    scale[2] = mix[:, 2].max()
    for k in (5, 4, 3):  # z first: an axis with no actuator takes z's scale
        m = int(np.sum(np.abs(mix[:, k]) > _FLT_EPSILON))
        scale[k] = np.abs(mix[:, k]).sum() / m if m else scale[5]
    return np.where(scale > _FLT_EPSILON, scale, 1.0)


@dataclass(frozen=True, kw_only=True)
class PX4Allocator:
    """PX4's multirotor control allocation: effectiveness from the rotor geometry, normalised
    pseudo-inverse, sequential desaturation, motor thrust curve.

    Parameters
    ----------
    rotors : RotorGeometry
        ``CA_ROTORi_PX/PY`` and the sign of ``CA_ROTORi_KM``.
    ct : float or sequence
        ``CA_ROTORi_CT``, thrust at full command, N (default 6.5).
    km : float or sequence
        ``|CA_ROTORi_KM|``, yaw moment per thrust, m (default 0.05).
    thrust_curve : float
        ``THR_MDL_FAC`` in [0, 1]: the controller's model ``T/T_max = f u^2 + (1 - f) u``.
    airmode : {0, 1, 2}
        ``MC_AIRMODE`` (0 disabled, 1 roll/pitch, 2 roll/pitch/yaw).
    failed : tuple of int
        Motors (1-based) removed from the effectiveness before the pseudo-inverse, as PX4 does
        once its failure detector reports them (``CA_FAILURE_MODE`` 1,
        ``ControlAllocator::update_effectiveness_matrix_if_needed``); their command is 0. The
        normalisation keeps the healthy matrix's scale (PX4 main,
        ``ControlAllocationPseudoInverse::updatePseudoInverse``).

    Notes
    -----
    ``E`` (6 x n): column ``i`` is ``[ct (p_i x a) - ct km_i a ; ct a]`` with ``a = (0, 0, -1)``.
    ``mix = pinv(E)``, normalised by the healthy matrix's scale (:func:`_allocation_scale`:
    roll and pitch columns by ``sqrt(max |col|^2 / (m/2))``, yaw by its largest entry, thrust
    by ``sum |col| / m``, ``m`` the actuators with a non-zero entry); entries below 1e-3 are
    zeroed. The allocation of ``c = [tau_x, tau_y, tau_z, 0, 0, -thrust]`` desaturates along
    thrust, roll, pitch and yaw in PX4's order for the air mode, then clips to [0, 1];
    ``unallocated = c - (E u) * scale`` feeds the rate controller's integrator freeze (the
    ``control_allocator_status`` message: saturated unless ``|unallocated torque|^2 < 1e-6``).
    Motor outputs invert the thrust curve.
    """

    rotors: RotorGeometry
    ct: object = 6.5
    km: object = 0.05
    thrust_curve: float = 0.0
    airmode: int = 0
    failed: tuple[int, ...] = ()

    n_feedback = 6  # saturation flags (positive roll, pitch, yaw; negative roll, pitch, yaw)

    def __post_init__(self):
        n = self.rotors.n_rotors
        for name in ("ct", "km"):
            v = np.broadcast_to(np.asarray(getattr(self, name), float), (n,))
            if not (np.all(np.isfinite(v)) and np.all(v > 0)):
                raise ParameterError(describe(name, f"> 0 for each of the {n} rotors", v.tolist()))
            object.__setattr__(self, name, tuple(v.tolist()))
        if not (isinstance(self.thrust_curve, int | float) and 0 <= self.thrust_curve <= 1):
            raise ParameterError(
                describe("thrust_curve", "in [0, 1] (THR_MDL_FAC)", self.thrust_curve)
            )
        if self.airmode not in (0, 1, 2):
            raise ParameterError(describe("airmode", "0, 1 or 2 (MC_AIRMODE)", self.airmode))
        if not all(isinstance(i, int) and 1 <= i <= n for i in self.failed):
            raise ParameterError(describe("failed", f"motor numbers in 1..{n}", self.failed))
        ct = np.asarray(self.ct)
        km = np.asarray(self.km) * self.rotors.spin
        xy = self.rotors.xy
        # p x (0, 0, -1) = (-p_y, p_x, 0); -ct km a = (0, 0, ct km)
        E0 = np.stack([-ct * xy[:, 1], ct * xy[:, 0], ct * km, 0 * ct, 0 * ct, -ct], axis=0)
        object.__setattr__(self, "_E", E0)
        # the normalisation scale is the healthy matrix's: PX4 keeps it after an actuator
        # failure (ControlAllocationPseudoInverse::updatePseudoInverse, `!_had_actuator_failure`),
        # so a unit setpoint keeps its physical meaning; the failed motors' columns are zeroed
        scale = _allocation_scale(np.linalg.pinv(E0))
        E = E0.copy()
        E[:, [i - 1 for i in self.failed]] = 0.0
        mix = np.linalg.pinv(E) / scale
        mix[np.abs(mix) < 1e-3] = 0.0
        object.__setattr__(self, "_mix", mix)
        object.__setattr__(self, "_scale", scale)

    @property
    def n_rotors(self) -> int:
        return self.rotors.n_rotors

    @property
    def effectiveness(self) -> np.ndarray:
        """``E``, shape (6, n_rotors): rows torque x, y, z (N m), thrust x, y, z (N)."""
        return self._E.copy()

    @property
    def mix(self) -> np.ndarray:
        """The normalised allocation matrix, shape (n_rotors, 6)."""
        return self._mix.copy()

    @property
    def scale(self) -> np.ndarray:
        """``_control_allocation_scale`` (6,): normalised setpoint 1 = ``1/scale`` N m or N."""
        return self._scale.copy()

    @property
    def torque_per_unit(self) -> np.ndarray:
        """Physical torque (N m) of a unit normalised torque setpoint per axis, shape (3,)."""
        return 1.0 / self._scale[:3]

    def init(self, n_runs: int) -> np.ndarray:
        return np.zeros((n_runs, self.n_feedback))

    def allocate(self, state: np.ndarray, v: np.ndarray):
        """``v = [thrust (0..1), tau_x, tau_y, tau_z]`` (n_runs, 4) -> ``(state (saturation
        flags), motor commands (n_runs, n_rotors) in [0, 1], extras)``."""
        from adaptflight.controllers.baseline._mixers import px4_allocate

        c = np.zeros((v.shape[0], 6))
        c[:, :3] = v[:, 1:4]
        c[:, 5] = -v[:, 0]
        act = px4_allocate(c, self._mix, self.airmode)
        act = np.clip(act, 0.0, 1.0)
        allocated = (act @ self._E.T) * self._scale
        un = c[:, :3] - allocated[:, :3]
        sat = np.sum(un * un, axis=1) >= 1e-6
        flags = np.concatenate(
            [sat[:, None] & (un > _FLT_EPSILON), sat[:, None] & (un < -_FLT_EPSILON)], axis=1
        ).astype(float)
        f = self.thrust_curve
        if f > 0:  # FunctionMotors::updateValues: invert T/T_max = f u^2 + (1 - f) u
            u = -(1 - f) / (2 * f) + np.sqrt((1 - f) ** 2 / (4 * f * f) + np.maximum(act, 0.0) / f)
        else:
            u = act
        return flags, u, {"unallocated": un, "thrust_linear": act}


@dataclass(frozen=True, kw_only=True)
class PX4Multicopter:
    """PX4's attitude and rate loops behind this library's position loops: the baseline whose
    output, the torque setpoint, an augmentation adds to.

    ``r = [N, E, D (m), psi (rad)]``; ``y`` = the 12 rigid-body outputs followed by the
    allocator's 6 saturation flags (the :class:`~adaptflight.controllers.Allocated` wrapper
    appends them). Output ``[thrust (0..1), tau_x, tau_y, tau_z]`` (normalised).

    Parameters
    ----------
    rate : PX4RateControl
        Runs every tick (its ``rate`` is the loop rate).
    attitude : PX4AttitudeControl
    attitude_divider : int
        The attitude loop runs every ``attitude_divider`` rate-loop ticks and its rate setpoint
        is held in between (e.g. 4: 250 Hz over a 1 kHz rate loop).
    position : PositionLoops
        Outer loops (their ``ts`` must be the rate loop's period).
    hover_thrust : float
        ``MPC_THR_HOVER``: normalised thrust that holds ``m g`` (default 0.5).
    land_detector : PX4LandDetector or None
        Its ``maybe_landed or landed`` holds the rate integrator (None: always flying).
    """

    rate: PX4RateControl = field(default_factory=PX4RateControl)
    attitude: PX4AttitudeControl = field(default_factory=PX4AttitudeControl)
    attitude_divider: int = 4
    position: PositionLoops = field(default_factory=lambda: PositionLoops(ts=0.001))
    hover_thrust: float = 0.5
    land_detector: PX4LandDetector | None = field(default_factory=PX4LandDetector)

    n_outputs = 4

    def __post_init__(self):
        if not (isinstance(self.attitude_divider, int) and self.attitude_divider >= 1):
            raise ParameterError(
                describe("attitude_divider", "an integer >= 1", self.attitude_divider)
            )
        if not (isinstance(self.hover_thrust, int | float) and 0.05 <= self.hover_thrust <= 0.95):
            raise ParameterError(
                describe("hover_thrust", "in [0.05, 0.95] (MPC_THR_HOVER)", self.hover_thrust)
            )
        if abs(self.position.ts - self.rate.ts) > 1e-12:
            raise ParameterError(
                describe(
                    "position.ts", f"the rate loop's period {self.rate.ts:g} s", self.position.ts
                )
            )

    @property
    def ts(self) -> float:
        return self.rate.ts

    def init(self, n_runs: int) -> dict:
        st = {
            "pos": self.position.init(n_runs), "rate": self.rate.init(n_runs),
            "rate_sp": np.zeros((n_runs, 3)), "k": 0,
            "thrust": np.full(n_runs, float(self.hover_thrust)),  # the run starts in flight
        }  # fmt: skip
        if self.land_detector is not None:
            st["land"] = self.land_detector.init(n_runs)
        return st

    @property
    def land_divider(self) -> int:
        """Rate-loop ticks per land-detector pass (its 20 ms period, at least 1)."""
        ld = self.land_detector
        return 1 if ld is None else max(1, round(ld.period / self.rate.ts))

    def land_step(self, state: dict, r: np.ndarray, y: np.ndarray):
        """``(land state, gate (n_runs,) bool or None)`` of this tick: the detector runs on its
        own period (on the vehicle's earth velocity, the position loops' velocity setpoint and
        the collective thrust of the previous tick, the hover thrust before the first) and its
        flags hold in between."""
        ld = self.land_detector
        if ld is None:
            return None, None
        st = state["land"]
        if state["k"] % self.land_divider == 0:
            pos = self.position
            vz_sp = pos.velocity_setpoint(r, y)[:, 2]
            st = ld.update(st, state["k"] * self.rate.ts, pos.earth_velocity(y), vz_sp,
                           state["thrust"], y[:, 9:11], self.hover_thrust)  # fmt: skip
        return st, ld.gate(st)

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        pos, att_ref, thrust_n = self.position.step(state["pos"], r, y)
        thrust = np.clip(
            thrust_n * self.hover_thrust / (self.position.mass * self.position.g), 0.0, 1.0
        )
        land, gate = self.land_step(state, r, y)
        ang = y[:, 6:9]
        if state["k"] % self.attitude_divider == 0:
            q = quat_from_euler(ang[:, 0], ang[:, 1], ang[:, 2])
            qd = quat_from_euler(att_ref[:, 0], att_ref[:, 1], att_ref[:, 2])
            rate_sp = self.attitude.rate_setpoint(q, qd)
        else:
            rate_sp = state["rate_sp"]
        flags = y[:, 12:18] > 0.5 if y.shape[1] >= 18 else np.zeros((y.shape[0], 6), bool)
        rs, tau, ex = self.rate.step(
            state["rate"], rate_sp, y[:, 9:12], flags[:, :3], flags[:, 3:], landed=gate
        )
        u = np.concatenate([thrust[:, None], tau], axis=1)
        new = {"pos": pos, "rate": rs, "rate_sp": rate_sp, "k": state["k"] + 1, "thrust": thrust}
        if land is not None:
            new["land"] = land
        return new, u, {"attitude_ref": att_ref, "rate_sp": rate_sp, **ex}
