"""Baseline controllers: PID with anti-windup, cascaded attitude control, backstepping."""

from adaptflight.controllers.baseline.gains import (
    THESIS_INNER_GAINS,
    THESIS_OUTER_GAINS,
    PIDGains,
)

__all__ = ["THESIS_INNER_GAINS", "THESIS_OUTER_GAINS", "PIDGains"]
