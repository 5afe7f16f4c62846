"""Vehicle geometry, below both the plants and the controllers: rotor positions and spin
directions, the wrench and mixer matrices (thesis Eq. (11.30)-(11.32)) and the compiled
body-from-earth rotation. A controller that needs the airframe's geometry (the autopilots'
allocation) and the 6-DOF plant read the same definitions from here."""

from adaptflight.vehicle.geometry import (
    RotorGeometry,
    hex_x,
    octo_x,
    px4_quad_x,
    thesis_quad_x,
    wrench_matrix,
)
from adaptflight.vehicle.mixer import (
    mixer_inverse,
    mixer_inverse_printed,
    mixer_matrix,
    rotor_positions,
)

__all__ = [
    "RotorGeometry",
    "hex_x",
    "mixer_inverse",
    "mixer_inverse_printed",
    "mixer_matrix",
    "octo_x",
    "px4_quad_x",
    "rotor_positions",
    "thesis_quad_x",
    "wrench_matrix",
]
