"""User-facing reports: thesis reproduction tables (plots and HTML as they land)."""

from adaptflight.report.reproduction import Check, nominal_design_checks

__all__ = ["Check", "nominal_design_checks"]
