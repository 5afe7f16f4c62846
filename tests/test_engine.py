"""Engine semantics (issue 3 "Must show"): ZOH exactness, RK4 order, delay lines, batching,
divergence handling, seeded noise, rate validation."""

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.signal import cont2discrete

from adaptflight.controllers.baseline import CascadeAxisController
from adaptflight.errors import ParameterError
from adaptflight.lti import DelayLine
from adaptflight.plants import LTIPlant
from adaptflight.plants._integrate import rk4_step
from adaptflight.plants.quadrotor import nominal_params
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.signals import DisturbanceStep, Step
from adaptflight.sim import (
    STATUS_DIVERGED,
    CommandPath,
    Loop,
    Measurement,
    SimConfig,
    simulate,
)


@dataclass(frozen=True)
class Sequence:
    """Open-loop test controller: u_k = seq[k] (ignores y)."""

    seq: np.ndarray
    ts: float = 0.01

    def init(self, n_runs):
        return {}

    def step(self, state, t, r, y):
        k = int(round(t / self.ts))
        return state, np.broadcast_to(self.seq[k], (r.shape[0], self.seq.shape[1])).copy(), {}


def _zero_ref(t):
    return np.zeros_like(t)


def test_zoh_plant_equals_cont2discrete():
    rng = np.random.default_rng(0)
    A = np.array([[-1.0, 2.0, 0.0], [-2.0, -1.0, 1.0], [0.0, 0.0, -3.0]])
    B = np.array([[0.0], [1.0], [0.5]])
    C = np.eye(3)
    n = 300
    u = rng.normal(size=(n, 1))
    plant = LTIPlant(A=A, B=B, C=C, E=np.zeros((3, 1)), x0=[1.0, 0.0, -1.0])
    res = simulate(
        Loop(
            plant=plant,
            controller=Sequence(u),
            reference=_zero_ref,
            command=CommandPath(delay_samples=0),
        ),
        SimConfig(t_end=n * 0.01),
    )
    Ad, Bd, *_ = cont2discrete((A, B, C, np.zeros((3, 1))), 0.01, method="zoh")
    x = np.array([1.0, 0.0, -1.0])
    ref = []
    for k in range(n):
        ref.append(x)
        x = Ad @ x + Bd @ u[k]
    np.testing.assert_allclose(res["x"][0], np.array(ref), rtol=0, atol=1e-10)


def test_rk4_is_fourth_order():
    # x' = -x^2 + sin(t) written autonomously as [x, t]; reference by a 16x finer step.
    def f(z):
        return np.stack([-(z[:, 0] ** 2) + np.sin(z[:, 1]), np.ones(z.shape[0])], axis=1)

    def solve(h, T=2.0):
        z = np.array([[1.0, 0.0]])
        for _ in range(int(round(T / h))):
            z = rk4_step(f, z, h)
        return z[0, 0]

    ref = solve(0.1 / 64)
    e1, e2 = abs(solve(0.1) - ref), abs(solve(0.05) - ref)
    assert e1 / e2 == pytest.approx(16.0, rel=0.15)  # order 4: halving h divides the error by 2^4


def test_delay_line_exact():
    dl = DelayLine(3, 2)
    st = dl.init(4)
    outs = []
    for k in range(8):
        st, y = dl.step(st, np.full((4, 2), float(k + 1)))
        outs.append(y[0, 0])
    assert outs == [0, 0, 0, 1, 2, 3, 4, 5]


def test_command_delay_in_engine():
    u = np.arange(50, dtype=float)[:, None]
    plant = LTIPlant(A=[[-1.0]], B=[[1.0]], C=[[1.0]])
    for n in (0, 1, 3):
        res = simulate(
            Loop(
                plant=plant,
                controller=Sequence(u),
                reference=_zero_ref,
                command=CommandPath(delay_samples=n),
            ),
            SimConfig(t_end=0.5),
        )
        ua = res["u_applied"][0, :, 0]
        np.testing.assert_array_equal(ua[n:], u[: 50 - n, 0])
        np.testing.assert_array_equal(ua[:n], 0.0)


def _pitch_loop(inertia, noise=0.0, damping=None):
    plant = PitchAxisPlant(params=nominal_params(), inertia=inertia, damping=damping)
    return Loop(
        plant=plant,
        controller=CascadeAxisController(u_sat=None),
        reference=Step(amplitude=0.2),
        measurement=Measurement(noise_std=noise),
        events=(DisturbanceStep(time=1.0, value=-0.05),),
    )


def test_batched_equals_loop_of_singles_with_noise():
    inertias = np.array([0.03, 0.032, 0.035, 0.038, 0.04])
    cfg = SimConfig(t_end=3.0)
    batch = simulate(_pitch_loop(inertias, noise=1e-3), cfg, n_runs=5, seed=123)
    for i, inertia in enumerate(inertias):
        single = simulate(_pitch_loop(inertia, noise=1e-3), cfg, seed=123, run_ids=[i])
        for name in ("x", "u", "y_meas"):
            np.testing.assert_allclose(batch[name][i], single[name][0], rtol=1e-12, atol=1e-15)
    # different streams really differ
    assert not np.allclose(batch["y_meas"][0] - batch["y"][0], batch["y_meas"][1] - batch["y"][1])


