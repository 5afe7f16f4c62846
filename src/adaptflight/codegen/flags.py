"""The compilers and flag sets the exported flight code is built with in the tests: strict C99 and
the autopilots' own C and C++ flags, for gcc and clang on the host and ``arm-none-eabi-gcc`` for
the Cortex-M4F and M7 flight controllers.

The autopilot sets are transcribed from their build files (read, not copied; versions cited):

* PX4: ``cmake/px4_add_common_flags.cmake`` (PX4/PX4-Autopilot at 014b89c7): the common
  warnings with ``-Werror``, ``-funsafe-math-optimizations``, the C-only ``-Wbad-function-cast
  -Wnested-externs -Wstrict-prototypes`` and the C++-only ``-fno-exceptions -fno-rtti
  -fno-threadsafe-statics -Wreorder``; C11 and C++17 as PX4's top-level CMakeLists sets them.
  PX4 force-includes its ``visibility.h`` (``-include``), which poisons ``getenv``/``setenv``/
  ``putenv`` on NuttX: :data:`PX4_VISIBILITY_H` is a stand-in with the same definitions that
  matter to a module.
* ArduPilot: ``Tools/ardupilotwaf/boards.py`` (ArduPilot/ardupilot at 00bc4884): the common
  ``CFLAGS``/``CXXFLAGS`` (``-Werror=shadow``, ``-Werror=undef``, ...), gcc's
  ``-fsingle-precision-constant`` for C and C++ (clang: ``-cl-single-precision-constant``), the
  ChibiOS board class's additions (``-Wlogical-op -Wframe-larger-than=1300 -Wfloat-equal
  -Wmissing-declarations``, C11) and ``--Werror``'s ``-Werror -Werror=float-equal``.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass

__all__ = [
    "COMPILERS",
    "FLAG_SETS",
    "PX4_VISIBILITY_H",
    "Compiler",
    "FlagSet",
    "available_compilers",
]


@dataclass(frozen=True)
class FlagSet:
    """One build's flags: ``lang`` "c" or "c++", the flags, the file they come from."""

    name: str
    lang: str
    flags: tuple[str, ...]
    source: str
    #: flags only gcc knows (clang gets ``clang_flags`` in their place)
    gcc_only: tuple[str, ...] = ()
    clang_flags: tuple[str, ...] = ()

    def for_compiler(self, family: str) -> tuple[str, ...]:
        """The flags as the build file gives them to ``family`` ("gcc" or "clang")."""
        return self.flags + (self.gcc_only if family == "gcc" else self.clang_flags)


_STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion",
           "-Wdouble-promotion", "-Wshadow", "-Wfloat-equal", "-Wcast-align",
           "-Wstrict-prototypes")  # fmt: skip

_PX4_COMMON = (
    "-fdata-sections", "-ffunction-sections", "-fomit-frame-pointer",
    "-funsafe-math-optimizations", "-fno-strict-aliasing", "-fno-math-errno",
    "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Warray-bounds", "-Wcast-align",
    "-Wdisabled-optimization", "-Wdouble-promotion", "-Wfatal-errors", "-Wfloat-equal",
    "-Wformat-security", "-Winit-self", "-Wlogical-op", "-Wpointer-arith", "-Wshadow",
    "-Wuninitialized", "-Wunknown-pragmas", "-Wunused-variable",
    "-Wno-missing-field-initializers", "-Wno-missing-include-dirs", "-Wno-unused-parameter",
)  # fmt: skip
_PX4_GCC = ("-fno-builtin-printf", "-fno-strength-reduce", "-Wformat=1",
            "-Wunused-but-set-variable", "-Wno-format-truncation")  # fmt: skip
_PX4_CLANG = ("-Qunused-arguments", "-Wno-unknown-warning-option", "-Wno-unused-const-variable",
              "-Wno-varargs")  # fmt: skip

_AP_C = (
    "-ffunction-sections", "-fdata-sections", "-fsigned-char", "-Wall", "-Wextra",
    "-Werror=format", "-Wpointer-arith", "-Wcast-align", "-Wno-missing-field-initializers",
    "-Wno-unused-parameter", "-Wno-redundant-decls", "-Wno-unknown-pragmas", "-Wno-trigraphs",
    "-Werror=shadow", "-Werror=return-type", "-Werror=unused-result", "-Werror=unused-variable",
    "-Werror=narrowing", "-Werror=attributes", "-Werror=overflow", "-Werror=parentheses",
    "-Werror=format-extra-args", "-Werror=ignored-qualifiers", "-Werror=undef",
    "-DARDUPILOT_BUILD",
    # --Werror
    "-Werror", "-Werror=missing-declarations", "-Werror=float-equal",
)  # fmt: skip
#: the ChibiOS board class (the flight controllers; built with gcc only) adds
_AP_CHIBIOS = (
    "-Wlogical-op", "-Wframe-larger-than=1300", "-Wno-attributes", "-fno-exceptions",
    "-Wno-sign-compare", "-Wfloat-equal", "-Wmissing-declarations", "-Werror=array-bounds",
    "-Werror=uninitialized", "-Werror=init-self", "-Werror=unused-but-set-variable",
    "-fno-strict-aliasing", "-fomit-frame-pointer", "-fno-strength-reduce",
)  # fmt: skip
_AP_CXX = (
    "-std=gnu++11", "-fdata-sections", "-ffunction-sections", "-fno-exceptions",
    "-fsigned-char", "-Wall", "-Wextra", "-Wpointer-arith", "-Wno-unused-parameter",
    "-Wno-missing-field-initializers", "-Wno-reorder", "-Wno-redundant-decls",
    "-Wno-unknown-pragmas", "-Wno-expansion-to-defined", "-Werror=cast-align",
    "-Werror=attributes", "-Werror=format-security", "-Werror=format-extra-args",
    "-Werror=enum-compare", "-Werror=format", "-Werror=array-bounds", "-Werror=uninitialized",
    "-Werror=init-self", "-Werror=narrowing", "-Werror=return-type", "-Werror=switch",
    "-Werror=sign-compare", "-Werror=type-limits", "-Werror=undef", "-Werror=unused-result",
    "-Werror=shadow", "-Werror=unused-value", "-Werror=unused-variable",
    "-Werror=delete-non-virtual-dtor", "-Wfatal-errors", "-Wno-trigraphs",
    "-Werror=parentheses", "-DARDUPILOT_BUILD", "-Wuninitialized", "-Warray-bounds",
    "-fno-rtti", "-fno-threadsafe-statics",
    "-Werror", "-Werror=missing-declarations", "-Werror=float-equal",
)  # fmt: skip

