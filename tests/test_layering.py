"""The shape of the code: the layering of ``docs/ARCHITECTURE-NOTES.md`` ("Layers"), read from the
imports of every module of ``sp/`` and ``planners/`` (function-level imports included).

- no import goes up a layer, and no module imports itself in a circle (a submodule importing its
  own package's ``__init__`` is a circle too);
- no module imports an underscore name from another module, or reads one through a module alias
  (``g._x``);
- only ``sp/cli/`` imports argparse;
- the exact oracle (``sp/oracle*.py``) imports nothing of sp but its errors, its model and its own
  modules, so that it shares no
  code with the world it re-checks;
- no module is longer than :data:`MAX_LINES` lines, but those listed in :data:`ONE_IDEA` (each a
  single idea, said why).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Layers, low to high: a module may import from its own layer and those below it.
LAYERS: list[tuple[str, ...]] = [
    ("sp.errors", "sp.io", "sp.model", "sp.clock"),           # 0 base
    ("sp.geometry",),                                         # 1 geometry
    ("sp.mesh",),                                             # 2 meshing
    ("sp.formats",),                                          # 3 formats
    ("sp.world", "sp.heuristics", "sp.threads", "sp.oracle", "sp.oracle_measure", "sp.oracle_solids"),  # 4 world and its users
    ("sp.plan", "sp.query"),                                  # 5 plan data, the planner protocol
    ("planners", "sp.robot"),                                 # 6 planners, robots
    ("sp.check",),                                            # 7 the independent check
    ("sp.search",),                                           # 8 the search
    ("sp", "sp.cli", "sp.batch", "sp.viz", "sp.info", "sp.generators"),  # 9 front ends
]

MAX_LINES = 800

#: Modules longer than MAX_LINES that are one idea each.
ONE_IDEA: dict[str, str] = {}


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(list((ROOT / "sp").rglob("*.py")) + list((ROOT / "planners").rglob("*.py"))):
        if "__pycache__" in p.parts:
            continue
        parts = p.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts[-1] == "__main__":
            continue
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _rank(name: str) -> int:
    best, rank = -1, None
    for k, layer in enumerate(LAYERS):
        for prefix in layer:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), k
    if rank is None:
        raise AssertionError(f"{name} is in no layer: add it to LAYERS")
    return rank


def _type_checking_lines(tree) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                for n in ast.walk(sub):
                    if hasattr(n, "lineno"):
                        lines.add(n.lineno)
    return lines


def _from_module(pkg: str, node: ast.ImportFrom) -> str:
    """The absolute module of ``from X import ...`` in package ``pkg`` (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    base = pkg.split(".")
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(name: str):
    """``(target module, imported name or None, line)`` for each import of an sp/planners module."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(), str(path))
    skip = _type_checking_lines(tree)
    pkg = name if _is_package(name) else name.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in ("sp", "planners"):
                    out.append((a.name, None, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            mod = _from_module(pkg, node)
            if mod.split(".")[0] not in ("sp", "planners"):
                continue
            for a in node.names:
                sub = f"{mod}.{a.name}"
                if sub in MODULES:
                    out.append((sub, None, node.lineno))
                else:
                    out.append((mod, a.name, node.lineno))
    return out, tree


def _graph():
    edges: dict[str, set[str]] = {}
    for name in MODULES:
        edges[name] = {t for t, _, _ in _imports(name)[0] if t in MODULES and t != name}
    return edges


def test_every_module_is_in_a_layer():
    for name in MODULES:
        _rank(name)


def test_no_import_goes_up_a_layer():
    bad = []
    for name in MODULES:
        for target, what, line in _imports(name)[0]:
            if target not in MODULES:
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line}: imports {target}, which does not exist")
                continue
            if _rank(target) > _rank(name):
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line}: {name} (layer {_rank(name)}) imports "
                           f"{target}{'.' + what if what else ''} (layer {_rank(target)})")
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    edges = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles = []
    counter = [0]

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    assert not circles, "import circles: " + "; ".join(" <-> ".join(c) for c in circles)


def _module_aliases(name: str, tree) -> set[str]:
    """Names bound to sp/planners modules in ``name`` (``from . import geometry as g`` binds g)."""
    pkg = name if _is_package(name) else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _from_module(pkg, node)
            for a in node.names:
                if f"{mod}.{a.name}" in MODULES:
                    out.add(a.asname or a.name)
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES and a.asname:
                    out.add(a.asname)
    return out


def test_no_underscore_name_from_another_module():
    bad = []
    for name in MODULES:
        imports, tree = _imports(name)
        for target, what, line in imports:
            if what is not None and what.startswith("_") and not what.startswith("__"):
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line}: imports {what} from {target}")
        aliases = _module_aliases(name, tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                    node.value.id in aliases and node.attr.startswith("_") and not node.attr.startswith("__"):
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{node.lineno}: reads {node.value.id}.{node.attr}")
    assert not bad, "\n".join(bad)


def test_only_the_cli_knows_argparse():
    bad = []
    for name, path in MODULES.items():
        if name == "sp.cli" or name.startswith("sp.cli."):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(m.split(".")[0] == "argparse" for m in mods):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: imports argparse")
    assert not bad, "\n".join(bad)


def test_the_exact_oracle_shares_no_code_with_the_world():
    allowed = {"sp.errors", "sp.model", "sp.oracle_measure", "sp.oracle_solids"}
    for name in ("sp.oracle", "sp.oracle_measure", "sp.oracle_solids"):
        if name not in MODULES:
            continue
        imported = {t for t, _, _ in _imports(name)[0]}
        assert imported <= allowed, f"{name} imports {sorted(imported - allowed)}"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size(name):
    n = len(MODULES[name].read_text().splitlines())
    if name in ONE_IDEA:
        return
    assert n <= MAX_LINES, f"{MODULES[name].relative_to(ROOT)} has {n} lines (more than {MAX_LINES}): split it, " \
        "or list it in ONE_IDEA with the reason"


def test_the_layering_test_sees_an_upward_import(tmp_path, monkeypatch):
    """The scan itself: a formats module that imports the search is caught."""
    fake = tmp_path / "sp" / "formats"
    fake.mkdir(parents=True)
    f = fake / "bad.py"
    f.write_text("def f():\n    from ..search import plan\n    from ..world import _x\n")
    monkeypatch.setitem(MODULES, "sp.formats.bad", f)
    imports, _ = _imports("sp.formats.bad")
    assert ("sp.search", "plan", 2) in imports and ("sp.world", "_x", 3) in imports
    assert _rank("sp.search") > _rank("sp.formats.bad")
