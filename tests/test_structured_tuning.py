"""Structured H-infinity tuning of the baseline cascade (issue 17, item 5; thesis Sec. 12.2).

The thesis tuned its PID/PD gains (Tables 12.2, 12.3) by H-infinity design (its ref. [24])
without giving the weights; ``thesis_weights`` infers them from the thesis's own loops
(docs/reproduction.md, "Structured tuning of the baseline", has the measured gains beside
Tables 12.2-12.5).
"""

import numpy as np
import pytest

from adaptflight.analysis.structured_tuning import (
    performance_weight,
    robustness_weight,
    thesis_weights,
    tune_axis,
)
from adaptflight.controllers.baseline.gains import THESIS_INNER_GAINS
from adaptflight.errors import ParameterError
from adaptflight.lti import as_tf_siso
from adaptflight.plants.quadrotor import nominal_params

P = nominal_params()


def _mag(tf, w):
    n, d = as_tf_siso(tf)
    return abs(np.polyval(n, 1j * w) / np.polyval(d, 1j * w))


def test_weight_asymptotes():
    # analytic: |W_S(0)| = 1/low, |W_S(j inf)| = 1/peak; |W_T(0)| = 1/peak, |W_T(j inf)| = 1/high
    ws = performance_weight(5.0, peak=2.0, low=1e-3)
    assert _mag(ws, 1e-9) == pytest.approx(1e3, rel=1e-6)
    assert _mag(ws, 1e9) == pytest.approx(0.5, rel=1e-6)
    wt = robustness_weight(50.0, peak=2.0, high=1e-2)
    assert _mag(wt, 1e-9) == pytest.approx(0.5, rel=1e-6)
    assert _mag(wt, 1e9) == pytest.approx(100.0, rel=1e-6)
    # the inferred performance bandwidth is the thesis loop's integrator gain, 6.61 rad/s on y
    # (K_I K / |K A| = 0.304 * 28.57 / 1.32, the motor's DC gain 1: spec part 4 Sec. 7.3)
    w_in, _ = thesis_weights(P, "y")
    n, d = as_tf_siso(w_in.w_s)
    assert n[-1] == pytest.approx(6.61, rel=2e-3)


@pytest.mark.parametrize(
    ("axis", "tol_i"),
    [("y", (1.1, 1.4)), ("z", (1.3, 1.6))],  # factor bounds on (K_P, K_I) vs Table 12.2
)
def test_tuned_gains_meet_the_weights_and_land_near_the_thesis(axis, tol_i):
    # The tuned design meets every weighted bound (gamma < 1; measured y 0.817 / 0.691, z 0.682 /
    # 0.682 for the inner / outer loop), its inner K_P and K_I land within the stated factors of
    # Table 12.2 (measured ratios y 1.01, 1.28; z 1.13, 1.49) and it is stable with margins.
    r = tune_axis(P, axis)
    assert r.gamma_inner < 1.0 and r.gamma_outer < 1.0
    t = THESIS_INNER_GAINS[axis]
    for got, want, tol in ((r.inner.k_p, t.k_p, tol_i[0]), (r.inner.k_i, t.k_i, tol_i[1])):
        assert 1 / tol < got / want < tol
    assert r.margins_inner.phase_margin_deg > 60 and r.margins_inner.gain_margin > 2
    assert r.margins_outer.phase_margin_deg > 60 and r.margins_outer.gain_margin > 2
    if axis == "z":  # the yaw rate loop's crossover: Table 12.4's 2.65 rad/s within 15 %
        assert r.margins_inner.w_gc == pytest.approx(2.65, rel=0.15)


def test_tuning_validates():
    with pytest.raises(ParameterError, match="axis must be one of"):
        tune_axis(P, "w")
    with pytest.raises(ParameterError, match="span must be in"):
        tune_axis(P, "y", span=0.0)
