"""Frozen-estimate analysis of the sampled loop (issue 13, item 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.analysis.frozen import frozen_at
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.pitch import vehicle
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.signals import Step
from adaptflight.sim import CommandPath, Loop, SimConfig


def _loop(scheme: str, case: str, extra: int = 0) -> Loop:
    # the Table 13.12 procedure: a 10-deg step, no prefilter, extra ticks of command delay
    return Loop(
        plant=PitchAxisPlant(params=vehicle(case)),
        controller=pitch_controller(PitchDesign(scheme=scheme), prefilter=False),
        reference=Step(amplitude=math.radians(10.0)),
        command=CommandPath(delay_samples=1, extra_delay_samples=extra),
    )


@pytest.mark.parametrize(("case", "lo"), [("nominal", 0.075), ("worst", 0.045)])
def test_frozen_baseline_margin_equals_the_simulated_one(case, lo):
    # two independent methods on the same sampled LTI loop: the simulated time-delay margin of
    # the cascade at 5 ms candidates (0.075 / 0.045 s, docs/reproduction.md) brackets the true
    # margin in [m, m + 5 ms); the frozen loop's delay margin (exact, L(e^{jw ts})) must lie there
    f = frozen_at(_loop("baseline", case), SimConfig(t_end=40.0))
    assert f.stable
    assert lo <= f.margins.delay_margin < lo + 0.005
    # and the stability of the loop with an added delay agrees with the margin
    assert frozen_at(_loop("baseline", "nominal", 6), SimConfig(t_end=40.0)).stable
    assert not frozen_at(_loop("baseline", "nominal", 8), SimConfig(t_end=40.0)).stable


def test_pwc_has_no_estimate_to_freeze():
    # the L1 piecewise-constant law is linear in e and h: frozen = the adaptive loop linearised
    cfg = SimConfig(t_end=40.0)
    fz = frozen_at(_loop("l1pwc", "worst"), cfg)
    fa = frozen_at(_loop("l1pwc", "worst"), cfg, freeze_estimates=False)
    assert np.allclose(np.sort(np.abs(fz.poles)), np.sort(np.abs(fa.poles)), atol=1e-9)
    assert fz.margins.delay_margin == pytest.approx(fa.margins.delay_margin, rel=1e-9)


@pytest.mark.parametrize("case", ["nominal", "worst"])
def test_mrac_margin_frozen_vs_adaptive(case):
    # Table 13.12 disagreement, measured (docs/reproduction.md): under the step the estimates
    # hardly move, so the frozen loop has the baseline's margin (within 2 %); the loop
    # linearised with the laws as dynamics has a larger one. Neither is near the thesis's
    # 0.03 / 0.01 s.
    cfg = SimConfig(t_end=40.0)
    base = frozen_at(_loop("baseline", case), cfg).margins.delay_margin
    fz = frozen_at(_loop("mrac", case), cfg)
    fa = frozen_at(_loop("mrac", case), cfg, freeze_estimates=False)
    assert fz.margins.delay_margin == pytest.approx(base, rel=0.02)
    assert fa.margins.delay_margin > fz.margins.delay_margin
    assert min(fz.margins.delay_margin, fa.margins.delay_margin) > 0.04
