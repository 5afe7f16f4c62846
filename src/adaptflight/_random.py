"""Per-run random streams: stream ``i`` is child ``i`` of ``SeedSequence(seed)``, so run ``i``
of a batch draws the same numbers as a single run with stream ``i`` (DESIGN.md, "Randomness").
Below every layer: the engine's measurement noise, the wind models and the IMU use it."""

from __future__ import annotations

import numpy as np

__all__ = ["run_streams"]


def run_streams(seed, run_ids) -> list[np.random.Generator]:
    """One generator per run id: child ``i`` of ``SeedSequence(seed)``."""
    root = np.random.SeedSequence(seed)
    return [
        np.random.default_rng(np.random.SeedSequence(root.entropy, spawn_key=(int(i),)))
        for i in run_ids
    ]
