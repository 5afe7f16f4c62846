"""Plants: LTI and aircraft models, the quadrotor, uncertainty."""

from adaptflight.plants.actuator import ActuatorLimits
from adaptflight.plants.aircraft import ShortPeriod, dc8_short_period
from adaptflight.plants.lti_plant import LTIPlant
from adaptflight.plants.nonlinear import NonlinearPlant
from adaptflight.plants.uncertainty import (
    EtaBounds,
    UncertaintyModel,
    eta_bounds,
    mrac_parameter_bounds,
    ratio_moments,
)

__all__ = [
    "ActuatorLimits",
    "EtaBounds",
    "LTIPlant",
    "NonlinearPlant",
    "ShortPeriod",
    "UncertaintyModel",
    "dc8_short_period",
    "eta_bounds",
    "mrac_parameter_bounds",
    "ratio_moments",
]
