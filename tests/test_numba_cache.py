"""The guard against numba's stale caches (adaptflight._numba): numba keys a kernel's cache on
its own file, so a kernel that inlines a function of another, edited module keeps the old code
(numba issue #1833). Demonstrated here on a two-module package in a subprocess, with and
without the guard."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import adaptflight
from adaptflight._numba import KERNEL_MODULES

_PKG = Path(adaptflight.__file__).parent

_MAIN = """
import sys
from pathlib import Path
sys.path.insert(0, {root!r})
if {guard}:
    from adaptflight._numba import refresh_stale_caches
    refresh_stale_caches(Path({root!r}), ("kp/a.py", "kp/b.py"), Path({root!r}) / "stamp")
from kp.a import g
print(g())
"""


def _write_pkg(root: Path, value: int) -> None:
    (root / "kp").mkdir(exist_ok=True)
    (root / "kp" / "__init__.py").write_text("")
    (root / "kp" / "b.py").write_text(
        f"from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return {value}\n"
    )
    if (root / "kp" / "a.py").exists():
        return  # the caller's module is never touched: only its callee changes
    (root / "kp" / "a.py").write_text(
        "from numba import njit\n\nfrom kp.b import f\n\n\n@njit(cache=True)\ndef g():\n"
        "    return f() + 0\n"
    )


def _run(root: Path, guard: bool) -> int:
    code = textwrap.dedent(_MAIN.format(root=str(root), guard=guard))
    env = {"PATH": "/usr/bin:/bin", "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True, timeout=300)  # fmt: skip
    return int(out.stdout.strip().splitlines()[-1])


def test_an_edited_callee_is_recompiled_only_with_the_guard(tmp_path):
    # without the guard: b.f returns 2 after the edit, yet the cached g still gives 1 (the bug);
    # with it: the edit is seen. Expected values: the functions' literal return values.
    plain, guarded = tmp_path / "plain", tmp_path / "guarded"
    for root in (plain, guarded):
        root.mkdir()
        _write_pkg(root, 1)
        assert _run(root, guard=root is guarded) == 1
        _write_pkg(root, 2)
    assert _run(plain, guard=False) == 1  # numba's limitation, reproduced
    assert _run(guarded, guard=True) == 2
    assert _run(guarded, guard=True) == 2  # and the refreshed cache is used again


def test_the_kernel_module_list_is_complete():
    # every package module that compiles kernels is in KERNEL_MODULES, and the kernel modules
    # import (from adaptflight) only each other, so the digest covers what they inline
    uses = set()
    for p in _PKG.rglob("*.py"):
        text = p.read_text()
        if re.search(r"^from adaptflight\._numba import", text, re.M):
            uses.add(p.relative_to(_PKG).as_posix())
        direct = re.search(r"^\s*from numba import .*njit", text, re.M)
        assert not direct or p.name == "_numba.py", p  # kernels take njit from the guard
    assert uses == set(KERNEL_MODULES)
    for rel in KERNEL_MODULES:
        text = (_PKG / rel).read_text()
        for mod in re.findall(r"^\s*from (adaptflight[\w.]*) import", text, re.M):
            path = mod.removeprefix("adaptflight.").replace(".", "/") + ".py"
            assert path == "_numba.py" or path in KERNEL_MODULES, (rel, mod)


def test_a_separate_cache_directory_leaves_the_in_tree_caches_alone(tmp_path, monkeypatch):
    # a process with its own NUMBA_CACHE_DIR (the bench's empty-cache run) reads only that
    # directory, so it must clean only there: the checkout's warm caches stay
    from adaptflight._numba import refresh_stale_caches

    _write_pkg(tmp_path, 1)
    assert _run(tmp_path, guard=True) == 1
    in_tree = sorted((tmp_path / "kp" / "__pycache__").glob("*.nb?"))
    assert len(in_tree) == 4  # a.g and b.f: an index and a data file each
    other = tmp_path / "other-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(other))
    assert refresh_stale_caches(tmp_path, ("kp/a.py", "kp/b.py"), other)  # its first use
    assert sorted((tmp_path / "kp" / "__pycache__").glob("*.nb?")) == in_tree
    assert (other / "kernel-sources.sha1").exists()
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert not refresh_stale_caches(tmp_path, ("kp/a.py", "kp/b.py"), tmp_path / "stamp")
