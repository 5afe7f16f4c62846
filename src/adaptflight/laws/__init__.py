"""The adaptive-control library: projection, the base adaptive law and its options, modifications,
adaptive gains (and, as they land, estimators, features, observers, hedging)."""

from adaptflight.laws.adaptive_law import AdaptiveLaw, CovarianceGain
from adaptflight.laws.modifications import (
    AdaptiveLoopRecovery,
    DeadZone,
    EModification,
    OptimalModification,
    SigmaModification,
)
from adaptflight.laws.projection import BallProjection, IntervalProjection

__all__ = [
    "AdaptiveLaw",
    "AdaptiveLoopRecovery",
    "BallProjection",
    "CovarianceGain",
    "DeadZone",
    "EModification",
    "IntervalProjection",
    "OptimalModification",
    "SigmaModification",
]
