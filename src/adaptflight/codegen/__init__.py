"""Flight code: C99 modules of a built augmentation, their test vectors and integration templates.

``export_c(controller, out_dir, name=..., real="double")`` writes ``<name>.h``/``<name>.c``
(:mod:`adaptflight.codegen.c_module`), ``<name>_vectors.h`` and ``check_<name>.c`` (test vectors
recorded from the Python controller and the program that replays them), a README for the
integrator and PX4 / ArduPilot templates (:mod:`adaptflight.codegen.templates`).
:mod:`adaptflight.codegen.native` compiles a module and flies it in the engine's closed loop.
"""

from adaptflight.codegen.blocks import ExportError
from adaptflight.codegen.c_module import Augmentation, augmentation_of, render
from adaptflight.codegen.export import ExportResult, export_c, python_replay

__all__ = [
    "Augmentation",
    "ExportError",
    "ExportResult",
    "augmentation_of",
    "export_c",
    "python_replay",
    "render",
]
