"""A simulated flight written as each autopilot's log, read back by the same readers as a real
log, replayed and identified: the end-to-end proof that the replay path works on a flying log.

The known plant, per axis, is the rate-axis model the identification fits, from the x500's own
numbers: ``omega' = p omega + K u(t - d)`` discretised exactly at the log rate (zero-order
hold), with ``K`` the design gain of the replay (torque per unit / inertia, rad/s^2 per unit),
``p = -8, -9, -4`` 1/s and ``d = 2`` ticks, driven by a PRBS torque setpoint with measurement
noise. The identification must recover ``K``, ``p`` and ``d`` within 1.5 x its own 95 %
intervals (the tolerance of tests/test_autopilot_cases.py's known-axis test), and trust its fit.
Each log is also read by an independent reader (pyulog, pymavlink) to the logged precision.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.io.log_writers import Flight, write_dataflash, write_ulog
from adaptflight.io.params import read_params
from adaptflight.scenarios.autopilot import (
    AutopilotScenario,
    load_replay_design,
    params_file,
    replay_log,
)

POLES, DELAY = (-8.0, -9.0, -4.0), 2


def _flight(autopilot: str, rate: int) -> tuple[Flight, np.ndarray]:
    sc = AutopilotScenario(autopilot=autopilot)
    v = sc.vehicle_model
    gains = np.array([float(sc.torque_per_unit[k]) / v.inertia[k] for k in range(3)])
    rng = np.random.default_rng(7)
    n, T = 12 * rate, 1.0 / rate
    # PRBS: +-0.02 of full scale, held for 4 ticks; 1 s on the ground first (armed, landed)
    u = np.repeat(rng.choice([-0.02, 0.02], size=(n // 4 + 1, 3)), 4, axis=0)[:n]
    w = np.zeros((n, 3))
    for ax in range(3):
        a = math.exp(POLES[ax] * T)
        b = gains[ax] * (a - 1) / POLES[ax]
        for k in range(DELAY, n - 1):
            w[k + 1, ax] = a * w[k, ax] + b * u[k - DELAY, ax] + 2e-4 * rng.standard_normal()
    t = np.arange(n) * T
    landed = t < 1.0
    u[landed] = 0.0
    w[landed] = 0.0
    thrust = np.where(landed, 0.05, 0.5)
    params = read_params(params_file(autopilot)).values
    return Flight(t=t, rates=w, torque_sp=u, thrust=thrust, landed=landed, params=params), gains


@pytest.mark.parametrize(
    ("autopilot", "suffix", "rate"), [("px4", ".ulg", 250), ("ardupilot", ".bin", 400)]
)
def test_simulated_flight_round_trip_recovers_the_plant(tmp_path, autopilot, suffix, rate):
    flight, gains = _flight(autopilot, rate)
    log = tmp_path / f"sim{suffix}"
    (write_ulog if suffix == ".ulg" else write_dataflash)(log, flight)
    design = tmp_path / "d.toml"
    design.write_text(f'scheme = "l1"\nautopilot = "{autopilot}"\nvehicle = "x500"\n')
    out = replay_log(log, load_replay_design(design))
    # the parameters came back from the log itself: the same design gain as the shipped file's
    np.testing.assert_allclose(out["design_gain"], gains, rtol=1e-6)
    seg = out["segment"]
    assert seg["start_s"] == pytest.approx(1.0, abs=2.0 / rate)  # the ground second is cut
    assert np.all(np.isfinite(out["replay"].u_a))
    for ax, fit in enumerate(out["fits"]):
        assert fit.trustworthy, fit.reason
        assert fit.delay_ticks == DELAY
        assert abs(fit.gain - gains[ax]) < 1.5 * fit.gain_ci, (ax, fit.gain, gains[ax])
        assert abs(fit.pole - POLES[ax]) < 1.5 * fit.pole_ci, (ax, fit.pole)


def test_an_independent_reader_sees_the_same_signals(tmp_path):
    from pymavlink import DFReader
    from pyulog import ULog

    flight, _ = _flight("px4", 250)
    write_ulog(tmp_path / "a.ulg", flight)
    u = ULog(str(tmp_path / "a.ulg"))
    av = next(d for d in u.data_list if d.name == "vehicle_angular_velocity")
    np.testing.assert_allclose(av.data["xyz[1]"], flight.rates[:, 1], atol=1e-6)
    assert not u.file_corruption and u.initial_parameters["MC_ROLLRATE_P"] == pytest.approx(0.15)
    f2, _ = _flight("ardupilot", 400)
    write_dataflash(tmp_path / "b.bin", f2)
    r = DFReader.DFReader_binary(str(tmp_path / "b.bin"), zero_time_base=False)
    try:
        first = r.recv_match(type="RATE")
        assert first.P == pytest.approx(math.degrees(f2.rates[0, 1]), abs=1e-4)
        while r.recv_match(type="PARM") is not None:
            pass
        assert r.params["ATC_RAT_RLL_P"] == pytest.approx(0.135)
    finally:
        r.close()


def test_a_flight_of_the_wrong_shape_is_refused_naming_the_field():
    # bad input: the writers' Flight names the field, the rule and what it was given
    from adaptflight.errors import ParameterError

    t = np.arange(5) * 0.01
    ok = dict(t=t, rates=np.zeros((5, 3)), torque_sp=np.zeros((5, 3)), thrust=np.zeros(5))
    Flight(**ok)  # the well-formed flight is accepted
    for bad, match in (
        (dict(t=t[::-1]), r"t must be at least 2 increasing times"),
        (dict(t=t[:1], rates=np.zeros((1, 3)), torque_sp=np.zeros((1, 3)), thrust=np.zeros(1)),
         r"t must be at least 2"),
        (dict(rates=np.zeros((5, 2))), r"rates must be shape \(5, 3\).*\(5, 2\)"),
        (dict(rates_sp=np.zeros((4, 3))), r"rates_sp must be shape \(5, 3\)"),
        (dict(thrust=np.zeros((5, 1))), r"thrust must be shape \(5,\)"),
    ):  # fmt: skip
        with pytest.raises(ParameterError, match=match):
            Flight(**{**ok, **bad})


def test_a_file_that_is_not_a_dataflash_log_is_refused(tmp_path):
    # bad input: a ULog, random bytes and a missing file are named and refused before any
    # reading (the header is checked first); a header with garbage after it is refused as
    # unreadable or as having no rate messages, never read half-way
    from adaptflight.io.dataflash import read_dataflash_params, read_dataflash_rate_log
    from adaptflight.io.files import ParamFileError

    ulog = tmp_path / "a.bin"
    ulog.write_bytes(b"ULog\x01\x12\x35" + bytes(64))
    noise = tmp_path / "b.bin"
    noise.write_bytes(np.random.default_rng(0).bytes(4096))
    for p in (ulog, noise):
        for read in (read_dataflash_params, read_dataflash_rate_log):
            with pytest.raises(ParamFileError, match=r"not an ArduPilot DataFlash log"):
                read(p)
    with pytest.raises(ParamFileError, match="no such file"):
        read_dataflash_params(tmp_path / "missing.bin")
    torn = tmp_path / "c.bin"
    torn.write_bytes(b"\xa3\x95\x80" + np.random.default_rng(1).bytes(2048))
    with pytest.raises(ParamFileError, match=r"c\.bin: (not a readable DataFlash log|"
                                             r"the DataFlash log has no parameters)"):  # fmt: skip
        read_dataflash_params(torn)
