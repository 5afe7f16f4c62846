"""BLAS threads: one per process for the engine, the norms and the CLI.

The work is many small matrix operations; with multi-threaded BLAS their cost depends on the
machine's other load far more than on the work (measured: ``reproduce --quick`` 65 s with the
default threads, 36 s with one). ``ADAPTFLIGHT_BLAS_THREADS`` changes the number (0: leave BLAS
alone).
"""

from __future__ import annotations

import contextlib
import functools

from adaptflight._env import RULES

__all__ = ["blas_threads", "limited_blas"]


@functools.lru_cache(maxsize=1)
def _controller():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def blas_threads() -> int:
    """The BLAS threads adaptflight uses (``ADAPTFLIGHT_BLAS_THREADS``, default 1; 0 = all); a
    value that is not an integer in [0, 1024] is a ParameterError naming it."""
    return RULES["ADAPTFLIGHT_BLAS_THREADS"]()


@contextlib.contextmanager
def limited_blas():
    """BLAS limited to :func:`blas_threads` threads inside the block (about 8 us to enter)."""
    n = blas_threads()
    if n == 0:
        yield
        return
    with _controller().limit(limits=n, user_api="blas"):
        yield


def with_limited_blas(fn):
    """Decorator form of :func:`limited_blas`."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with limited_blas():
            return fn(*args, **kwargs)

    return wrapper
