"""Controllers: baselines, classical MRAC and L1, and the augmentation of a black-box baseline."""

from adaptflight.controllers.allocation import Allocated, augmentation_of, replace_augmentation
from adaptflight.controllers.augment import (
    ActuatorModel,
    Assurance,
    Augmented,
    AugmentedL1,
    AugmentedL1Actuator,
    AugmentedL1PiecewiseConstant,
    AugmentedMRAC,
    AugmentedMRACActuator,
    AxisWise,
    InputGuard,
    LinearBaseline,
)
from adaptflight.controllers.backstepping_adaptive import AdaptiveBackstepping
from adaptflight.controllers.concurrent import ConcurrentLearningMRAC
from adaptflight.controllers.guard import SlidingModeGuard
from adaptflight.controllers.l1 import L1InputGain
from adaptflight.controllers.l1_pwc import L1PiecewiseConstant
from adaptflight.controllers.mrac import (
    CompositeMRAC,
    DirectMRAC,
    IndirectMRAC,
    SplitIndirectMRAC,
)
from adaptflight.controllers.posicast import AdaptivePosicast, FiniteSpectrumAssignment
from adaptflight.controllers.qmod import QModificationMRAC

__all__ = [
    "ActuatorModel",
    "Assurance",
    "Allocated",
    "augmentation_of",
    "AdaptiveBackstepping",
    "AdaptivePosicast",
    "Augmented",
    "AugmentedL1",
    "AugmentedL1Actuator",
    "AugmentedL1PiecewiseConstant",
    "AugmentedMRAC",
    "AugmentedMRACActuator",
    "AxisWise",
    "CompositeMRAC",
    "ConcurrentLearningMRAC",
    "DirectMRAC",
    "FiniteSpectrumAssignment",
    "IndirectMRAC",
    "InputGuard",
    "L1InputGain",
    "L1PiecewiseConstant",
    "LinearBaseline",
    "QModificationMRAC",
    "replace_augmentation",
    "SlidingModeGuard",
    "SplitIndirectMRAC",
]
