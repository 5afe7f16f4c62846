"""Baseline controllers: PID with anti-windup, cascaded attitude control, backstepping."""

from adaptflight.controllers.baseline.cascade import CascadeAxisController
from adaptflight.controllers.baseline.gains import (
    THESIS_INNER_GAINS,
    THESIS_OUTER_GAINS,
    PIDGains,
)
from adaptflight.controllers.baseline.pid import DiscretePID

__all__ = [
    "THESIS_INNER_GAINS",
    "THESIS_OUTER_GAINS",
    "CascadeAxisController",
    "DiscretePID",
    "PIDGains",
]
