"""Controllers: baselines, classical MRAC and L1, and the augmentation of a black-box baseline."""

from adaptflight.controllers.mrac import DirectMRAC, IndirectMRAC

__all__ = ["DirectMRAC", "IndirectMRAC"]
