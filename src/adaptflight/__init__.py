"""adaptflight: adaptive augmentation (MRAC, L1) of existing flight controllers.

The package follows the layers of ``docs/architecture.md``; each subpackage
re-exports its public names.
"""

from adaptflight.errors import DimensionError, ParameterError

__version__ = "0.1.0"

__all__ = ["DimensionError", "ParameterError", "__version__"]
