"""Parameter files and vehicle files (issue 12): the shipped files, the public PX4 ULogs of
``shared/data/ulog`` (pyulog's test logs), and broken copies, each break named in the error
(file, line, parameter, rule)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from logdata import LOGS as ALL_LOGS
from logdata import need_ulog

from adaptflight.io import (
    ParamFileError,
    VehicleFileError,
    ardupilot_baseline,
    load_vehicle,
    px4_baseline,
    read_params,
    read_ulog_params,
)
from adaptflight.scenarios.autopilot import params_file

LOGS = list(ALL_LOGS)


def _ulog(name: str) -> Path:
    return need_ulog(name)


def test_shipped_px4_params_map_onto_the_baseline():
    v = load_vehicle("x500")
    base, alloc, rep = px4_baseline(read_params(params_file("px4")), v)
    assert base.rate.rate == 1000 and base.attitude_divider == 4
    assert base.rate.p == (0.15, 0.15, 0.2) and base.attitude.p == (6.5, 6.5, 2.8)
    assert not rep.defaulted and not rep.from_vehicle  # every parameter from the file
    # CA_ROTOR geometry = the vehicle's: same torque per unit as the vehicle's own rotors
    assert alloc.rotors.xy == pytest.approx(v.rotors.xy)
    assert alloc.torque_per_unit[0] == pytest.approx(2 * math.sqrt(2) * 8.54858 * 0.174)
    assert base.hover_thrust == pytest.approx(v.hover_fraction, rel=1e-3)


def test_shipped_ardupilot_params_map_onto_the_baseline():
    v = load_vehicle("x500")
    base, mix, rep = ardupilot_baseline(read_params(params_file("ardupilot")), v)
    assert base.rate.rate == 400 and base.rate.p == (0.135, 0.135, 0.18)
    assert mix.expo == 1.0 and mix.yaw_headroom == pytest.approx(0.2)
    assert not rep.defaulted
    # ATC_ACCEL_R_MAX 110000 cdeg/s^2 -> 1100 deg/s^2
    assert base.attitude.accel_max[0] == pytest.approx(math.radians(1100.0))


@pytest.mark.parametrize("name", LOGS)
def test_ulog_initial_parameters_map(name):
    pf = read_ulog_params(_ulog(name))
    assert len(pf.values) > 400  # a full parameter set
    base, alloc, rep = px4_baseline(pf, load_vehicle("x500"), rate=1000)
    assert base.rate.p[0] == pytest.approx(pf.values["MC_ROLLRATE_P"])
    # logs before control allocation (no CA_ROTOR_COUNT) take the geometry from the vehicle
    assert ("rotor geometry" in rep.from_vehicle) == ("CA_ROTOR_COUNT" not in pf.values)


def test_px4_events_log_has_its_own_geometry():
    pf = read_ulog_params(_ulog("sample_px4_events.ulg"))
    _, alloc, _ = px4_baseline(pf, load_vehicle("x500"), rate=1000)
    assert alloc.rotors.xy[0, 0] == pytest.approx(pf.values["CA_ROTOR0_PX"])


def _broken(tmp_path, src: Path, old: str, new: str, suffix: str) -> Path:
    text = src.read_text()
    assert old in text, old
    p = tmp_path / f"broken{suffix}"
    p.write_text(text.replace(old, new, 1))
    return p


def _line_of(p: Path, needle: str) -> int:
    return next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if needle in ln)


@pytest.mark.parametrize(
    ("old", "new", "needle", "line_of"),
    [
        (
            "MC_ROLLRATE_P\t0.15",
            "MC_ROLLRATE_P\tabc",
            "MC_ROLLRATE_P must be a number",
            "MC_ROLLRATE_P\t",
        ),
        (
            "MC_ROLLRATE_P\t0.15",
            "MC_ROLLRATE_P\t0.9",
            "MC_ROLLRATE_P must be in [0.01, 0.5]",
            "MC_ROLLRATE_P\t",
        ),
        ("MC_ROLLRATE_P\t", "MC_ROLRATE_P\t", "did you mean MC_ROLLRATE_P", "MC_ROLRATE_P"),
        ("MC_PITCH_P\t", "MC_PITCH_X\t", "did you mean MC_PITCH_P", "MC_PITCH_X"),
        ("MC_AIRMODE\t0\t6", "MC_AIRMODE\t0.5\t6", "integer parameter", "MC_AIRMODE"),
        ("1\t1\tMC_YAW_P", "1\tMC_YAW_P", "5 fields", "1\tMC_YAW_P"),
        ("MC_YAW_WEIGHT", "MC_YAW_P", "set twice (first at line", "MC_YAW_P\t0.4"),
        ("CA_ROTOR_COUNT\t4", "CA_ROTOR_COUNT\t6", "CA_ROTOR_COUNT must match", "CA_ROTOR_COUNT"),
    ],
)
def test_broken_px4_params_are_named(tmp_path, old, new, needle, line_of):
    p = _broken(tmp_path, params_file("px4"), old, new, ".params")
    with pytest.raises(ParamFileError) as exc:
        px4_baseline(read_params(p), load_vehicle("x500"))
    msg = str(exc.value)
    assert needle in msg and str(p) in msg
    if line_of is not None:  # a defect on a line names the line
        assert f"{p}:{_line_of(p, line_of)}:" in msg


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        ("ATC_RAT_RLL_P,0.135", "ATC_RAT_RLL_P,x", "ATC_RAT_RLL_P must be a number"),
        ("MOT_SPIN_MAX,0.95", "MOT_SPIN_MAX,0.5", "MOT_SPIN_MAX must be in [0.9, 1]"),
        ("ATC_RAT_PIT_IMAX", "ATC_RAT_PIT_IMAZ", "did you mean ATC_RAT_PIT_IMAX"),
        ("FRAME_CLASS,1", "FRAME_CLASS,2", "FRAME_CLASS must match"),
        ("MOT_THST_EXPO,1", "MOT_THST_EXPO 1 2", "NAME,VALUE"),
        ("ATC_ANG_YAW_P,4.5", "ATC_ANG_YAWP,4.5", "did you mean ATC_ANG_YAW_P"),
    ],
)
def test_broken_ardupilot_params_are_named(tmp_path, old, new, needle):
    p = _broken(tmp_path, params_file("ardupilot"), old, new, ".param")
    with pytest.raises(ParamFileError) as exc:
        ardupilot_baseline(read_params(p), load_vehicle("x500"))
    assert needle in str(exc.value) and str(p) in str(exc.value)


def test_unreadable_and_wrong_kind_files(tmp_path):
    with pytest.raises(ParamFileError, match="no such file"):
        read_params(tmp_path / "none.params")
    with pytest.raises(ParamFileError, match="extension"):
        read_params(tmp_path / "x.txt")
    bad = tmp_path / "bin.param"
    bad.write_bytes(b"\x00\x01")
    with pytest.raises(ParamFileError, match="binary"):
        read_params(bad)
    with pytest.raises(ParamFileError, match="PX4 parameter file is needed"):
        px4_baseline(read_params(params_file("ardupilot")), load_vehicle("x500"))
    junk = tmp_path / "junk.ulg"
    junk.write_bytes(b"not a ulog at all" * 10)
    with pytest.raises(ParamFileError, match="not a readable ULog"):
        read_params(junk)


def test_shipped_vehicles_and_their_sources():
    x = load_vehicle("x500")
    # PX4-gazebo-models x500: 2 kg, Ixx 0.0217, motorConstant 8.54858e-06, maxRotVelocity 1000
    assert x.mass == 2.0 and x.inertia[0] == pytest.approx(0.02166666666666667)
    assert x.thrust_max == pytest.approx(8.54858) and x.n_rotors == 4
    assert {"mass", "inertia", "positions", "motors"} <= set(x.sources)
    t = load_vehicle("thesis")
    assert t.params.arm == pytest.approx(0.28) and t.inertia == (0.035, 0.035, 0.05)


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (("mass = 2.0", "mass = -2.0"), "body.mass must be a number > 0"),
        (("directions = [1, 1, -1, -1]", "directions = [1, 1, 2, -1]"), "directions"),
        (("omega_max = 1000.0", "omega_max = 100.0"), "more thrust than the weight"),
        (("[uncertainty]", "[uncertainty]\nspeed = 0.1"), "speed is not a known field"),
        (("k_thrust = 8.54858e-06", 'k_thrust = "big"'), "rotors.k_thrust must be a number"),
    ],
)
def test_broken_vehicle_files_are_named(tmp_path, edit, needle):
    from importlib import resources

    src = resources.files("adaptflight").joinpath("data/vehicles/x500.toml").read_text()
    assert edit[0] in src
    p = tmp_path / "v.toml"
    p.write_text(src.replace(edit[0], edit[1], 1))
    with pytest.raises(VehicleFileError) as exc:
        load_vehicle(p)
    assert needle in str(exc.value) and str(p) in str(exc.value)


def test_vehicle_sample_is_within_its_ranges():
    v = load_vehicle("x500")
    s = v.sample(500, np.random.default_rng(0))
    assert np.all(np.abs(s["mass"] / v.mass - 1) <= 0.1)
    assert s["inertia"].shape == (500, 3) and np.all(np.abs(s["inertia"] / v.inertia - 1) <= 0.15)


def test_degenerate_rotor_geometry_is_refused_naming_the_file_and_fields(tmp_path):
    # every hub at the centre: no roll or pitch authority (the allocator would invert a rank-2
    # matrix); the parameter file and the CA_ROTORi fields are named
    text = params_file("px4").read_text()
    for i in range(4):
        for k in ("PX", "PY"):
            text = re.sub(rf"(CA_ROTOR{i}_{k}\t)[-0-9.e]+", r"\g<1>0.0", text)
    p = tmp_path / "flat.params"
    p.write_text(text)
    with pytest.raises(ParamFileError) as exc:
        px4_baseline(read_params(p), load_vehicle("x500"))
    msg = str(exc.value)
    assert str(p) in msg and "CA_ROTORi_PX/PY/KM" in msg and "rank 2" in msg


@pytest.mark.parametrize(
    "positions, directions, rank",
    [
        (((0.0, 0.0),) * 4, (1, -1, 1, -1), 2),  # one point: thrust and yaw only
        (((0.2, 0.0), (-0.2, 0.0), (0.1, 0.0), (-0.1, 0.0)), (1, -1, 1, -1), 3),  # one line
        (((0.2, 0.2), (-0.2, -0.2), (0.2, -0.2), (-0.2, 0.2)), (1, 1, 1, 1), 3),  # no yaw
    ],
)
def test_rotor_geometry_needs_four_independent_axes(positions, directions, rank):
    from adaptflight.errors import ParameterError
    from adaptflight.vehicle import RotorGeometry, px4_quad_x

    with pytest.raises(ParameterError, match=f"rank 4; this one has rank {rank}"):
        RotorGeometry(positions=positions, directions=directions)
    assert px4_quad_x(0.25).n_rotors == 4  # a real frame passes
