"""User-facing reports: thesis reproduction tables (plots and HTML as they land)."""

from adaptflight.report.reproduction import (
    Check,
    all_checks,
    augmentation_checks,
    monte_carlo_table_checks,
    nominal_design_checks,
    robustness_checks,
    scenario_checks,
)

__all__ = [
    "Check",
    "augmentation_checks",
    "all_checks",
    "monte_carlo_table_checks",
    "nominal_design_checks",
    "robustness_checks",
    "scenario_checks",
]
