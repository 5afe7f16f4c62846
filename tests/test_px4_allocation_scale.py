"""PX4's allocation normalisation, as ``ControlAllocationPseudoInverse`` has it (PX4 main, read
2026): the scale of roll and pitch is ``sqrt(|col|^2 / (m / 2))`` over the ``m`` actuators with a
non-zero entry (the larger of the two), yaw its largest entry, thrust ``sum |col| / m``; and
after an actuator failure the scale is *not* recomputed (``updatePseudoInverse`` skips
``updateControlAllocationMatrixScale`` once ``_had_actuator_failure``): the failed matrix's
pseudo-inverse is normalised by the healthy scale. The expected values are computed here from
those rules, with numpy's pseudo-inverse (PX4's ``geninv``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.controllers.baseline.px4 import PX4Allocator
from adaptflight.vehicle.geometry import hex_x, px4_quad_x


def _effectiveness(rotors, ct=6.5, km=0.05):
    xy = rotors.xy
    ct = np.full(len(xy), ct)
    k = km * rotors.spin
    return np.stack([-ct * xy[:, 1], ct * xy[:, 0], ct * k, 0 * ct, 0 * ct, -ct], axis=0)


def _px4_scale(mix):
    rp = []
    for col in (0, 1):
        m = np.sum(np.abs(mix[:, col]) > 1e-3)
        rp.append(math.sqrt(np.sum(mix[:, col] ** 2) / (m / 2)))
    m = np.sum(np.abs(mix[:, 5]) > np.finfo(np.float32).eps)
    return max(rp), mix[:, 2].max(), np.abs(mix[:, 5]).sum() / m


@pytest.mark.parametrize("rotors", [px4_quad_x(0.25), hex_x(0.3)], ids=["quad", "hex"])
def test_the_healthy_scale(rotors):
    a = PX4Allocator(rotors=rotors)
    rp, yaw, z = _px4_scale(np.linalg.pinv(_effectiveness(rotors)))
    assert a.scale[0] == pytest.approx(rp, rel=1e-12) and a.scale[1] == a.scale[0]
    assert a.scale[2] == pytest.approx(yaw, rel=1e-12)
    assert a.scale[5] == pytest.approx(z, rel=1e-12)


def test_a_failed_motor_keeps_the_healthy_scale():
    rotors = hex_x(0.3)
    healthy, failed = PX4Allocator(rotors=rotors), PX4Allocator(rotors=rotors, failed=(1,))
    np.testing.assert_array_equal(failed.scale, healthy.scale)
    E = _effectiveness(rotors)
    E[:, 0] = 0.0
    mix = np.linalg.pinv(E) / healthy.scale
    mix[np.abs(mix) < 1e-3] = 0.0
    np.testing.assert_allclose(failed.mix, mix, rtol=1e-12, atol=1e-15)
    assert not failed.mix[0].any()  # the failed motor gets no command
    # what the old rule (the scale recomputed over all n motors) would have given differs
    rp_all_n = math.sqrt(np.sum(np.linalg.pinv(E)[:, 0] ** 2) / (6 / 2))
    assert rp_all_n != pytest.approx(healthy.scale[0], rel=1e-3)
