"""Versions of the packages that produced a result (report, JSON records, campaign manifests)."""

from __future__ import annotations

import functools

__all__ = ["package_versions", "sim_versions"]

_PACKAGES = ("adaptflight", "numpy", "scipy", "control", "pyarrow")


def package_versions() -> dict[str, str | None]:
    """``{name: version}`` of adaptflight and its numerical dependencies, and of Python."""
    import platform
    from importlib.metadata import PackageNotFoundError, version  # 15 ms: not at start-up

    out: dict[str, str | None] = {}
    for name in _PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:  # recorded as missing, not fatal
            out[name] = None
    out["python"] = platform.python_version()
    return out


@functools.cache
def _sim_versions() -> tuple:
    from importlib.metadata import version

    import numpy as np

    return (("adaptflight", version("adaptflight")), ("numpy", np.__version__))


def sim_versions() -> dict[str, str]:
    """``{"adaptflight", "numpy"}`` versions of a simulation's metadata, read once per process
    (importlib.metadata parses the installed METADATA, ~0.35 ms: a tenth of a compiled run)."""
    return dict(_sim_versions())
