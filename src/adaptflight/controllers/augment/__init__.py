"""Augmentation of a black-box baseline controller (thesis Part III, Ch. 8-9).

The adaptive part sits in parallel to an untouched baseline: it sees only the baseline's output
``u_b`` and the measured state ``x``, never the baseline's gains or states, and adds ``u_a``::

    u = u_b + u_a                                            (Ch. 8, Fig. 9.1)

:class:`Augmented` is the composition; :class:`AugmentedMRAC` the adaptive part of Ch. 9 with the
observer-like reference model; :class:`LinearBaseline` a transfer-function baseline
``u_b = R(s) (r - C x)`` discretised exactly (e.g. the DC-8 baseline of Sec. 9.5).
"""

from adaptflight.controllers.augment.assurance import Assurance
from adaptflight.controllers.augment.composition import (
    ActuatorModel,
    Augmented,
    AxisWise,
    LinearBaseline,
)
from adaptflight.controllers.augment.input_guard import InputGuard
from adaptflight.controllers.augment.l1 import AugmentedL1, AugmentedL1Actuator
from adaptflight.controllers.augment.l1_pwc import AugmentedL1PiecewiseConstant
from adaptflight.controllers.augment.mrac import AugmentedMRAC, AugmentedMRACActuator

__all__ = [
    "ActuatorModel",
    "Assurance",
    "Augmented",
    "AugmentedL1",
    "AugmentedL1Actuator",
    "AugmentedL1PiecewiseConstant",
    "AugmentedMRAC",
    "AugmentedMRACActuator",
    "AxisWise",
    "InputGuard",
    "LinearBaseline",
]
