"""Every parameter of a user's file is accounted for (``io.params.MappingReport``).

The documented behaviour (``adaptflight.io.params`` docstring): a parameter the mapping uses is
range-checked and taken from the file; one the file does not set comes from the firmware
defaults of the stated version and is listed; a real parameter the model does not use is listed
as read but not modelled, with a warning where its value changes the controller; a name outside
the modelled loops is listed as such; an unknown name of a modelled family is refused with the
nearest known name. The files here are shaped as the users' files are: an ArduPilot
``Tools/Frame_params`` delta (new ``ATC_ACC_*_MAX`` spelling, in deg/s^2, a harmonic notch, an
autotuned angle gain beyond its documented range), a PX4 airframe file (``param set-default``).
Expected values are the firmware's defaults (``AC_AttitudeControl_Multi.h``,
``mc_rate_control_params.yaml``) and the unit conversion 1 deg/s^2 = 100 cdeg/s^2.
"""

from __future__ import annotations

import math

import pytest

from adaptflight.io import load_vehicle
from adaptflight.io.params import (
    ParamFileError,
    ardupilot_baseline,
    px4_baseline,
    read_params,
)

FRAME_DELTA = """\
ATC_ACC_P_MAX    1650.5
ATC_ACC_R_MAX    1760.25
ATC_ACC_Y_MAX    360
ATC_ANG_PIT_P    21.5
ATC_ANG_RLL_P    26.25
ATC_ANG_YAW_P    8.5
ATC_RAT_PIT_D    0.0052
ATC_RAT_PIT_I    0.147
ATC_RAT_PIT_P    0.147
ATC_RAT_RLL_I    0.126
ATC_RAT_RLL_P    0.126
INS_HNTCH_ENABLE 1
INS_HNTCH_FREQ   80
MOT_BAT_VOLT_MAX 16.8
MOT_SPIN_MIN     0.09
MOT_THST_HOVER   0.29
PSC_D_ACC_P      0.03
SERVO_DSHOT_ESC  2
TKOFF_RPM_MIN    1000
"""

AIRFRAME = """\
#!/bin/sh
# @name adaptflight test x500 (an airframe file's shape)
. ${R}etc/init.d/rc.mc_defaults
PX4_SIMULATOR=${PX4_SIMULATOR:=gz}
param set-default SIM_GZ_EN 1
param set-default CA_AIRFRAME 0
param set-default CA_ROTOR_COUNT 4
param set-default CA_ROTOR0_PX 0.13
param set-default CA_ROTOR0_PY 0.22
param set-default CA_ROTOR0_KM 0.05
param set-default CA_ROTOR1_PX -0.13
param set-default CA_ROTOR1_PY -0.20
param set-default CA_ROTOR1_KM 0.05
param set-default CA_ROTOR2_PX 0.13
param set-default CA_ROTOR2_PY -0.22
param set-default CA_ROTOR2_KM -0.05
param set-default CA_ROTOR3_PX -0.13
param set-default CA_ROTOR3_PY 0.20
param set-default CA_ROTOR3_KM -0.05
param set-default MC_ROLLRATE_P 0.14
param set-default MC_PITCHRATE_P 0.14
param set-default MPC_THR_HOVER 0.60
param set-default NAV_DLL_ACT 2
"""


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_ardupilot_frame_delta_is_merged_and_listed(tmp_path):
    pf = read_params(_write(tmp_path, "Holybro-like.param", FRAME_DELTA))
    base, _, rep = ardupilot_baseline(pf, load_vehicle("x500"))
    # merged: the file's values where it sets them, the Copter defaults elsewhere
    assert base.rate.p == (0.126, 0.147, 0.18)  # yaw P: the default 0.18
    assert rep.defaults["ATC_RAT_YAW_P"] == 0.18 and rep.defaults["FRAME_CLASS"] == 1
    assert "ATC_RAT_RLL_P" in rep.from_file and "ATC_RAT_RLL_P" not in rep.defaults
    # the new spelling is read as the old parameter: 1760.25 deg/s^2 = 176025 cdeg/s^2
    assert rep.from_file["ATC_ACCEL_R_MAX"] == pytest.approx(176025.0)
    assert base.attitude.accel_max[0] == pytest.approx(math.radians(1760.25))
    # not modelled, with the reason; the notch and the unset rate feed-forward (Copter default 1)
    # are warned; the gyro filter takes its default (20 Hz, modelled); the autotuned angle gain is
    # flown with a warning
    assert rep.not_modelled["MOT_BAT_VOLT_MAX"][0] == 16.8
    assert "PSC_D_ACC_P" in rep.not_modelled
    text = "\n".join(rep.warnings)
    assert "INS_HNTCH_ENABLE = 1" in text and "notch" in text
    assert rep.defaults["INS_GYRO_FILTER"] == 20.0 and base.rate.gyro_filter == 20.0
    assert "ATC_RATE_FF_ENAB (not set; the default 1)" in text
    assert "ATC_ANG_RLL_P = 26.25 is outside its documented range [3, 12]" in text
    assert base.attitude.p[0] == 26.25
    assert set(rep.outside) == {"SERVO_DSHOT_ESC", "TKOFF_RPM_MIN"}
    # every line of the file is in exactly one place of the report
    placed = set(rep.from_file) | set(rep.not_modelled) | set(rep.outside)
    names = {ln.split()[0] for ln in FRAME_DELTA.splitlines()}
    assert names - placed == {f"ATC_ACC_{a}_MAX" for a in "RPY"} - placed
    assert {"ATC_ACC_R_MAX", "ATC_ACC_P_MAX", "ATC_ACC_Y_MAX"} <= set(rep.not_modelled)


