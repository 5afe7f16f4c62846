"""Plants: LTI and aircraft models, the quadrotor, uncertainty."""

from adaptflight.plants.aircraft import ShortPeriod, dc8_short_period

__all__ = ["ShortPeriod", "dc8_short_period"]
