"""Signals: reference shapes (step, pulse wave, sum of sines), the prefilter, event schedules."""

from adaptflight.signals.events import (
    DisturbanceStep,
    Event,
    MotorLoss,
    MotorStuck,
    ParameterChange,
    PayloadAttach,
    PayloadRelease,
    event_ticks,
)
from adaptflight.signals.references import PulseWave, Step, SumOfSines, prefilter, prefilter_ss

__all__ = [
    "DisturbanceStep",
    "Event",
    "MotorLoss",
    "MotorStuck",
    "ParameterChange",
    "PayloadAttach",
    "PayloadRelease",
    "PulseWave",
    "Step",
    "SumOfSines",
    "event_ticks",
    "prefilter",
    "prefilter_ss",
]
