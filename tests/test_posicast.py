"""Finite spectrum assignment and the adaptive Posicast controller (thesis Sec. 6.5)."""

from dataclasses import dataclass

import numpy as np
import pytest

from adaptflight.controllers import AdaptivePosicast, FiniteSpectrumAssignment
from adaptflight.errors import ParameterError
from adaptflight.plants import LTIPlant
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate

A, B, N = 0.5, 2.0, 10  # unstable plant x' = a x + b u(t - 0.1 s)
PLANT = LTIPlant(A=[[A]], B=[[B]], C=[[1.0]], x0=[0.3])


def test_fsa_predictor_and_delay_free_loop():
    fsa = FiniteSpectrumAssignment(a=A, b=B, K_x=2.0, K_r=1.5, delay_samples=N)
    res = simulate(
        Loop(
            plant=PLANT,
            controller=fsa,
            reference=np.ones_like,
            command=CommandPath(delay_samples=N),
        ),
        SimConfig(t_end=5.0),
    )
    x = res["x"][0, :, 0]
    # (a) the sampled (6.93) is the exact state T ahead (exact ZOH), spec Sec. 6.16 test (a)
    np.testing.assert_allclose(res["x_pred"][0, :-N, 0], x[N:], atol=1e-12)

    # (b) after the first T, the loop is the delay-free loop u = -K_x x + K_r r shifted by T
    @dataclass(frozen=True)
    class StateFeedback:
        n_outputs = 1

        def init(self, n_runs):
            return {}

        def step(self, state, t, r, y):
            return state, -2.0 * y + 1.5 * r, {}

    free = simulate(
        Loop(
            plant=LTIPlant(A=[[A]], B=[[B]], C=[[1.0]], x0=[x[N]]),
            controller=StateFeedback(),
            reference=np.ones_like,
            command=CommandPath(delay_samples=0),
        ),
        SimConfig(t_end=5.0 - N * 0.01),
    )
    np.testing.assert_allclose(x[N:], free["x"][0, :, 0], rtol=1e-10, atol=1e-12)
    # steady state of the predicted loop: K_r b/(b K_x - a) (Eq. (6.94) with a - b K_x < 0)
    assert x[-1] == pytest.approx(1.5 * B / (B * 2.0 - A), rel=1e-6)
    with pytest.raises(ParameterError, match="a - b K_x must be < 0"):
        FiniteSpectrumAssignment(a=1.0, b=1.0, K_x=0.5, K_r=1.0, delay_samples=3)


def test_adaptive_posicast_bounded_tracking():
    # spec Sec. 6.16 test (c): a, b unknown, T within the design delay: e stays bounded
    apc = AdaptivePosicast(a_m=-2.0, b_m=2.0, b_sign=1, gammas=(5.0, 5.0, 5.0), delay_samples=N)
    res = simulate(
        Loop(
            plant=PLANT,
            controller=apc,
            reference=lambda t: np.sign(np.sin(0.3 * t)),
            command=CommandPath(delay_samples=N),
        ),
        SimConfig(t_end=100.0),
    )
    e = res["e"][0, :, 0]
    assert res.ok.all() and np.abs(e).max() < 1.5 and np.abs(e[-2000:]).max() < 0.1
    check_controller(apc, 1)
    check_controller(FiniteSpectrumAssignment(a=A, b=B, K_x=2.0, K_r=1.5, delay_samples=N), 1)
