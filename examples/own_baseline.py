"""Augmenting your own baseline: a PD designed elsewhere, given only as a function of (r, y).

The plant is a second-order rate axis x = [angle, rate] with a 40 % input-gain loss and an
unmodelled damping term. The baseline is opaque (a plain function); the augmentation sees its
output u_b and the measured state only, never its gains, and never changes it.
"""

import numpy as np

from adaptflight.controllers import Augmented, AugmentedMRAC
from adaptflight.laws import AdaptiveLaw, IntervalProjection
from adaptflight.plants import LTIPlant
from adaptflight.signals import PulseWave
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

A = np.array([[0.0, 1.0], [0.0, -1.0]])  # nominal model the augmentation is designed on
B = np.array([[0.0], [4.0]])


class OpaquePD:
    """A black box: the augmentation only ever calls step()."""

    n_outputs = 1

    def init(self, n_runs):
        return {}

    def step(self, state, t, r, y):
        return state, 2.0 * (r - y[:, :1]) - 0.6 * y[:, 1:2], {}


def run(controller, plant):
    loop = Loop(plant=plant, controller=controller, reference=PulseWave(period=8.0),
                command=CommandPath(delay_samples=0))  # fmt: skip
    return simulate(loop, SimConfig(t_end=24.0, controller_rate=200, plant_rate=200))


nominal = LTIPlant(A=A, B=B, C=np.eye(2))
damaged = LTIPlant(A=A, B=B, C=np.eye(2), Lambda=0.6, theta=[0.0, -0.4])
adaptive = AugmentedMRAC(
    A=A,  # the nominal plant: fed with u_b, the observer reproduces the nominal closed loop
    B=B,
    L=-5.0 * np.eye(2),
    theta_law=AdaptiveLaw(gamma=20.0, projection=IntervalProjection(low=-2.0, high=2.0)),
    lambda_law=AdaptiveLaw(gamma=5.0, projection=IntervalProjection(low=-2.0, high=0.0)),
    ts=1 / 200,
)
ref = run(OpaquePD(), nominal)["y"][0, :, 0]
alone = run(OpaquePD(), damaged)["y"][0, :, 0]
aug = run(Augmented(baseline=OpaquePD(), adaptive=adaptive), damaged)
err_alone = np.abs(alone - ref)[-800:].max()
err_aug = np.abs(aug["y"][0, :, 0] - ref)[-800:].max()
print(
    f"last 4 s, max |angle - nominal response|: baseline alone {err_alone:.4f}, "
    f"augmented {err_aug:.4f}"
)
print(
    "final estimates: theta", aug["theta"][0, -1].round(3), "lambda", aug["lambda"][0, -1].round(3)
)
assert err_aug < err_alone
