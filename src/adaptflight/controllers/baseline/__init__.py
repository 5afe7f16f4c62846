"""Baseline controllers: PID with anti-windup, cascaded attitude control, backstepping."""

from adaptflight.controllers.baseline.adapter import SingleAxis
from adaptflight.controllers.baseline.attitude3 import AttitudeCascade3, HoverController
from adaptflight.controllers.baseline.backstepping import BacksteppingAttitude
from adaptflight.controllers.baseline.cascade import CascadeAxisController
from adaptflight.controllers.baseline.gains import (
    THESIS_INNER_GAINS,
    THESIS_OUTER_GAINS,
    PIDGains,
)
from adaptflight.controllers.baseline.pid import DiscretePID
from adaptflight.controllers.baseline.position import PositionController, PositionLoops
from adaptflight.controllers.baseline.rate import RateController

__all__ = [
    "THESIS_INNER_GAINS",
    "THESIS_OUTER_GAINS",
    "AttitudeCascade3",
    "BacksteppingAttitude",
    "CascadeAxisController",
    "DiscretePID",
    "HoverController",
    "PIDGains",
    "PositionController",
    "PositionLoops",
    "RateController",
    "SingleAxis",
]
