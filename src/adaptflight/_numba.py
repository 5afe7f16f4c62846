"""numba's ``njit`` and ``prange`` for adaptflight's kernels, behind a guard against stale caches.

numba keys a kernel's disk cache on the kernel's own source file only: a kernel that calls (and
inlines) a function of another module keeps its old machine code when that module is edited
(numba issue #1833, documented under "Cache invalidation"). An upgrade rewrites every file, so
every cache goes stale together and is rebuilt; an editable checkout does not. So every kernel
module imports ``njit`` from here, and the first import in a process compares a digest of all
the kernel modules with the one stored beside their caches: if any of them changed, the cache
files of all of them are removed (they recompile on first use, as after an install).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from adaptflight._env import RULES

RULES["NUMBA_NUM_THREADS"]()  # numba's own check at import is a bare ValueError (or silence)

from numba import njit, prange  # noqa: E402

__all__ = ["KERNEL_MODULES", "njit", "prange", "refresh_stale_caches", "sign"]

#: The modules holding compiled kernels, relative to the package; they import only each other
#: (tests/test_numba_cache.py checks the list against the package).
KERNEL_MODULES = (
    "controllers/augment/kernel.py",
    "controllers/baseline/autopilot_kernel.py",
    "controllers/baseline/kernel.py",
    "controllers/baseline/_mixers.py",
    "lti/_l1_kernel.py",
    "plants/quadrotor/six_dof_kernel.py",
    "sim/_lti_kernel.py",
    "sim/_parts_kernel.py",
    "sim/_six_dof_loop.py",
    "sim/_tick.py",
    "vehicle/rotation_kernel.py",
)

_STAMP = "kernel-sources.sha1"


@njit(cache=True, error_model="numpy", inline="always")
def sign(e):
    """``np.sign`` for the kernels: 1, -1, or ``e`` itself times 0 (a zero keeps its sign, NaN
    stays NaN, so NaN never equals a sign)."""
    if e > 0:
        return 1.0
    if e < 0:
        return -1.0
    return e * 0.0


def _cache_dir(source: Path) -> Path:
    """Where numba keeps ``source``'s cache: with ``NUMBA_CACHE_DIR``, that directory's entry for
    the source's folder (numba's own naming; nothing else is read then), else ``__pycache__``
    beside it. Only that location is cleaned: another location's caches (a second cache
    directory, the in-tree one) carry their own stamp."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        folder = os.path.dirname(os.path.abspath(source))
        tag = hashlib.sha1(folder.encode()).hexdigest()
        return Path(user) / f"{os.path.basename(folder)}_{tag}"
    return source.parent / "__pycache__"


def refresh_stale_caches(root: Path, modules: tuple[str, ...], stamp_dir: Path) -> bool:
    """Remove the numba cache files of ``modules`` (paths under ``root``) if the digest of their
    sources differs from the one in ``stamp_dir``; True if they were removed. An unwritable
    location (an installed, read-only package) is left alone."""
    h = hashlib.sha1()
    for rel in modules:
        h.update(rel.encode())
        try:
            h.update((root / rel).read_bytes())
        except OSError:
            h.update(b"<missing>")
    digest = h.hexdigest()
    stamp = stamp_dir / _STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass  # first use on this machine, or the stamp was removed
    try:
        for rel in modules:
            src = root / rel
            for f in _cache_dir(src).glob(f"{src.stem}.*"):
                if f.suffix in (".nbi", ".nbc"):
                    f.unlink(missing_ok=True)
        stamp_dir.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True


def _stamp_dir(root: Path) -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR")
    return Path(user) if user else root / "__pycache__"


_ROOT = Path(__file__).parent
# this module's own helpers are inlined into the kernels too
refresh_stale_caches(_ROOT, (*KERNEL_MODULES, "_numba.py"), _stamp_dir(_ROOT))
