"""Named, versioned scenarios of the thesis."""

from __future__ import annotations

from adaptflight.errors import ParameterError, describe
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.pitch import PitchScenario

__all__ = ["SCENARIOS", "get_scenario", "list_scenarios"]

_VERSION = 1

SCENARIOS: dict[str, PitchScenario | DC8Scenario] = {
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
    # DC-8 short period, Sec. 9.5 (augmented MRAC) and Sec. 10.6 (augmented L1)
    "DC8-baseline": DC8Scenario(design="baseline", t_end=5.0),
    "DC8-MRAC-pulse": DC8Scenario(design="mrac", reference="pulse", t_end=40.0),
    "DC8-MRAC-sines": DC8Scenario(design="mrac", reference="sines", t_end=40.0),
    "DC8-L1-K55": DC8Scenario(design="l1", K=55.0, t_end=5.0),
    "DC8-L1-K300": DC8Scenario(design="l1", K=300.0, t_end=20.0),
    "DC8-L1-K1000": DC8Scenario(design="l1", K=1000.0, t_end=20.0),
}


def get_scenario(name: str) -> PitchScenario | DC8Scenario:
    """The registered scenario ``name`` (version ``_VERSION``)."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ParameterError(describe("scenario", f"one of {sorted(SCENARIOS)}", name)) from None


def list_scenarios() -> list[str]:
    return sorted(SCENARIOS)