def test_diverging_run_is_flagged_and_others_unchanged():
    # run 1 has strong negative damping with no saturation -> it diverges
    damping = np.array([-0.046, 40.0, -0.03])
    cfg = SimConfig(t_end=5.0, divergence_limit=1e3)
    batch = simulate(_pitch_loop(0.035, damping=damping), cfg, n_runs=3)
    assert list(batch.status) == ["ok", STATUS_DIVERGED, "ok"]
    assert 0 < batch.failed_at[1] < 5.0
    assert np.all(np.isfinite(batch["x"]))  # frozen, not NaN
    for i in (0, 2):
        single = simulate(_pitch_loop(0.035, damping=damping[i]), cfg)
        np.testing.assert_allclose(batch["x"][i], single["x"][0], rtol=1e-12)


def test_logging_decimation_and_selection():
    cfg = SimConfig(t_end=2.0, log_every=10, log=("y",))
    res = simulate(_pitch_loop(0.035), cfg)
    assert set(res.signals) == {"y"}
    assert res["y"].shape == (1, 20, 2)
    np.testing.assert_allclose(res.t, np.arange(20) * 0.1)
    full = simulate(_pitch_loop(0.035), SimConfig(t_end=2.0))
    np.testing.assert_array_equal(res["y"][0], full["y"][0, ::10])


def test_measurement_delay_and_noise_level():
    cfg = SimConfig(t_end=20.0)
    res = simulate(_pitch_loop(0.035, noise=0.01), cfg, seed=7)
    n = res["y_meas"] - res["y"]
    assert np.std(n) == pytest.approx(0.01, rel=0.05)  # 4000 samples: ~1 % standard error
    loop = Loop(
        plant=LTIPlant(A=[[-1.0]], B=[[1.0]], C=[[1.0]], x0=[1.0]),
        controller=Sequence(np.zeros((100, 1))),
        reference=_zero_ref,
        measurement=Measurement(delay_samples=2),
    )
    r2 = simulate(loop, SimConfig(t_end=1.0))
    np.testing.assert_array_equal(r2["y_meas"][0, 2:, 0], r2["y"][0, :-2, 0])
    assert r2.metadata["seed"] is None  # no noise, no seed drawn


def test_rates_and_times_rejected():
    with pytest.raises(ParameterError, match="plant_rate must be a multiple of controller_rate"):
        SimConfig(t_end=1.0, controller_rate=300, plant_rate=1000)
    with pytest.raises(ParameterError, match="controller_rate must be a positive integer"):
        SimConfig(t_end=1.0, controller_rate=100.5)
    with pytest.raises(ParameterError, match="t_end must be a whole number"):
        SimConfig(t_end=1.005)
    with pytest.raises(ParameterError, match="DisturbanceStep.time must be a multiple"):
        loop = _pitch_loop(0.035)
        simulate(
            Loop(
                plant=loop.plant,
                controller=loop.controller,
                reference=loop.reference,
                events=(DisturbanceStep(time=0.015, value=1.0),),
            ),
            SimConfig(t_end=1.0),
        )
    with pytest.raises(ParameterError, match="delay_samples must be an integer >= 0"):
        CommandPath(delay_samples=-1)
    with pytest.raises(ParameterError, match="time must be before the end of the run"):
        simulate(_pitch_loop(0.035), SimConfig(t_end=1.0))
    with pytest.raises(ParameterError, match="n_runs must be an integer >= 1"):
        simulate(_pitch_loop(0.035), SimConfig(t_end=1.0), n_runs=0)


def test_result_plot(tmp_path):
    res = simulate(_pitch_loop(0.035), SimConfig(t_end=2.0))
    axes = res.plot(("y", "u"))
    assert len(axes) == 2
    axes[0].figure.savefig(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 1000


def test_matched_uncertainty_plant_linear_and_nonlinear_paths_agree():
    # psi(x) = x given as a callable takes the RK4 path; it must match the exact linear path
    # (RK4 at 2 kHz on a 10 rad/s system: ~1e-10)
    A = np.array([[-0.8060, 1.0], [-9.1486, -4.59]])  # DC-8, Eq. (9.34)
    B = np.array([[-0.04], [-4.59]])
    theta = np.array([-2.0, -0.5])
    u = np.sin(np.arange(200) * 0.05)[:, None]
    cfg = SimConfig(t_end=2.0)
    lin = LTIPlant(A=A, B=B, C=np.eye(2), Lambda=0.8, theta=theta)
    nonlin = LTIPlant(A=A, B=B, C=np.eye(2), Lambda=0.8, theta=theta, psi=lambda x: x)
    ra, rb = (
        simulate(
            Loop(
                plant=p,
                controller=Sequence(u),
                reference=_zero_ref,
                command=CommandPath(delay_samples=0),
            ),
            cfg,
        )
        for p in (lin, nonlin)
    )
    np.testing.assert_allclose(ra["x"], rb["x"], atol=1e-10)


def test_held_controller_is_the_same_sampled_data_loop():
    # a 100 Hz loop simulated at 200 Hz with the controller held over its period (and the
    # computation delay doubled in ticks) is the same loop: identical samples (round-off only)
    import math

    from adaptflight.controllers.baseline import CascadeAxisController
    from adaptflight.plants.quadrotor import worst_case_params
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.signals import Step
    from adaptflight.sim import CommandPath, HeldController, Loop, SimConfig, simulate

    c = CascadeAxisController(u_sat=None)
    loop = Loop(
        plant=PitchAxisPlant(params=worst_case_params()),
        controller=c,
        reference=Step(amplitude=math.radians(10)),
    )
    a = simulate(loop, SimConfig(t_end=2.0))
    b = simulate(
        Loop(
            plant=loop.plant,
            controller=HeldController(c, 2),
            reference=loop.reference,
            command=CommandPath(delay_samples=2),
        ),
        SimConfig(t_end=2.0, controller_rate=200),
    )
    assert np.abs(a["y"][0] - b["y"][0, ::2]).max() < 1e-12
