"""Named, versioned scenarios of the thesis."""

from __future__ import annotations

from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.pitch import PitchScenario

__all__ = ["SCENARIOS", "get_scenario", "list_scenarios"]

_VERSION = 1

SCENARIOS: dict[str, PitchScenario] = {
    "S1": PitchScenario(name="S1", vehicle="nominal"),
    "S2": PitchScenario(name="S2", vehicle="worst"),
    "S3": PitchScenario(
        name="S3",
        vehicle="worst",
        reference="pulse",
        amplitude_deg=30.0,
        prefilter=True,
        disturbance="load",
        t_end=20.0,
    ),
    "S4": PitchScenario(
        name="S4",
        vehicle="worst",
        reference="pulse",
        amplitude_deg=30.0,
        prefilter=True,
        disturbance="loss",
        t_end=20.0,
    ),
}


def get_scenario(name: str) -> PitchScenario:
    """The registered scenario ``name`` (version ``_VERSION``)."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ParameterError(describe("scenario", f"one of {sorted(SCENARIOS)}", name)) from None


def list_scenarios() -> list[str]:
    return sorted(SCENARIOS)
