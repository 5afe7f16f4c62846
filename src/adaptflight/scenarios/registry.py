"""Named, versioned scenarios of the thesis by their thesis-section names (S1-S4, DC8-...)."""

from __future__ import annotations

from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.cases import CASES
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.pitch import PitchScenario

__all__ = ["SCENARIOS", "get_scenario", "list_scenarios"]

_VERSION = 1

# The thesis-section names kept as aliases of the registered cases (scenarios.cases).
_ALIASES = {
    "S1": "pitch-step-nominal",
    "S2": "pitch-step-worst",
    "S3": "pitch-load-baseline",
    "S4": "pitch-loss-baseline",
    "DC8-baseline": "aircraft-baseline",
    "DC8-MRAC-pulse": "aircraft-mrac-pulse",
    "DC8-MRAC-sines": "aircraft-mrac-sines",
    "DC8-L1-K55": "aircraft-l1-k55",
    "DC8-L1-K300": "aircraft-l1-k300",
    "DC8-L1-K1000": "aircraft-l1-k1000",
}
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