def test_px4_airframe_file_is_merged_and_listed(tmp_path):
    pf = read_params(_write(tmp_path, "4001_test_x500", AIRFRAME))
    assert pf.values["MC_ROLLRATE_P"] == 0.14 and pf.lines["MC_ROLLRATE_P"] == 20
    base, alloc, rep = px4_baseline(pf, load_vehicle("x500"))
    assert base.rate.p == (0.14, 0.14, 0.2)  # yaw: mc_rate_control_params.yaml's 0.2
    assert rep.defaults["MC_YAWRATE_P"] == 0.2 and rep.defaults["MC_ROLL_P"] == 4.0
    # the version's defaults: IMU_DGYRO_CUTOFF 20 Hz from 1.16, 30 Hz before
    assert rep.defaults["IMU_DGYRO_CUTOFF"] == 20.0
    _, _, old = px4_baseline(pf, load_vehicle("x500"), firmware="1.15")
    assert old.defaults["IMU_DGYRO_CUTOFF"] == 30.0 and old.firmware == "PX4 1.15"
    assert alloc.rotors.xy[0, 0] == pytest.approx(0.13)
    assert "CA_AIRFRAME" in rep.not_modelled and "MPC_THR_HOVER" in rep.from_file
    assert set(rep.outside) == {"SIM_GZ_EN", "NAV_DLL_ACT"}
    with pytest.raises(ParamFileError, match="firmware"):
        px4_baseline(pf, load_vehicle("x500"), firmware="latest")


def test_both_ardupilot_spellings(tmp_path):
    both = "ATC_ACCEL_R_MAX,110000\nATC_ACC_R_MAX,1100\n"
    _, _, rep = ardupilot_baseline(read_params(_write(tmp_path, "b.param", both)),
                                   load_vehicle("x500"))  # fmt: skip
    assert rep.from_file["ATC_ACCEL_R_MAX"] == 110000.0
    clash = "ATC_ACCEL_R_MAX,110000\nATC_ACC_R_MAX,1500\n"
    with pytest.raises(ParamFileError, match="two firmware spellings"):
        ardupilot_baseline(read_params(_write(tmp_path, "c.param", clash)), load_vehicle("x500"))


@pytest.mark.parametrize(("kind", "line", "needle"), [
    ("px4", "1\t1\tMC_FOOBAR_XYZ\t1\t9", "MC_FOOBAR_XYZ is not a parameter of the loops"),
    ("px4", "1\t1\tMC_ROLLRATE_PP\t0.1\t9", "did you mean MC_ROLLRATE_P"),
    ("ardupilot", "ATC_RAT_RLL_PP,0.1", "did you mean ATC_RAT_RLL_P"),
    ("ardupilot", "MOT_FOO,1", "MOT_FOO is not a parameter of the loops"),
])  # fmt: skip
def test_unknown_parameter_is_refused(tmp_path, kind, line, needle):
    name = "u.params" if kind == "px4" else "u.param"
    p = _write(tmp_path, name, line + "\n")
    build = px4_baseline if kind == "px4" else ardupilot_baseline
    with pytest.raises(ParamFileError) as exc:
        build(read_params(p), load_vehicle("x500"))
    assert needle in str(exc.value) and f"{p}:1:" in str(exc.value)


def test_rate_feed_forward_enabled_is_warned(tmp_path):
    _, _, rep = ardupilot_baseline(read_params(_write(tmp_path, "f.param", "ATC_RATE_FF_ENAB,1\n")),
                                   load_vehicle("x500"))  # fmt: skip
    assert rep.not_modelled["ATC_RATE_FF_ENAB"][0] == 1.0
    assert any(w.startswith("ATC_RATE_FF_ENAB = 1: ") and "shapes the attitude target" in w
               for w in rep.warnings)  # fmt: skip
    _, _, off = ardupilot_baseline(read_params(_write(tmp_path, "g.param", "ATC_RATE_FF_ENAB,0\n")),
                                   load_vehicle("x500"))  # fmt: skip
    assert not any("ATC_RATE_FF_ENAB" in w for w in off.warnings)


def test_gyro_cutoff_clamp_is_reported(tmp_path):
    line = "1\t1\tIMU_GYRO_CUTOFF\t300\t9\n1\t1\tIMU_GYRO_RATEMAX\t400\t6\n"
    base, _, rep = px4_baseline(read_params(_write(tmp_path, "c.params", line)),
                                load_vehicle("x500"))  # fmt: skip
    assert base.rate.gyro_cutoff == pytest.approx(180.0)
    assert any("IMU_GYRO_CUTOFF = 300 Hz is above 0.45 x the 400 Hz loop" in w
               for w in rep.warnings)  # fmt: skip


def test_report_as_dict_and_text(tmp_path):
    pf = read_params(_write(tmp_path, "Holybro-like.param", FRAME_DELTA))
    _, _, rep = ardupilot_baseline(pf, load_vehicle("x500"))
    d = rep.as_dict()
    assert d["firmware"] == "ArduCopter 4.6" and d["not_modelled"]["PSC_D_ACC_P"]["value"] == 0.03
    assert rep.describe().startswith(f"{len(rep.from_file)} parameters from the file")
