"""Exceptions shared by every layer.

They subclass builtins so that ``except ValueError`` keeps working for callers
who do not know adaptflight (the python-control convention).
"""

__all__ = ["ConfigError", "DimensionError", "ParameterError", "ResourceLimitError", "describe"]


class ParameterError(ValueError):
    """A parameter has a value outside its rule (``"{name} must be {rule}; got {value!r}"``)."""


class ResourceLimitError(ParameterError):
    """A configuration whose estimated memory exceeds the limit (refused before it runs)."""


class ConfigError(ParameterError):
    """An invalid case, design or campaign configuration (names the file, the field, the value
    and the rule)."""


class DimensionError(ValueError):
    """Arrays whose shapes do not fit together."""


def describe(name: str, rule: str, value: object) -> str:
    """Format the project's standard validation message."""
    return f"{name} must be {rule}; got {value!r}"
