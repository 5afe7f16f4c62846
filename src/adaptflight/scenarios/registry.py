"""Named, versioned scenarios of the thesis by their thesis-section names (S1-S4, DC8-...)."""

from __future__ import annotations

from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.cases import ALIASES as _ALIASES
from adaptflight.scenarios.cases import CASES
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.pitch import PitchScenario

__all__ = ["SCENARIOS", "get_scenario", "list_scenarios"]

_VERSION = 1

SCENARIOS: dict[str, PitchScenario | DC8Scenario] = {
    name: CASES[cid].scenario for name, cid in _ALIASES.items()
}


def get_scenario(name: str) -> PitchScenario | DC8Scenario:
    """The registered scenario ``name`` (version ``_VERSION``)."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ParameterError(describe("scenario", f"one of {sorted(SCENARIOS)}", name)) from None


def list_scenarios() -> list[str]:
    return sorted(SCENARIOS)
