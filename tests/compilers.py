"""The compilers the flight-code tests build with (``codegen.flags.COMPILERS``): a test that needs
one skips where it is missing -- and fails in CI, which installs gcc, clang and the Cortex-M4F
toolchain (``.ci/run`` sets ``ADAPTFLIGHT_REQUIRE_CC``)."""

from __future__ import annotations

import os

import pytest

from adaptflight.codegen.flags import COMPILERS

REQUIRE = os.environ.get("ADAPTFLIGHT_REQUIRE_CC") == "1"
#: the compilers CI must have
REQUIRED = ("gcc", "clang", "arm-cortex-m4f")


def need(compiler: str):
    """The :class:`~adaptflight.codegen.flags.Compiler` ``compiler``, or skip (fail in CI)."""
    c = COMPILERS[compiler]
    if not c.available():
        if REQUIRE and compiler in REQUIRED:
            pytest.fail(f"{c.c} / {c.cxx} is not installed (CI installs it)")
        pytest.skip(f"{c.c} / {c.cxx} is not installed")
    return c
