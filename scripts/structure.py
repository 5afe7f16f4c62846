"""Count what the architecture forbids, from the package's source text (no import of it).

Run ``python scripts/structure.py`` (``make lint`` does) for the counts and every place behind
them; ``tests/test_structure.py`` holds them to their ceilings. What is counted:

* ``private_imports``: ``from M import _name`` of a name that is not a module, across modules
  (a private name belongs to the module that defines it).
* ``private_reads``: ``obj._name`` where ``obj`` is neither ``self`` nor ``cls`` nor a module
  alias of the package's own (another object's private attribute; dunders excluded).
* ``concrete_isinstance``: ``isinstance(x, C)`` in ``sim/``, ``campaigns/`` and ``cli`` where
  ``C`` is a class defined in ``controllers/`` or ``scenarios/`` (the engine and the command
  line ask the component, they do not switch on its type).
* ``local_imports``: imports of the package's own modules inside functions (informational: most
  are deliberate, for start-up time).

Import circles, the layers and private modules are import-linter's contracts (``pyproject.toml``,
``[tool.importlinter]``), run by ``make lint`` and by the test suite.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

PKG = "adaptflight"
SRC = Path(__file__).resolve().parents[1] / "src" / PKG
ENGINE_SIDE = ("sim", "campaigns", "cli")
COMPONENT_SIDE = ("controllers", "scenarios")


@dataclass
class Counts:
    private_imports: list[str] = field(default_factory=list)
    private_reads: list[str] = field(default_factory=list)
    concrete_isinstance: list[str] = field(default_factory=list)
    local_imports: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, int]:
        return {k: len(v) for k, v in vars(self).items()}


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    return out


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _resolve(mod: str, node: ast.ImportFrom, is_pkg: bool) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".")
    if not is_pkg:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _classes(mods: dict[str, Path], prefixes) -> set[str]:
    names = set()
    for m, p in mods.items():
        if any(m.startswith(f"{PKG}.{x}") for x in prefixes):
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.ClassDef):
                    names.add(node.name)
    return names


def _names_in(node) -> list[str]:
    if isinstance(node, ast.Tuple):
        return [n for e in node.elts for n in _names_in(e)]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
        return _names_in(node.left) + _names_in(node.right)
    if isinstance(node, ast.Name):
        return [node.id]
    if isinstance(node, ast.Attribute):
        return [node.attr]
    return []


def count() -> Counts:
    mods = _modules()
    components = _classes(mods, COMPONENT_SIDE)
    c = Counts()
    for mod, path in mods.items():
        tree = ast.parse(path.read_text())
        is_pkg = path.name == "__init__.py"
        aliases = set()  # names bound to the package's own modules
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith(PKG):
                        aliases.add(a.asname or a.name.split(".")[0])
            elif isinstance(node, ast.ImportFrom):
                src = _resolve(mod, node, is_pkg)
                for a in node.names:
                    if f"{src}.{a.name}" in mods:
                        aliases.add(a.asname or a.name)
        func_lines = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for sub in ast.walk(node):
                    if isinstance(sub, ast.Import | ast.ImportFrom):
                        func_lines.add(sub.lineno)
        where = f"{path.relative_to(SRC.parent)}"
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                src = _resolve(mod, node, is_pkg)
                if not src.startswith(PKG):
                    continue
                if node.lineno in func_lines:
                    c.local_imports.append(f"{where}:{node.lineno} {src}")
                for a in node.names:
                    if _is_private(a.name) and f"{src}.{a.name}" not in mods and src != mod:
                        c.private_imports.append(f"{where}:{node.lineno} {src}.{a.name}")
            elif isinstance(node, ast.Import) and node.lineno in func_lines:
                if any(a.name.startswith(PKG) for a in node.names):
                    c.local_imports.append(f"{where}:{node.lineno}")
            elif isinstance(node, ast.Attribute) and _is_private(node.attr):
                v = node.value
                if isinstance(v, ast.Name) and (v.id in ("self", "cls") or v.id in aliases):
                    continue
                c.private_reads.append(f"{where}:{node.lineno} .{node.attr}")
            elif (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id == "isinstance"
                and len(node.args) == 2
                and any(mod.startswith(f"{PKG}.{x}") for x in ENGINE_SIDE)
            ):
                hit = [n for n in _names_in(node.args[1]) if n in components]
                if hit:
                    c.concrete_isinstance.append(f"{where}:{node.lineno} {', '.join(hit)}")
    return c


def main(argv: list[str]) -> int:
    c = count()
    for k, v in vars(c).items():
        print(f"{k}: {len(v)}")
        if "-v" in argv and k != "local_imports":
            for line in v:
                print(f"    {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
