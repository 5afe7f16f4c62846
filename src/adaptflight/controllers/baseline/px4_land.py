"""PX4's multicopter land detector, as far as the rate controller sees it: the ``landed`` and
``maybe_landed`` flags that stop its integrator (``RateControl::update(..., landed)`` is called
with ``_maybe_landed || _landed`` in ``MulticopterRateControl::Run``).

Written anew from PX4-Autopilot ``src/modules/land_detector/MulticopterLandDetector.cpp``
@f9973e04 (``_get_ground_contact_state``, ``_get_maybe_landed_state``, ``_get_landed_state``,
``_get_freefall_state``, ``_set_hysteresis_factor``), ``LandDetector.cpp`` (the update order,
50 Hz) and ``systemlib::Hysteresis`` (a state turns true once its condition held for the
hysteresis time, false at once); parameters of ``land_detector_params_mc.yaml`` and
``land_detector_params.c`` (``LNDMC_*``) and ``mc_pos_control_params.c`` (``MPC_THR_MIN``,
``MPC_LAND_SPEED``).

What the model has and has not [A]: the vehicle is armed and in a climb-rate controlled mode
(position control); no distance sensor (the close-to-ground check is skipped, hysteresis factor
1); no hover-thrust estimator (low thrust is 30 % of the range from ``MPC_THR_MIN`` to
``MPC_THR_HOVER``); the accelerometer's specific force is the earth velocity's change over the
detector's period less gravity (the model's outputs carry no accelerometer: on the ground it reads
``g``, in free fall 0, as the sensor does). A run starts in flight: every state false, where the
firmware boots landed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.validate import number

__all__ = ["PX4LandDetector"]

#: ``LandDetector::FREEFALL_TRIGGER_TIME_US``, s
FREEFALL_TRIGGER_TIME = 0.3
#: ``MulticopterLandDetector::LAND_DETECTOR_LAND_PHASE_TIME_US``: wider thresholds after landing, s
LAND_PHASE_TIME = 2.0
_HYST = ("ground_contact", "maybe_landed", "landed", "freefall")


@dataclass(frozen=True, kw_only=True)
class PX4LandDetector:
    """Validated configuration of the land detector; state: per run, each hysteresis's
    ``(state, requested, since)``, ``landed_time`` (s, NaN: none) and the last pass's earth
    velocity ``v_prev``. (The 8 s minimal-thrust
    branch of ``_get_maybe_landed_state`` is for a vehicle without a vertical velocity; the model
    always has one.)

    Parameters
    ----------
    z_vel_max : float
        ``LNDMC_Z_VEL_MAX`` (0.25 m/s).
    xy_vel_max : float
        ``LNDMC_XY_VEL_MAX`` (1.5 m/s).
    rot_max : float
        ``LNDMC_ROT_MAX`` (20 deg/s), in deg/s.
    trig_time : float
        ``LNDMC_TRIG_TIME`` (1 s): each of ground contact, maybe landed and landed needs a
        third of it.
    land_speed : float
        ``MPC_LAND_SPEED`` (0.7 m/s): a descent faster than 90 % of it is "in descend".
    thr_min : float
        ``MPC_THR_MIN`` (0.12), normalised collective thrust (``MPC_THR_HOVER`` is the
        baseline's ``hover_thrust``, passed to :meth:`update`).
    g : float
        m/s^2, for the specific force of the thrust.
    period : float
        The detector's period, s (``LAND_DETECTOR_UPDATE_INTERVAL``, 20 ms).
    """

    z_vel_max: float = 0.25
    xy_vel_max: float = 1.5
    rot_max: float = 20.0
    trig_time: float = 1.0
    land_speed: float = 0.7
    thr_min: float = 0.12
    g: float = 9.81
    period: float = 0.02

    def __post_init__(self):
        number("z_vel_max", self.z_vel_max, lo=0.0, unit="m/s")
        number("xy_vel_max", self.xy_vel_max, lo=0.0, unit="m/s")
        number("rot_max", self.rot_max, lo=0.0, unit="deg/s")
        number("trig_time", self.trig_time, lo=0.1, hi=10.0, unit="s")
        number("land_speed", self.land_speed, lo=0.0, unit="m/s")
        number("thr_min", self.thr_min, lo=0.0, hi=1.0)
        number("g", self.g, lo=0.0, lo_open=True, unit="m/s^2")
        number("period", self.period, lo=0.0, lo_open=True, unit="s")

    def init(self, n_runs: int) -> dict:
        z = np.zeros(n_runs, bool)
        st = {f"{h}_{k}": z.copy() for h in _HYST for k in ("state", "req")}
        st.update({f"{h}_since": np.zeros(n_runs) for h in _HYST})
        st["v_prev"] = np.full((n_runs, 3), np.nan)  # for the specific force
        st["landed_time"] = np.full(n_runs, np.nan)
        return st

    def gate(self, state: dict) -> np.ndarray:
        """``maybe_landed or landed`` (n_runs,): the rate integrator is held."""
        return state["maybe_landed_state"] | state["landed_state"]

    def update(self, state: dict, now: float, v_earth, vz_sp, throttle, w_xy,
               thr_hover: float) -> dict:  # fmt: skip
        """One detector pass at time ``now`` (s): ``v_earth`` (n_runs, 3) m/s NED, the velocity
        setpoint's down component ``vz_sp`` (n_runs,) m/s, the collective ``throttle``
        (n_runs,) 0..1 the vehicle flew last, the roll and pitch rates ``w_xy`` (n_runs, 2)
        rad/s, ``thr_hover`` (``MPC_THR_HOVER``). Returns the new state."""
        st = {k: v.copy() for k, v in state.items()}
        maybe = st["maybe_landed_state"]
        landed = st["landed_state"]
        # _get_ground_contact_state
        land_thr = 0.9 * max(self.land_speed, 0.1)
        recent = np.isfinite(st["landed_time"]) & (now - st["landed_time"] < LAND_PHASE_TIME)
        max_climb = np.where(recent, 2.5 * self.z_vel_max, min(0.5 * land_thr, self.z_vel_max))
        vertical = np.abs(v_earth[:, 2]) > max_climb
        horizontal = np.hypot(v_earth[:, 0], v_earth[:, 1]) > self.xy_vel_max
        low = throttle <= self.thr_min + (thr_hover - self.thr_min) * 0.3
        in_descend = vz_sp >= land_thr
        contact = low & np.where(maybe | landed, True, in_descend) & ~horizontal & ~vertical
        # _get_maybe_landed_state
        minimal = throttle <= self.thr_min + (thr_hover - self.thr_min) * 0.1
        factor = np.where(recent, 2.5, 1.0)
        still = np.hypot(w_xy[:, 0], w_xy[:, 1]) <= math.radians(self.rot_max) * factor
        maybe_req = minimal & ~st["freefall_state"] & still & st["ground_contact_state"]
        # _get_landed_state (landed_time follows the maybe-landed hysteresis)
        st["landed_time"] = np.where(
            maybe, np.where(np.isnan(st["landed_time"]), now, st["landed_time"]), np.nan
        )
        landed_req = maybe.copy()
        v_prev = np.where(np.isnan(st["v_prev"]), v_earth, st["v_prev"])
        accel = (v_earth - v_prev) / self.period
        accel[:, 2] -= self.g  # NED: the specific force is a - g
        freefall_req = np.linalg.norm(accel, axis=1) < 2.0  # _get_freefall_state
        st["v_prev"] = np.array(v_earth, float, copy=True)
        t3 = self.trig_time / 3
        for name, req, t_on in (
            ("freefall", freefall_req, FREEFALL_TRIGGER_TIME),
            ("ground_contact", contact, t3),
            ("maybe_landed", maybe_req, t3),
            ("landed", landed_req, t3),
        ):
            self._hysteresis(st, name, req, now, t_on)
        return st

    @staticmethod
    def _hysteresis(st: dict, name: str, req: np.ndarray, now: float, t_on: float) -> None:
        """``Hysteresis::set_state_and_update``: true after ``req`` held for ``t_on``, false at
        once (``set_hysteresis_time_from(false, t_on)``; from true: 0)."""
        s, r, since = st[f"{name}_state"], st[f"{name}_req"], st[f"{name}_since"]
        changed = (req != s) & (req != r)
        since = np.where(changed, now, since)
        r = np.where(req != s, req, s)
        elapsed = now - since
        s = np.where(r & ~s, elapsed >= t_on - 1e-9, np.where(~r & s, False, s))
        st[f"{name}_state"], st[f"{name}_req"], st[f"{name}_since"] = s, r, since
