"""The adaptive-control library: projection, the base adaptive law and its options, modifications,
adaptive gains, memory terms, estimators, feature maps, observers."""

from adaptflight.laws.adaptive_law import AdaptiveLaw, CovarianceGain, KalmanGain, interval_law
from adaptflight.laws.derivative_free import DerivativeFreeLaw, pseudo_control_hedge
from adaptflight.laws.estimators import (
    GradientEstimator,
    MITRule,
    RecursiveLeastSquares,
    batch_least_squares,
)
from adaptflight.laws.features import ModulationFunction, RBFNetwork, SigmoidNN, rbf_default_width
from adaptflight.laws.hedging import ControlDeficiencyHedge, PseudoControlHedge
from adaptflight.laws.memory import (
    CentredDifference,
    ConcurrentLearning,
    KalmanSmoother,
    QModification,
    min_singular_value,
)
from adaptflight.laws.modifications import (
    AdaptiveLoopRecovery,
    DeadZone,
    EModification,
    KModification,
    OptimalModification,
    SigmaModification,
)
from adaptflight.laws.observers import DerivativeEstimator, LuenbergerObserver, signal_norm
from adaptflight.laws.projection import BallProjection, IntervalProjection

__all__ = [
    "interval_law",
    "AdaptiveLaw",
    "AdaptiveLoopRecovery",
    "BallProjection",
    "CentredDifference",
    "ConcurrentLearning",
    "ControlDeficiencyHedge",
    "CovarianceGain",
    "DeadZone",
    "DerivativeEstimator",
    "DerivativeFreeLaw",
    "EModification",
    "GradientEstimator",
    "IntervalProjection",
    "KalmanGain",
    "KalmanSmoother",
    "KModification",
    "LuenbergerObserver",
    "MITRule",
    "ModulationFunction",
    "OptimalModification",
    "PseudoControlHedge",
    "QModification",
    "RBFNetwork",
    "RecursiveLeastSquares",
    "SigmaModification",
    "SigmoidNN",
    "batch_least_squares",
    "min_singular_value",
    "pseudo_control_hedge",
    "rbf_default_width",
    "signal_norm",
]
