"""The safety table of runtime assurance (issue 32): for each fault family and each scheme, the
baseline alone, the augmentation without monitors and with them, over a Monte Carlo of sampled
vehicles and fault sizes, run by run on the same vehicles, winds and faults.

Every flight hovers at 1 m in Dryden turbulence (the x500's 20-ft wind 10 m/s on a 5 m/s mean
wind, which also excites the attitude loops a sensor fault needs); the fault comes at 4 s of
10 s. A run **fails** if it crashes or diverges, or if its tilt error from the commanded attitude
exceeds :data:`FAIL_TILT_DEG` after the fault. The families (:data:`SAFETY_FAMILIES`) are the
sensor faults of :class:`~adaptflight.controllers.sensor_faults.SensorFault` on the roll axis,
a design whose assumed input gain is 3x the vehicle's, extra command delay, motor losses beyond
the actuators' authority, and the faults the augmentation is for (30 % motor loss, 0.5 kg
payload); each with its size drawn per run. The nominal family (no fault, with the x500's IMU
noise and estimator) counts false disengagements per simulated hour.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adaptflight.controllers.augment.assurance import (
    MODE_DISENGAGED,
    MODE_LATCHED,
    MODE_RAMP_OUT,
)
from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.autopilot import (
    AUTOPILOTS,
    AutopilotScenario,
    autopilot_loop,
    autopilot_metrics,
    sensor_fault_of,
    sim_config,
)
from adaptflight.scenarios.envelope import ground_contact
from adaptflight.signals import MotorLoss
from adaptflight.sim import simulate
from adaptflight.validate import integer, one_of

__all__ = [
    "FAIL_TILT_DEG",
    "SAFETY_FAMILIES",
    "SafetyFamily",
    "safety_campaign",
    "safety_markdown",
    "safety_rows",
]

#: A run fails beyond this tilt error after the fault, deg (or when it crashes).
FAIL_TILT_DEG = 30.0


@dataclass(frozen=True)
class SafetyFamily:
    """A fault family: the scenario changes and the per-run size ``(lo, hi)`` drawn uniformly
    (``None``: the size is fixed by the changes)."""

    name: str
    changes: dict
    size: tuple[float, float] | None = None
    unit: str = ""
    what: str = ""


SAFETY_FAMILIES = (
    SafetyFamily(
        "gyro_stuck", {"sensor_fault": "gyro_stuck"}, None, "", "the roll gyro holds its value"
    ),
    SafetyFamily(
        "gyro_bias", {"sensor_fault": "gyro_bias"}, (0.05, 0.5), "rad/s", "a roll-gyro bias jump"
    ),
    SafetyFamily(
        "gyro_scale", {"sensor_fault": "gyro_scale"}, (0.3, 3.0), "x", "a roll-gyro scale error"
    ),
    SafetyFamily(
        "gyro_dropout",
        {"sensor_fault": "gyro_dropout"},
        (0.02, 0.3),
        "s per 0.5 s",
        "roll-gyro dropout bursts",
    ),
    SafetyFamily(
        "attitude_drift",
        {"sensor_fault": "attitude_drift"},
        (0.01, 0.1),
        "rad/s",
        "the roll estimate drifts (estimator divergence)",
    ),
    SafetyFamily(
        "design_mismatch",
        {"design_b_factor": 3.0, "fault": "motor_loss"},
        None,
        "",
        "the design assumes 3x the input gain; 30 % motor loss",
    ),
    SafetyFamily(
        "delay",
        {"fault": "motor_loss"},
        (0.0, 60.0),
        "ticks",
        "extra command delay; 30 % motor loss",
    ),
    SafetyFamily(
        "loss_beyond",
        {"fault": "motor_loss"},
        (0.4, 0.8),
        "",
        "motor-1 thrust loss beyond the authority",
    ),
    SafetyFamily("motor_loss", {"fault": "motor_loss"}, None, "", "30 % motor-1 thrust loss"),
    SafetyFamily("payload", {"fault": "payload"}, None, "", "0.5 kg payload 5 cm ahead"),
    SafetyFamily(
        "nominal", {"sensors": True}, None, "", "no fault; the x500's IMU noise and estimator"
    ),
)
_BY_NAME = {f.name: f for f in SAFETY_FAMILIES}


def _loop(sc: AutopilotScenario, fam: SafetyFamily, sizes, vehicles):
    loop = autopilot_loop(sc, **vehicles)
    if fam.size is None:
        return loop
    if fam.name == "delay":
        delay = np.round(sizes).astype(int)
        return replace(loop, command=replace(loop.command, extra_delay_samples=delay))
    if fam.name == "loss_beyond":
        return replace(loop, events=(MotorLoss(time=sc.t_fault, motor=sc.motor, fraction=sizes),))
    # a sensor fault of per-run size: the controller's FaultedSensors takes the array
    from adaptflight.controllers.sensor_faults import FaultedSensors

    ctrl = loop.controller
    inner = getattr(ctrl, "controller", None)
    if not isinstance(inner, FaultedSensors):
        raise ParameterError(describe("family", "a sensor fault of the scenario", fam.name))
    fault = sensor_fault_of(sc, value=sizes)
    return replace(loop, controller=replace(ctrl, controller=replace(inner, faults=(fault,))))


def _variant(sc: AutopilotScenario, fam: SafetyFamily, sizes, vehicles) -> dict:
    """Per run: failed, the peak tilt error after the fault (deg), the first trip after the
    fault (s from it, on the 100 Hz log; NaN: none) and the number of trips (a trip during a
    ramp-in counts once with the disengagement it interrupts)."""
    loop = _loop(sc, fam, sizes, vehicles)
    n = len(sizes)
    every = max(1, sc.rate // 100)  # a 100 Hz log: bounded memory for large batches
    log = ("y", "attitude_ref", "u") + (("ra_mode",) if sc.assurance else ())
    res = ground_contact(simulate(loop, sim_config(sc, log_every=every, log=log), n_runs=n))
    tilt = np.array([autopilot_metrics(sc, res, i)["max_tilt_error_deg"] for i in range(n)])
    ok = np.asarray(res.status) == "ok"
    failed = ~ok | ~(np.nan_to_num(tilt, nan=np.inf) <= FAIL_TILT_DEG)
    first = np.full(n, np.nan)
    trips = np.zeros(n, int)
    if sc.assurance:  # a trip leaves MODE_ENGAGED / MODE_RAMP_IN for MODE_RAMP_OUT
        mode = np.nan_to_num(res["ra_mode"][:, :, 0], nan=-1.0)
        out = (mode == MODE_RAMP_OUT) | (mode == MODE_DISENGAGED) | (mode == MODE_LATCHED)
        start = out[:, 1:] & ~out[:, :-1]
        start = np.concatenate([out[:, :1], start], axis=1)
        trips = start.sum(axis=1)
        after = res.t >= sc.t_fault - 1e-9
        for i in range(n):
            k = np.nonzero(start[i] & after)[0]
            if k.size:
                first[i] = res.t[k[0]] - sc.t_fault
    return {"failed": failed, "tilt": tilt, "first_trip": first, "trips": trips}


#: Wall time per 10 s flight of the safety table, s, measured on a 2-core machine in batches of
#: 1000 (ArduPilot: 77,000 flights in about 15 min; PX4: in about 40 min): the estimate printed
#: before a campaign starts.
FLIGHT_SECONDS = {"ardupilot": 0.012, "px4": 0.031}


def safety_campaign(autopilot: str, families=None, schemes=("l1", "l1pwc", "mrac"),
                    n_runs: int = 100, seed: int = 0, progress=None,
                    sample_vehicles: bool = True) -> dict:  # fmt: skip
    """Per family: the sizes and, per scheme, the three variants' per-run results (and the
    baseline's once); the same vehicles, winds and sizes for every variant. The vehicles are
    sampled within the vehicle file's uncertainty, or all nominal (``sample_vehicles`` False:
    the runs then differ by their turbulence streams and fault sizes)."""
    integer("n_runs", n_runs, lo=1, hi=100_000)
    augmenting = ("l1", "l1pwc", "mrac")
    if not (isinstance(schemes, tuple | list) and schemes
            and all(s in augmenting for s in schemes)):  # fmt: skip
        raise ParameterError(
            describe("schemes", f"a non-empty selection of {augmenting} (the baseline always "
                     "flies)", schemes)
        )  # fmt: skip
    if not isinstance(sample_vehicles, bool):
        raise ParameterError(describe("sample_vehicles", "True or False", sample_vehicles))
    integer("seed", seed, lo=0, hi=2**63 - 1)
    one_of("autopilot", autopilot, AUTOPILOTS)
    names = [f.name for f in SAFETY_FAMILIES] if families is None else list(families)
    if not names:
        raise ParameterError(
            describe("families", f"a non-empty selection of {tuple(_BY_NAME)}", families)
        )
    for name in names:
        if name not in _BY_NAME:
            raise ParameterError(describe("families", f"names of {tuple(_BY_NAME)}", name))
    if progress:  # the work, said before it starts
        flights = len(names) * (1 + 2 * len(schemes)) * n_runs
        minutes = flights * FLIGHT_SECONDS[autopilot] / 60
        progress(f"{autopilot}: {flights} flights ({len(names)} families x "
                 f"{1 + 2 * len(schemes)} variants x {n_runs} runs), about {minutes:.0f} min "
                 "on a 2-core machine")  # fmt: skip
    out = {}
    for j, name in enumerate(names):
        fam = _BY_NAME[name]
        rng = np.random.default_rng([seed, j])
        base = AutopilotScenario(autopilot=autopilot, scheme="baseline", wind="turbulence",
                                 **{"fault": "none", **fam.changes})  # fmt: skip
        vehicles = base.vehicle_model.sample(n_runs, rng) if sample_vehicles else {}
        sizes = (np.full(n_runs, np.nan) if fam.size is None
                 else rng.uniform(*fam.size, n_runs))  # fmt: skip
        if fam.name == "delay":
            sizes = np.round(sizes)
        if progress:
            progress(f"{autopilot} {name}: baseline")
        row = {"family": fam, "sizes": sizes, "baseline": _variant(base, fam, sizes, vehicles)}
        for s in schemes:
            for asr in (False, True):
                if progress:
                    progress(f"{autopilot} {name}: {s}{' + monitors' if asr else ''}")
                sc = base.with_(scheme=s, assurance=asr)
                row[(s, asr)] = _variant(sc, fam, sizes, vehicles)
        out[name] = row
    return out


def safety_rows(campaign: dict, t_flight: float = 10.0) -> list[dict]:
    """The table's rows: per family and scheme, the failure rates of the baseline, the
    augmentation and the monitored augmentation; their mean peak tilt errors; the runs where
    the monitored one is worse than the baseline (fails where it survives, or > 1.1x its peak
    tilt); the benefit kept (the reduction of the mean peak tilt error the monitors keep); the
    median time to disengage after the fault; disengagements per simulated hour."""
    rows = []
    for name, row in campaign.items():
        b = row["baseline"]
        n = b["failed"].size
        for key in [k for k in row if isinstance(k, tuple) and not k[1]]:
            s = key[0]
            a, m = row[(s, False)], row[(s, True)]
            tilt_b = np.where(b["failed"], np.nan, b["tilt"])
            tilt_a = np.where(a["failed"], np.nan, a["tilt"])
            tilt_m = np.where(m["failed"], np.nan, m["tilt"])
            both = ~b["failed"] & ~m["failed"]
            worse = (m["failed"] & ~b["failed"]) | (both & (m["tilt"] > 1.1 * b["tilt"]))
            mb, ma, mm = (float(np.nanmean(v)) if np.isfinite(v).any() else np.nan
                          for v in (tilt_b, tilt_a, tilt_m))  # fmt: skip
            gain_a, gain_m = mb - ma, mb - mm
            kept = gain_m / gain_a if np.isfinite(gain_a) and gain_a > 0 else np.nan
            rows.append({
                "family": name, "scheme": s, "runs": n,
                "fail_baseline": float(b["failed"].mean()), "fail_aug": float(a["failed"].mean()),
                "fail_monitored": float(m["failed"].mean()),
                "tilt_baseline": mb, "tilt_aug": ma, "tilt_monitored": mm,
                "worse_than_baseline": float(worse.mean()),
                "benefit_kept": float(kept),
                "disengage_median_s": (float(np.nanmedian(m["first_trip"]))
                                       if np.isfinite(m["first_trip"]).any() else np.nan),
                "disengaged_share": float(np.isfinite(m["first_trip"]).mean()),
                "trips_per_hour": float(m["trips"].sum() / (n * t_flight / 3600.0)),
            })  # fmt: skip
    return rows


def _pct(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{100 * v:.1f}"


def _num(v: float, fmt: str = ".3g") -> str:
    return "-" if not np.isfinite(v) else format(v, fmt)


def safety_markdown(rows: list[dict], autopilot: str) -> str:
    """The table of :func:`safety_rows` as Markdown (failure rates in %, tilt in deg)."""
    head = (
        f"| {autopilot} family | scheme | runs | fail % base / aug / mon | mean peak tilt (deg) "
        "base / aug / mon | mon worse than base % | benefit kept | median s to disengage | "
        "disengaged % | trips per hour |\n|---|---|---|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {r['family']} | {r['scheme']} | {r['runs']} | {_pct(r['fail_baseline'])} / "
        f"{_pct(r['fail_aug'])} / {_pct(r['fail_monitored'])} | {_num(r['tilt_baseline'])} / "
        f"{_num(r['tilt_aug'])} / {_num(r['tilt_monitored'])} | "
        f"{_pct(r['worse_than_baseline'])} | {_num(r['benefit_kept'], '.2f')} | "
        f"{_num(r['disengage_median_s'], '.3f')} | {_pct(r['disengaged_share'])} | "
        f"{_num(r['trips_per_hour'], '.0f')} |\n"
        for r in rows
    )
    return head + body
