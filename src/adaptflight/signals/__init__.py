"""Signals: reference shapes (step, pulse wave, sum of sines), the prefilter, event schedules."""

from adaptflight.signals.events import (
    DisturbanceStep,
    Event,
    MotorLoss,
    ParameterChange,
    event_ticks,
)
from adaptflight.signals.references import PulseWave, Step, SumOfSines, prefilter, prefilter_ss

__all__ = [
    "DisturbanceStep",
    "Event",
    "MotorLoss",
    "ParameterChange",
    "PulseWave",
    "Step",
    "SumOfSines",
    "event_ticks",
    "prefilter",
    "prefilter_ss",
]
