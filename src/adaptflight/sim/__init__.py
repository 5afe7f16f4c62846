"""The batched sampled-data simulation engine, its configuration and results."""

from adaptflight.sim.checks import ConformanceError, check_controller, check_law, check_plant
from adaptflight.sim.config import CommandPath, Measurement, SimConfig
from adaptflight.sim.engine import Loop, simulate
from adaptflight.sim.multirate import HeldController
from adaptflight.sim.paths import NotCovered, execution_paths, register_path
from adaptflight.sim.result import STATUS_DIVERGED, STATUS_NONFINITE, STATUS_OK, SimResult

__all__ = [
    "STATUS_DIVERGED",
    "STATUS_NONFINITE",
    "STATUS_OK",
    "CommandPath",
    "ConformanceError",
    "HeldController",
    "Loop",
    "Measurement",
    "NotCovered",
    "SimConfig",
    "SimResult",
    "check_controller",
    "check_law",
    "check_plant",
    "execution_paths",
    "register_path",
    "simulate",
]
