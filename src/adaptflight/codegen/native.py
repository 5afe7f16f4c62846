"""Compile an exported module and fly it: the C step loaded through ``ctypes`` and used as the
augmentation inside the engine's closed loop, in place of the Python object.

This is how the tests prove that the C code *is* the Python controller, and how the benchmark
times it. It needs a C compiler (``cc``/``gcc``; Debian's ``gcc`` package).
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adaptflight.codegen.blocks import ExportError
from adaptflight.controllers.augment.composition import engaged

__all__ = [
    "WARNING_FLAGS",
    "CompiledAugmentation",
    "CompiledController",
    "CompiledStandalone",
    "build",
    "compiled_controller",
    "find_cc",
    "load_export",
]

#: The flags every exported module must compile cleanly with.
WARNING_FLAGS = (
    "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wdouble-promotion",
)  # fmt: skip


def find_cc() -> str | None:
    """A C compiler on the PATH (``cc``, ``gcc`` or ``clang``), or None."""
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def build(source: str | Path, out: str | Path, *, extra: tuple[str, ...] = ()) -> Path:
    """Compile ``source`` (an exported ``<name>.c``, its precision fixed by its header) into
    the shared library ``out`` with the flat API, the warning flags of :data:`WARNING_FLAGS`
    and ``-O2``."""
    cc = find_cc()
    if cc is None:
        raise ExportError("no C compiler found (install gcc: apt-get install gcc)")
    flags = [*WARNING_FLAGS, "-O2", "-fPIC", "-shared", "-DADAPTFLIGHT_FLAT_API"]
    cmd = [cc, *flags, *extra, str(source), "-o", str(out), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode:
        raise ExportError(f"compiling {source} failed:\n{res.stderr}")
    return Path(out)


@dataclass
class CompiledAugmentation:
    """The flat API of a compiled module: states are byte rows of a numpy array ``(n_runs, size)``,
    so the engine can copy and freeze them like any other state."""

    lib_path: Path
    name: str
    n_ub: int
    n_ua: int
    n_x: int
    n_est: int
    real: str = "double"
    standalone: bool = False
    n_r: int = 0
    assured: bool = False  # the module has the runtime assurance (its ra_* outputs)

    def __post_init__(self):
        self._lib = ctypes.CDLL(str(self.lib_path))
        self._dtype = np.float32 if self.real == "float" else np.float64
        ct_real = ctypes.c_float if self.real == "float" else ctypes.c_double
        self._ct_real = ct_real
        size = getattr(self._lib, f"{self.name}_state_size")
        size.restype = ctypes.c_size_t
        self.state_size = int(size())
        self._init = getattr(self._lib, f"{self.name}_init")
        self._step = getattr(self._lib, f"{self.name}_step_flat")
        self._step.restype = ctypes.c_int
        p = ctypes.c_void_p
        if self.standalone:
            self._step.argtypes = [p, p, p, ct_real, p, p, p, p, p]
        else:
            self._step.argtypes = [p, p, p, ct_real, ctypes.c_int, p, p, p, p, p, p] + (
                [p] if self.assured else []
            )

    def init_states(self, n_runs: int) -> np.ndarray:
        st = np.zeros((n_runs, self.state_size), np.uint8)
        for i in range(n_runs):
            self._init(st[i].ctypes.data_as(ctypes.c_void_p))
        return st

    def step(self, states: np.ndarray, u_b, x, dt: float, engage) -> dict:
        """One step of every run (rows of ``states``, updated in place); arrays ``(n_runs, .)``."""
        n = states.shape[0]
        dt_ = self._dtype
        u_b = np.ascontiguousarray(u_b, dt_)
        x = np.ascontiguousarray(x, dt_)
        out = {
            "u": np.zeros((n, self.n_ub), dt_),
            "u_a": np.zeros((n, self.n_ua), dt_),
            "estimates": np.zeros((n, self.n_est), dt_),
            "e": np.zeros((n, self.n_x), dt_),
            "x_hat": np.zeros((n, self.n_x), dt_),
            "on_bound": np.zeros((n, self.n_est), np.uint8),
            "fault": np.zeros(n, np.int64),
        }
        if self.assured:  # gain, mode, event, reason, then u_a as added
            out["ra"] = np.zeros((n, 4 + self.n_ua), dt_)
        eng = np.broadcast_to(np.asarray(engage, int), (n,))
        ptr = lambda a: a.ctypes.data_as(ctypes.c_void_p)  # noqa: E731
        if self.standalone:  # u_b is the reference r here; u is the controller's command
            for i in range(n):
                out["fault"][i] = self._step(
                    ptr(states[i]), ptr(u_b[i]), ptr(x[i]), self._ct_real(dt),
                    ptr(out["u_a"][i]), ptr(out["estimates"][i]), ptr(out["e"][i]),
                    ptr(out["x_hat"][i]), ptr(out["on_bound"][i]),
                )  # fmt: skip
            out["u"] = out["u_a"]
            return out
        for i in range(n):
            extra = (ptr(out["ra"][i]),) if self.assured else ()
            out["fault"][i] = self._step(
                ptr(states[i]), ptr(u_b[i]), ptr(x[i]), self._ct_real(dt), int(eng[i]),
                ptr(out["u"][i]), ptr(out["u_a"][i]), ptr(out["estimates"][i]),
                ptr(out["e"][i]), ptr(out["x_hat"][i]), ptr(out["on_bound"][i]), *extra,
            )  # fmt: skip
        return out


@dataclass
class CompiledController:
    """Engine-protocol controller: the Python baseline, then the compiled augmentation.

    Mirrors :class:`~adaptflight.controllers.Augmented` (same ``state_of`` and ``engage``
    window), so a run with it is the same loop as the Python one with the C step in place of
    the adaptive part.
    """

    baseline: object
    compiled: CompiledAugmentation
    state_of: object
    ts: float
    engage: tuple[float, float] | None = None

    @property
    def n_outputs(self) -> int:
        return getattr(self.baseline, "n_outputs", 1)

    def init(self, n_runs: int) -> dict:
        return {"baseline": self.baseline.init(n_runs), "c": self.compiled.init_states(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        sb, u_b, eb = self.baseline.step(state["baseline"], t, r, y)
        on = int(engaged(self.engage, t))  # the Python Augmented's window, to the tick
        cst = state["c"].copy()
        out = self.compiled.step(cst, u_b, self.state_of(y), self.ts, on)
        u = out["u"].astype(float)
        extras = {
            **eb,
            "u_b": u_b,
            "u_a": out["u_a"].astype(float),
            "estimates": out["estimates"].astype(float),
            "e": out["e"].astype(float),
            "fault": out["fault"][:, None].astype(float),
        }
        if "ra" in out:  # the Python Augmented's assurance extras
            ra = out["ra"].astype(float)
            for j, k in enumerate(("ra_gain", "ra_mode", "ra_event", "ra_reason")):
                extras[k] = ra[:, j : j + 1]
            extras["ra_u_a"] = ra[:, 4:]
        return {"baseline": sb, "c": cst}, u, extras


def load_export(result, real: str | None = None, workdir: str | Path | None = None):
    """Compile the module of an :class:`~adaptflight.codegen.ExportResult` (in ``real``
    precision, default the export's) and load it. The library's file name carries the design
    hash and the precision: ``ctypes`` caches libraries by path, so a rebuilt module must never
    reuse the path of one already loaded."""
    real = result.real if real is None else real
    src = next(p for p in result.files if p.name == f"{result.name}.c")
    work = Path(workdir) if workdir is not None else src.parent
    if real != result.real:  # the module's precision is its header's: render the other one
        from adaptflight.codegen.c_module import render

        other = work / f"_{real}"
        other.mkdir(exist_ok=True)
        header, source = render(result.augmentation, result.name, real)
        (other / f"{result.name}.h").write_text(header)
        (other / f"{result.name}.c").write_text(source)
        src, work = other / f"{result.name}.c", other
    lib = work / f"lib{result.name}_{result.digest[:12]}_{real}.so"
    if not lib.exists():
        build(src, lib)
    aug = result.augmentation
    return CompiledAugmentation(lib, result.name, aug.n_ub, aug.n_ua, aug.n_x, aug.n_est, real,
                                aug.standalone, aug.n_r, aug.assurance is not None)  # fmt: skip


def compiled_controller(result, real: str | None = None) -> CompiledController:
    """The exported controller's own loop with the C step in place of its augmentation."""
    from adaptflight.controllers import Augmented

    src = result.augmentation.source
    if result.augmentation.standalone:
        return CompiledStandalone(load_export(result, real), result.augmentation.ts)
    if not isinstance(src, Augmented):
        raise ExportError("compiled_controller: the export must come from an Augmented controller")
    comp = load_export(result, real)
    return CompiledController(src.baseline, comp, src.state_of, result.augmentation.ts, src.engage)


@dataclass
class CompiledStandalone:
    """Engine-protocol controller for an exported standalone controller (``r``, ``x`` -> ``u``;
    ``x`` is the measurement itself, as in :class:`~adaptflight.controllers.DirectMRAC`)."""

    compiled: CompiledAugmentation
    ts: float

    @property
    def n_outputs(self) -> int:
        return self.compiled.n_ua

    def init(self, n_runs: int) -> dict:
        return {"c": self.compiled.init_states(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        cst = state["c"].copy()
        out = self.compiled.step(cst, r, y, self.ts, 1)
        extras = {
            "estimates": out["estimates"].astype(float),
            "e": out["e"].astype(float),
            "fault": out["fault"][:, None].astype(float),
        }
        return {"c": cst}, out["u"].astype(float), extras
