"""User-facing reports: the thesis reproduction checks (``reproduction``), the figures
(``figures``, PNG and SVG) and the self-contained HTML page (``html``)."""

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