FLAG_SETS: dict[str, FlagSet] = {
    fs.name: fs
    for fs in (
        FlagSet("strict-c99", "c", _STRICT, "adaptflight's own rule (docs/flight-code.md)"),
        FlagSet("px4-c", "c", ("-std=gnu11", *_PX4_COMMON, "-fno-common", "-Wbad-function-cast",
                               "-Wnested-externs", "-Wstrict-prototypes"),
                "PX4 cmake/px4_add_common_flags.cmake (C)", _PX4_GCC, _PX4_CLANG),
        FlagSet("px4-c++", "c++", ("-std=gnu++17", *_PX4_COMMON, "-fno-exceptions", "-fno-rtti",
                                   "-fno-threadsafe-statics", "-Wreorder",
                                   "-Wno-overloaded-virtual"),
                "PX4 cmake/px4_add_common_flags.cmake (C++)", (*_PX4_GCC, "-fcheck-new"),
                _PX4_CLANG),
        FlagSet("ardupilot-c", "c", ("-std=c11", *_AP_C),
                "ArduPilot Tools/ardupilotwaf/boards.py (C, ChibiOS, --Werror)",
                ("-Wno-format-contains-nul", "-fsingle-precision-constant", *_AP_CHIBIOS),
                ("-Wno-gnu-designator", "-Werror=implicit-fallthrough",
                 "-cl-single-precision-constant")),
        FlagSet("ardupilot-c++", "c++", _AP_CXX,
                "ArduPilot Tools/ardupilotwaf/boards.py (C++, --Werror)",
                ("-fcheck-new", "-fsingle-precision-constant", "-Wno-psabi", *_AP_CHIBIOS,
                 "-Wno-format-contains-nul", "-Werror=unused-but-set-variable",
                 "-Werror=suggest-override", "-Werror=implicit-fallthrough",
                 "-Werror=maybe-uninitialized", "-Werror=duplicated-cond"),
                ("-cl-single-precision-constant", "-Werror=inconsistent-missing-override",
                 "-Werror=overloaded-virtual", "-Werror=implicit-fallthrough")),
    )
}  # fmt: skip


@dataclass(frozen=True)
class Compiler:
    """A compiler and its target flags; ``runs`` where its programs run on this machine."""

    name: str
    c: str
    cxx: str
    family: str
    target: tuple[str, ...] = ()
    runs: bool = True

    def available(self) -> bool:
        return shutil.which(self.c) is not None and shutil.which(self.cxx) is not None


COMPILERS: dict[str, Compiler] = {
    c.name: c
    for c in (
        Compiler("gcc", "gcc", "g++", "gcc"),
        Compiler("clang", "clang", "clang++", "clang"),
        Compiler("arm-cortex-m4f", "arm-none-eabi-gcc", "arm-none-eabi-g++", "gcc",
                 ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"),
                 runs=False),
        Compiler("arm-cortex-m7", "arm-none-eabi-gcc", "arm-none-eabi-g++", "gcc",
                 ("-mcpu=cortex-m7", "-mthumb", "-mfpu=fpv5-d16", "-mfloat-abi=hard"),
                 runs=False),
    )
}  # fmt: skip


def available_compilers() -> list[Compiler]:
    """The compilers of :data:`COMPILERS` installed here."""
    return [c for c in COMPILERS.values() if c.available()]


#: A stand-in for PX4's force-included ``src/include/visibility.h`` (same definitions a module
#: sees: the export macros and the poisoned environment functions of the NuttX build).
PX4_VISIBILITY_H = """#pragma once
#define __EXPORT __attribute__ ((visibility ("default")))
#define __PRIVATE __attribute__ ((visibility ("hidden")))
#ifdef __cplusplus
#define __BEGIN_DECLS extern "C" {
#define __END_DECLS }
#else
#define __BEGIN_DECLS
#define __END_DECLS
#endif
#include <stdlib.h>
#pragma GCC poison getenv setenv putenv
"""
