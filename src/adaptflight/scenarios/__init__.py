"""Scenarios of the thesis as data, a registry, and their runners."""

from adaptflight.scenarios.dc8 import DC8Outcome, DC8Scenario, run_dc8
from adaptflight.scenarios.pitch import (
    CALIBRATED_LOAD,
    PitchScenario,
    ScenarioOutcome,
    literal_load,
    run_pitch,
    run_pitch_batch,
    sample_vehicles,
    vehicle,
)
from adaptflight.scenarios.registry import SCENARIOS, get_scenario, list_scenarios

__all__ = [
    "CALIBRATED_LOAD",
    "DC8Outcome",
    "DC8Scenario",
    "SCENARIOS",
    "PitchScenario",
    "ScenarioOutcome",
    "get_scenario",
    "list_scenarios",
    "literal_load",
    "run_dc8",
    "run_pitch",
    "run_pitch_batch",
    "sample_vehicles",
    "vehicle",
]
