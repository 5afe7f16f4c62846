"""Quadrotor plant: parameters, frames, mixer, 6-DOF body with motors, attitude and pitch models."""

from adaptflight.plants.quadrotor.attitude3 import AttitudePlant3
from adaptflight.plants.quadrotor.params import (
    QuadrotorParams,
    nominal_params,
    worst_case_params,
)
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.plants.quadrotor.six_dof import Quadrotor6DOF
from adaptflight.rigid_body import (
    dcm_body_from_earth,
    euler_rate_matrix,
    euler_rate_matrix_inv,
    gyro_coupling,
)
from adaptflight.vehicle.mixer import (
    mixer_inverse,
    mixer_inverse_printed,
    mixer_matrix,
    rotor_positions,
)

__all__ = [
    "AttitudePlant3",
    "PitchAxisPlant",
    "Quadrotor6DOF",
    "QuadrotorParams",
    "dcm_body_from_earth",
    "euler_rate_matrix",
    "euler_rate_matrix_inv",
    "gyro_coupling",
    "mixer_inverse",
    "mixer_inverse_printed",
    "mixer_matrix",
    "nominal_params",
    "rotor_positions",
    "worst_case_params",
]
