"""Adaptive backstepping with tuning functions (thesis Sec. 6.7, issue 17 item 4), on the
standard second-order strict-feedback example x1' = x2 + theta x1^2, x2' = u."""

from __future__ import annotations

import numpy as np
import pytest

from adaptflight.controllers import AdaptiveBackstepping
from adaptflight.errors import DimensionError, ParameterError
from adaptflight.plants import NonlinearPlant
from adaptflight.signals import Step
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

THETA = 1.5  # true parameter, unknown to the controller


def _f(x, u, d):
    with np.errstate(over="ignore", invalid="ignore"):  # a run may escape (the engine flags it)
        return np.stack([x[:, 1] + THETA * x[:, 0] ** 2, u[:, 0]], axis=1)


def _ctrl(**kw):
    return AdaptiveBackstepping(
        phi=lambda x1: (x1**2)[:, None], dphi=lambda x1: (2 * x1)[:, None], **kw
    )


def _run(ctrl, x0=(0.5, 0.0), amplitude=1.0, t_end=10.0):
    loop = Loop(
        plant=NonlinearPlant(f=_f, n_states=2, n_inputs=1, x0=np.array(x0)),
        controller=ctrl,
        reference=Step(amplitude=amplitude),
        command=CommandPath(delay_samples=0),
    )
    return simulate(loop, SimConfig(t_end=t_end, controller_rate=1000, plant_rate=4000))


def test_lyapunov_function_decreases_and_bounds_hold():
    # V = z1^2/2 + z2^2/2 + theta~^2/(2 gamma) has V' = -c1 z1^2 - c2 z2^2 <= 0 (the design's
    # Lyapunov function): sampled at 1 kHz (forward-Euler laws) V may rise by the O(ts^2) step
    # error only (bound: 1e-3 V(0) per run); hence |z1| <= sqrt(2 V(0)) and
    # |theta_hat - theta| <= sqrt(2 gamma V(0)), and z1 -> 0
    gamma = 2.0
    res = _run(_ctrl(gamma=gamma))
    assert res.ok.all()
    z1, z2, th = res["z1"][0, :, 0], res["z2"][0, :, 0], res["theta_hat"][0, :, 0]
    V = 0.5 * z1**2 + 0.5 * z2**2 + (THETA - th) ** 2 / (2 * gamma)
    V0 = V[0]
    assert np.max(np.diff(V)) <= 1e-3 * V0
    assert V[-1] < 0.5 * V0
    assert np.abs(z1).max() <= np.sqrt(2 * V0) * (1 + 1e-3)
    assert np.abs(th - THETA).max() <= np.sqrt(2 * gamma * V0) * (1 + 1e-3)
    assert abs(z1[-1]) < 1e-3  # tracking: the output follows the filtered step


def test_unknown_parameter_needs_the_adaptation():
    # the same design without adaptation (gamma -> 0, theta_hat = 0) cannot cancel theta x1^2,
    # which has a finite escape time: the run diverges (reported, never raised); with adaptation
    # it stays bounded and tracks
    frozen = _run(_ctrl(gamma=1e-12))
    adaptive = _run(_ctrl(gamma=2.0))
    assert not frozen.ok.all() and frozen.status[0] in ("diverged", "nonfinite")
    assert adaptive.ok.all() and abs(adaptive["z1"][0, -1, 0]) < 1e-3


def test_validation():
    with pytest.raises(ParameterError, match="b must be nonzero"):
        _ctrl(b=0.0)
    with pytest.raises(ParameterError, match="c1 must be"):
        _ctrl(c1=-1.0)
    with pytest.raises(DimensionError, match="theta0"):
        _ctrl(theta0=[0.0, 1.0])
    with pytest.raises(ParameterError, match="gamma must be positive definite"):
        _ctrl(gamma=-1.0)
