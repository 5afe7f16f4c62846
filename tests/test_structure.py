"""The architecture as tests: the import-linter contracts of ``pyproject.toml`` (layers, no
circles, private modules) and the counts of ``scripts/structure.py`` held to their ceilings.

A ceiling is where the count stands on main; lower it when a change removes some, never raise
it (the target of every count but ``local_imports`` is 0: docs/architecture.md)."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CEILINGS = {
    "private_imports": 0,  # from M import _name across modules
    "private_reads": 22,  # obj._name of another object (see scripts/structure.py -v)
    "concrete_isinstance": 18,  # isinstance on controller/scenario classes in sim, campaigns, cli
}


def _structure():
    spec = importlib.util.spec_from_file_location("structure", ROOT / "scripts" / "structure.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["structure"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_import_contracts_are_kept():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.fail(
            "import-linter is not installed (it is a dev dependency: pip install -e '.[dev]')"
        )
    out = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert "3 kept, 0 broken" in out.stdout


def test_structure_counts_within_their_ceilings():
    counts = _structure().count()
    got = counts.summary()
    for key, ceiling in CEILINGS.items():
        assert got[key] <= ceiling, (key, got[key], getattr(counts, key))


def test_the_counter_sees_what_it_counts(tmp_path, monkeypatch):
    # the counter on a two-module package with one of each thing it counts
    pkg = tmp_path / "adaptflight"
    (pkg / "sim").mkdir(parents=True)
    (pkg / "controllers").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "controllers" / "__init__.py").write_text("class Block:\n    _x = 1\n")
    (pkg / "sim" / "__init__.py").write_text(
        "from adaptflight.controllers import Block, _helper\n"
        "def f(b):\n"
        "    import adaptflight.controllers\n"
        "    return isinstance(b, Block) and b._x\n"
    )
    mod = _structure()
    monkeypatch.setattr(mod, "SRC", pkg)
    got = mod.count().summary()
    assert got == {"private_imports": 1, "private_reads": 1, "concrete_isinstance": 1,
                   "local_imports": 1}  # fmt: skip
