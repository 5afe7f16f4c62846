"""Every cross-reference in the package's docstrings (``:func:`, :class:`, :mod:`...`` roles)
and every ``adaptflight.*`` name quoted in the docs resolves to a real object, so a rename or a
move cannot leave the documentation pointing at nothing."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
ROLE = re.compile(r":(?:func|class|mod|data|meth|attr|exc|obj):`~?([A-Za-z_.][\w.]*)`")
QUOTED = re.compile(r"`(adaptflight(?:\.\w+)+)`")


def _resolves(target: str, module: str) -> bool | None:
    """True/False for a reference into the package (a leading dot is relative to ``module``),
    None for anything else (external names, bare names): those are not checked."""
    if target.startswith(".") and not target.startswith(".."):
        target = module.rsplit(".", 1)[0] + target
    if not target.startswith("adaptflight"):
        return None
    parts = target.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")


def test_docstring_references_resolve():
    broken = []
    for path in sorted((SRC / "adaptflight").rglob("*.py")):
        mod = _module_name(path)
        for m in ROLE.finditer(path.read_text()):
            if _resolves(m.group(1), mod) is False:
                broken.append(f"{path.relative_to(ROOT)}: {m.group(1)}")
    assert not broken, "\n".join(broken)


def test_names_in_the_docs_resolve():
    broken = []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for m in QUOTED.finditer(path.read_text()):
            if _resolves(m.group(1), "") is False:
                broken.append(f"{path.relative_to(ROOT)}: {m.group(1)}")
    assert not broken, "\n".join(broken)


def test_the_checker_catches_a_broken_reference():
    assert _resolves("adaptflight.analysis.check_design", "") is True
    assert _resolves("adaptflight.analysis.no_such_function", "") is False
    assert _resolves(".packing.compiled_coverage", "adaptflight.controllers.augment.l1") is True
    assert _resolves("numpy.linalg.eig", "") is None
