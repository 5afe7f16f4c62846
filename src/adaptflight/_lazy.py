"""Heavy dependencies imported on first use, so that ``adaptflight --help`` and ``list`` start
fast: python-control pulls in matplotlib and half of scipy (about 1.2 s here)."""

from __future__ import annotations

import importlib

__all__ = ["control", "scipy_linalg", "scipy_signal"]


class _LazyModule:
    """A module imported on its first attribute access (``isinstance`` checks included)."""

    def __init__(self, name: str):
        self._name = name
        self._module = None

    def __getattr__(self, attr: str):
        if self._module is None:
            self._module = importlib.import_module(self._name)
        return getattr(self._module, attr)


control = _LazyModule("control")
scipy_linalg = _LazyModule("scipy.linalg")
scipy_signal = _LazyModule("scipy.signal")
