"""Quadrotor plant: parameters (and, as they land, rigid body, mixer, motors, faults)."""

from adaptflight.plants.quadrotor.params import (
    QuadrotorParams,
    nominal_params,
    worst_case_params,
)

__all__ = ["QuadrotorParams", "nominal_params", "worst_case_params"]
