"""Files users already have: PX4 ``.params``, ULog (pyulog), ArduPilot ``.param``, vehicle TOML."""

from adaptflight.io.params import (
    MappingReport,
    ParamFile,
    ParamFileError,
    ardupilot_baseline,
    px4_baseline,
    read_ardupilot_params,
    read_params,
    read_px4_params,
    read_ulog_params,
)
from adaptflight.io.vehicle import (
    SHIPPED_VEHICLES,
    Vehicle,
    VehicleFileError,
    load_vehicle,
    vehicle_from_dict,
)

__all__ = [
    "SHIPPED_VEHICLES",
    "MappingReport",
    "ParamFile",
    "ParamFileError",
    "Vehicle",
    "VehicleFileError",
    "ardupilot_baseline",
    "load_vehicle",
    "px4_baseline",
    "read_ardupilot_params",
    "read_params",
    "read_px4_params",
    "read_ulog_params",
    "vehicle_from_dict",
]
