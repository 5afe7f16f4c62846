"""The compiled tick loop of the full vehicle (issue 15): the same loop as the generic numpy
path, to round-off, on every covered variant of FS1 (Sec. 13.4), and an honest refusal of
what it does not cover."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor import Quadrotor6DOF, nominal_params
from adaptflight.scenarios.full_vehicle import FullVehicleScenario, full_vehicle_loop
from adaptflight.signals import DisturbanceStep
from adaptflight.sim import SimConfig, simulate
from adaptflight.sim.fused_six_dof import six_dof_plan

pytest.importorskip("numba")


def _both(loop, t_end, n_runs=1, seed=3, **cfg):
    out = {}
    for engine in ("numpy", "auto"):
        c = SimConfig(t_end=t_end, plant_rate=1000, engine=engine, **cfg)
        out[engine] = simulate(loop, c, n_runs=n_runs, seed=seed)
    return out["numpy"], out["auto"]


def _assert_same(a, b, tol=1e-12):
    """Same signals in the same order, status and failure times; each signal to ``tol`` of its
    range, up to each run's failure (the delay lines keep counting in the engine after it)."""
    assert b.metadata["engine"] == "compiled" and "engine" not in a.metadata
    assert list(b.signals) == list(a.signals)
    assert list(b.status) == list(a.status)
    np.testing.assert_array_equal(np.isnan(b.failed_at), np.isnan(a.failed_at))
    np.testing.assert_allclose(b.failed_at, a.failed_at, rtol=0, atol=1e-12)
    upto = np.where(np.isnan(a.failed_at), np.inf, a.failed_at)
    for k in a.signals:
        assert a[k].shape == b[k].shape, k
        for i in range(a.n_runs):
            rows = a.t < upto[i] - 1e-9
            scale = max(1.0, float(np.max(np.abs(a[k][i, rows]))))
            assert np.max(np.abs(a[k][i, rows] - b[k][i, rows])) <= tol * scale, (k, i)


VARIANTS = {
    "baseline": dict(adaptive=False),
    "l1": dict(),
    "l1-2-substeps": dict(law_substeps=2),
    "mrac": dict(scheme="mrac"),
    "l1pwc": dict(scheme="l1pwc"),
    "noise": dict(noise=True),
    "payload": dict(payload_mass=0.3),
    "motor-2-loss-80": dict(motor=2, loss=0.8),
}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_fs1_variants_same_on_both_paths(name):
    # FS1 shortened to 3 s with the fault at 1 s; the compiled loop and the generic path run the
    # same equations in a different order: every logged signal to 1e-12 of its range
    sc = FullVehicleScenario(t_loss=1.0, t_end=3.0, **VARIANTS[name])
    a, b = _both(full_vehicle_loop(sc), sc.t_end)
    assert a.ok.all()
    _assert_same(a, b)


def test_batch_with_per_run_delays_plant_and_a_diverging_run():
    # three runs in one batch: per-run command delays (1, 3, 6 ticks) and masses, engage window,
    # saturation, decimated and selected logs; run 2 gets a 1e12 N m roll moment at 1 s and
    # diverges: same status and failure time on both paths, the others unaffected
    sc = FullVehicleScenario(t_loss=1.5, t_end=2.5)
    base = full_vehicle_loop(sc)
    ctrl = dataclasses.replace(base.controller, engage=(0.5, 2.0))
    plant = Quadrotor6DOF(params=nominal_params(), mass=[1.5, 1.6, 1.4])
    loop = dataclasses.replace(
        base, controller=ctrl, plant=plant,
        command=dataclasses.replace(base.command, saturation=40.0,
                                    extra_delay_samples=np.array([0, 2, 5])),
        events=(*base.events, DisturbanceStep(time=1.0, channel=0, value=[0.0, 0.0, 1e12])),
    )  # fmt: skip
    a, b = _both(loop, sc.t_end, n_runs=3, log_every=3, log=("y", "u_applied", "u_a", "e"))
    assert list(a.status) == ["ok", "ok", "diverged"]
    _assert_same(a, b)
    assert list(b.signals) == ["y", "u_applied", "e", "u_a"]


def test_hex_vehicle_with_speed_limits():
    from adaptflight.vehicle.geometry import hex_x

    sc = FullVehicleScenario(t_loss=1.0, t_end=2.0)
    p = nominal_params()
    plant = Quadrotor6DOF(params=p, rotors=hex_x(p.arm), omega_max=900.0)
    loop = full_vehicle_loop(sc, plant=plant)
    a, b = _both(loop, sc.t_end)
    _assert_same(a, b)


def test_uncovered_loops_run_generic_and_name_the_reason():
    from adaptflight.signals.events import MotorStuck
    from adaptflight.signals.wind import WindStep
    from adaptflight.sim.metrics import OnlineAbsMax

    sc = FullVehicleScenario(t_loss=1.0, t_end=2.0)
    loop = full_vehicle_loop(sc)
    assert isinstance(six_dof_plan(loop), dict)
    windy = dataclasses.replace(
        loop, plant=Quadrotor6DOF(params=nominal_params(), wind=WindStep(time=1.0, speed=2.0))
    )
    assert six_dof_plan(windy).reason == "the plant has a wind model"
    stuck = dataclasses.replace(loop, events=(MotorStuck(time=1.0, motor=1),))
    assert "MotorStuck" in six_dof_plan(stuck).reason
    sensed = full_vehicle_loop(dataclasses.replace(sc, sensors=True))
    assert "PositionController" in six_dof_plan(sensed).reason
    obs = OnlineAbsMax(name="e_max", signal="e", n=1)
    assert six_dof_plan(loop, metrics=(obs,)).reason == "online metrics are requested"
    # 'compiled' refuses naming the reason; 'auto' runs it on the generic path
    with pytest.raises(ParameterError, match="wind model"):
        simulate(windy, SimConfig(t_end=1.5, plant_rate=1000, engine="compiled"))
    res = simulate(windy, SimConfig(t_end=1.5, plant_rate=1000))
    assert "engine" not in res.metadata and res.metadata["compiled_parts"] == 1


@pytest.mark.parametrize("adaptive", [False, True])
def test_controller_periods_kept_at_another_engine_rate(adaptive):
    # the FS1 cascade (its PIDs at 0.01 s) run by a 200 Hz engine: the position, angle and rate
    # PIDs integrate with their own period on both paths (the compiled loop used the engine's
    # tick before); every signal to 1e-12 of its range
    sc = FullVehicleScenario(t_loss=1.0, t_end=2.0, adaptive=adaptive)
    a, b = _both(full_vehicle_loop(sc), sc.t_end, controller_rate=200)
    assert a.ok.all()
    _assert_same(a, b)
