"""Sensor faults between the vehicle and its controller (controllers.sensor_faults), each kind
against its definition: ``stuck`` holds the onset value, ``bias`` adds, ``scale`` multiplies,
``drift`` adds ``value (t - time)``, ``dropout`` holds the last value for the first ``value`` s
of every ``period``; sizes per run; nothing before the onset or after the duration."""

from __future__ import annotations

import numpy as np
import pytest

from adaptflight.controllers.sensor_faults import FaultedSensors, SensorFault
from adaptflight.errors import ParameterError

TS = 0.01


class _Echo:
    """A controller that outputs what it measured on channel 0."""

    n_outputs = 1

    def init(self, n):
        return {}

    def step(self, st, t, r, y):
        return st, y[:, :1].copy(), {}


def _seen(fault, n=2, ticks=100):
    fs = FaultedSensors(controller=_Echo(), faults=(fault,))
    st = fs.init(n)
    out = []
    for k in range(ticks):
        t = k * TS
        y = np.tile([[np.sin(3 * t) + 2.0, 7.0]], (n, 1)) + np.arange(n)[:, None]
        st, u, _ = fs.step(st, t, None, y)
        out.append(u[:, 0])
    t = np.arange(ticks) * TS
    true = np.sin(3 * t)[:, None] + 2.0 + np.arange(n)[None, :]
    return t, np.array(out), true


def test_each_kind_is_its_definition():
    on = 0.3
    t, seen, true = _seen(SensorFault(kind="stuck", time=on, channels=(0,), duration=0.4))
    k0, k1 = round(on / TS), round((on + 0.4) / TS)
    np.testing.assert_array_equal(seen[:k0], true[:k0])
    np.testing.assert_array_equal(seen[k0:k1], np.broadcast_to(true[k0], seen[k0:k1].shape))
    np.testing.assert_array_equal(seen[k1:], true[k1:])  # the duration over: live again
    t, seen, true = _seen(SensorFault(kind="bias", time=on, channels=(0,), value=[0.1, -0.2]))
    np.testing.assert_allclose(seen[k0:] - true[k0:],
                               np.broadcast_to([0.1, -0.2], seen[k0:].shape))  # fmt: skip
    t, seen, true = _seen(SensorFault(kind="scale", time=on, channels=(0,), value=0.5))
    np.testing.assert_allclose(seen[k0:], 0.5 * true[k0:])
    t, seen, true = _seen(SensorFault(kind="drift", time=on, channels=(0,), value=2.0))
    np.testing.assert_allclose(seen[k0:] - true[k0:],
                               np.broadcast_to(2.0 * (t[k0:, None] - on), seen[k0:].shape),
                               atol=1e-12)  # fmt: skip
    t, seen, true = _seen(SensorFault(kind="dropout", time=on, channels=(0,), value=0.1,
                                      period=0.25))  # fmt: skip
    for k in range(k0, len(t)):
        phase = (t[k] - on) % 0.25
        if k == k0:  # the onset: the reading of this tick is the last one it delivers
            np.testing.assert_array_equal(seen[k], true[k])
        elif phase < 0.1 - 1e-9:
            np.testing.assert_array_equal(seen[k], seen[k - 1])  # held
        else:
            np.testing.assert_array_equal(seen[k], true[k])


def test_bad_faults_are_refused_naming_the_parameter():
    for kw, match in (
        (dict(kind="freeze", time=0.0, channels=(0,)), r"kind must be one of"),
        (dict(kind="bias", time=-1.0, channels=(0,)), r"time"),
        (dict(kind="bias", time=0.0, channels=()), r"channels"),
        (dict(kind="bias", time=0.0, channels=(0,), value=np.nan), r"value"),
        (dict(kind="dropout", time=0.0, channels=(0,), value=0.6, period=0.5), r"burst length"),
        (dict(kind="bias", time=0.0, channels=(0,), duration=0.0), r"duration"),
    ):
        with pytest.raises(ParameterError, match=match):
            SensorFault(**kw)
    fs = FaultedSensors(controller=_Echo(), faults=(SensorFault(kind="bias", time=0.0,
                                                                channels=(5,)),))  # fmt: skip
    with pytest.raises(ParameterError, match=r"SensorFault.channels must be below"):
        fs.step(fs.init(1), 0.0, None, np.zeros((1, 2)))
    with pytest.raises(ParameterError, match=r"faults must be a tuple of SensorFault"):
        FaultedSensors(controller=_Echo(), faults=[1])
