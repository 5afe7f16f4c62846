"""Scenarios of the thesis as data, a registry, and their runners."""

from adaptflight.scenarios.pitch import (
    CALIBRATED_LOAD,
    PitchScenario,
    ScenarioOutcome,
    literal_load,
    run_pitch,
    vehicle,
)
from adaptflight.scenarios.registry import SCENARIOS, get_scenario, list_scenarios

__all__ = [
    "CALIBRATED_LOAD",
    "SCENARIOS",
    "PitchScenario",
    "ScenarioOutcome",
    "get_scenario",
    "list_scenarios",
    "literal_load",
    "run_pitch",
    "vehicle",
]
