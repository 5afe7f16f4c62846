"""Signals: reference shapes (step, pulse wave, sum of sines) and the prefilter."""

from adaptflight.signals.references import PulseWave, Step, SumOfSines, prefilter

__all__ = ["PulseWave", "Step", "SumOfSines", "prefilter"]
