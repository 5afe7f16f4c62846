"""Arguments of the compiled (numba) kernels: one rule for the pitch-family loop kernel and the
6-DOF plant's RK4.

numba compiles one specialisation per argument *type*, and an array's type includes its layout
and whether it is writable: a strided or read-only (e.g. broadcast) array compiles another
specialisation of the whole kernel (10-30 s on a cold cache). Passing every array C-contiguous,
aligned and writable keeps one signature per kernel; arrays that already are pass through
uncopied, so output arrays are still filled in place.
"""

from __future__ import annotations

import numpy as np


def kernel_array(a, dtype=None) -> np.ndarray:
    """``a`` C-contiguous, aligned and writable (``dtype`` if given), copied only if needed."""
    if type(a) is np.ndarray and (dtype is None or a.dtype == dtype):
        f = a.flags  # the usual case, checked without np.require's overhead (a per-tick path)
        if f.c_contiguous and f.aligned and f.writeable:
            return a
    return np.require(a, dtype, "CAW")


def kernel_args(args, dtype=None) -> tuple:
    """``args`` with every array made a :func:`kernel_array`; other values unchanged."""
    return tuple(kernel_array(a, dtype) if isinstance(a, np.ndarray) else a for a in args)
