"""What sp's readers do with bad, random and hostile input: a count of every outcome.

    python benchmarks/robustness.py [--seconds 180] [--seed 0] [--out benchmarks/results]

For each reader (``.sp``, IGES, single mesh files, mesh manifests, URDF robots, plan JSON read by
``sp check``) and each kind of input (mutations of valid files, random text, hand-made hostile
cases at small sizes), inputs are made from a seeded generator until the reader's share of
``--seconds`` is spent, and each is run through what ``sp`` does with it:

- a scene (``.sp``, IGES, mesh, manifest) is loaded with :func:`sp.load` and, when it loads, its
  collision world is built (every part meshed, eroded and put into FCL: the mesh layer sees
  whatever the reader let through);
- a URDF is loaded with :meth:`sp.robot.Robot.from_urdf`;
- a plan is read with :meth:`sp.plan.Plan.load` and, when it reads, checked with
  :func:`sp.check.check` against its (small) scene.

Outcomes: *loaded* (for plans: read and checked, the check's verdict aside), *rejected*: an
:class:`sp.errors.SpError` whose message names the file (the clean rejection the issue asks for),
*rejected, no file named*: an SpError that does not name the file, *unexpected*: any other
exception (a bug), *hang*: no answer within ``--per-input`` seconds (a bug). Every unexpected
exception and hang is listed with the exception, where it was raised and (in the JSON) the input
that first caused it. The process runs under an address-space limit
(``--memory``, GiB) so that a hostile input cannot take the machine; a MemoryError counts as
unexpected.

Writes ``robustness.md`` (the table) and ``robustness.json`` to ``--out``. The generators are
plain functions of a :class:`random.Random`, so the tests (``tests/test_reliability.py``) drive the
same mutations from hypothesis.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import platform
import random
import re
import resource
import shutil
import signal
import string
import sys
import tempfile
import time
import traceback
import xml.etree.ElementTree as ET
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

__all__ = ["mutate_text", "mutate_lines", "mutate_tree", "random_value", "toml_dumps", "mutate_xml",
           "box_mesh_texts", "SMALL_URDF", "MANIFEST_VALID", "Hang", "deadline", "READERS"]


# ==================================================================================== mutators

#: Numbers that readers get wrong: zero, signs, the edges of float64, non-finite spellings.
EXTREME_NUMBERS = ["0", "-0", "1", "-1", "1e-300", "-1e-300", "1e300", "-1e300", "1e308", "1e309",
                   "5e-324", "nan", "NaN", "inf", "-inf", "1e20", "9999999999999999999999",
                   "-9223372036854775809", "0.0000001", "1e150"]
#: Moderate numbers: what a careless exporter writes.
MODERATE_NUMBERS = ["0", "-0", "1", "-1", "2", "0.5", "-0.5", "3.25", "100", "-100", "1e-6", "1e6",
                    "1e-3", "7", "0.1", "12345.678"]
_TOKEN = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?|[A-Za-z_][A-Za-z0-9_]*|\s+|.",
                    re.DOTALL)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?\Z")


def _number(rng: random.Random, extreme: bool) -> str:
    r = rng.random()
    if r < 0.45:
        return rng.choice(MODERATE_NUMBERS)
    if r < 0.7 and extreme:
        return rng.choice(EXTREME_NUMBERS)
    if r < 0.85:
        return repr(round(rng.uniform(-10, 10), rng.randint(0, 6)))
    return str(rng.randint(-20, 20))


def _word(rng: random.Random) -> str:
    pool = ["a", "x", "line", "polygon", "union", "lexsolid", "f", "v", "vertex", "facet", "end",
            "robot", "link", "joint", "nan", "inf", "Z", "_", "ünï", "H"]
    if rng.random() < 0.6:
        return rng.choice(pool)
    return "".join(rng.choice(string.ascii_letters + "_") for _ in range(rng.randint(1, 8)))


def mutate_text(text: str, rng: random.Random, *, extreme: bool = True, max_ops: int = 4) -> str:
    """A token-level mutation of ``text``: numbers replaced (moderate or, with ``extreme``, also
    the edges of float64 and non-finite spellings), words replaced, tokens deleted, duplicated or
    swapped, characters inserted, the text truncated."""
    toks = _TOKEN.findall(text)
    if not toks:
        toks = [""]
    for _ in range(rng.randint(1, max_ops)):
        i = rng.randrange(len(toks))
        op = rng.random()
        if op < 0.35:
            nums = [k for k, t in enumerate(toks) if _NUMBER.match(t)]
            if nums:
                toks[rng.choice(nums)] = _number(rng, extreme)
        elif op < 0.45:
            words = [k for k, t in enumerate(toks) if t[:1].isalpha()]
            if words:
                toks[rng.choice(words)] = _word(rng)
        elif op < 0.6:
            del toks[i]
            if not toks:
                toks = [""]
        elif op < 0.7:
            toks.insert(i, toks[i])
        elif op < 0.8:
            j = rng.randrange(len(toks))
            toks[i], toks[j] = toks[j], toks[i]
        elif op < 0.93:
            toks.insert(i, rng.choice(list("()[],.;:-+%=\"'<>/\\\n\t ") + ["\x00", "\xff", "E", "1H"]))
        else:
            toks = toks[: rng.randrange(len(toks) + 1)] or [""]
    return "".join(toks)


def mutate_lines(text: str, rng: random.Random, max_ops: int = 3) -> str:
    """A line-level mutation: lines dropped, duplicated, swapped, shifted by a column, or cut."""
    lines = text.split("\n")
    for _ in range(rng.randint(1, max_ops)):
        if not lines:
            break
        i = rng.randrange(len(lines))
        op = rng.randrange(6)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2 and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif op == 3:
            lines[i] = " " + lines[i]
        elif op == 4:
            lines[i] = lines[i][1:]
        else:
            lines = lines[:i]
    return "\n".join(lines)


def random_value(rng: random.Random, depth: int = 0, *, typed_like=None, extreme: bool = True):
    """A random JSON-like value. With ``typed_like``, a value of the same JSON type as that one
    (a number for a number, a list of the same length for a list, ...)."""
    if typed_like is not None:
        t = typed_like
        if isinstance(t, bool):
            return rng.random() < 0.5
        if isinstance(t, (int, float)):
            return float(_number(rng, extreme)) if rng.random() < 0.7 else rng.randint(-5, 5)
        if isinstance(t, str):
            return rng.choice([t, "", _word(rng), t + "_x", "line_1", "base_1", "x" * 40])
        if isinstance(t, list):
            return [random_value(rng, depth + 1, typed_like=x, extreme=extreme) for x in t]
        if isinstance(t, dict):
            return {k: random_value(rng, depth + 1, typed_like=v, extreme=extreme) for k, v in t.items()}
        return None
    r = rng.random()
    if depth > 3 or r < 0.25:
        return float(_number(rng, extreme))
    if r < 0.35:
        return rng.randint(-3, 10)
    if r < 0.5:
        return _word(rng)
    if r < 0.58:
        return rng.random() < 0.5
    if r < 0.63:
        return None
    if r < 0.85:
        return [random_value(rng, depth + 1, extreme=extreme) for _ in range(rng.randint(0, 7))]
    return {_word(rng): random_value(rng, depth + 1, extreme=extreme) for _ in range(rng.randint(0, 4))}


def _nodes(tree, path=()):
    yield path, tree
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _nodes(v, path + (k,))
    elif isinstance(tree, list):
        for k, v in enumerate(tree):
            yield from _nodes(v, path + (k,))


def mutate_tree(tree, rng: random.Random, *, typed: bool = False, extreme: bool = True,
                keys=(), max_ops: int = 3, no_none: bool = False):
    """A structural mutation of a JSON-like ``tree`` (a deep copy is returned): a node's value
    replaced (``typed``: by one of the same JSON type), a key deleted or added (from ``keys`` or
    random), a list item dropped or duplicated. ``no_none``: never a None (for TOML)."""
    tree = json.loads(json.dumps(tree))
    for _ in range(rng.randint(1, max_ops)):
        nodes = list(_nodes(tree))
        path, node = rng.choice(nodes)
        op = rng.random()
        parent = None
        if path:
            parent = tree
            for k in path[:-1]:
                parent = parent[k]
        if op < 0.5 and path:
            v = random_value(rng, typed_like=node if typed else None, extreme=extreme)
            if no_none and v is None:
                v = 0
            parent[path[-1]] = v
        elif op < 0.65 and isinstance(node, dict) and node:
            del node[rng.choice(list(node))]
        elif op < 0.8 and isinstance(node, dict) and not typed:
            k = rng.choice(list(keys)) if keys and rng.random() < 0.7 else _word(rng)
            v = random_value(rng, extreme=extreme)
            node[k] = 0 if (no_none and v is None) else v
        elif op < 0.9 and isinstance(node, list) and node:
            del node[rng.randrange(len(node))]
        elif isinstance(node, list) and node:
            node.insert(rng.randrange(len(node)), json.loads(json.dumps(rng.choice(node))))
    return tree


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v if x is not None) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()
                               if x is not None) + "}"
    return '""'


def toml_dumps(doc: dict) -> str:
    """A TOML text of ``doc`` (``parts`` as ``[[parts]]`` tables when it is a list of tables)."""
    out = []
    for k, v in doc.items():
        if k == "parts" and isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            continue
        if v is not None:
            out.append(f"{json.dumps(str(k))} = {_toml_value(v)}")
    parts = doc.get("parts")
    if isinstance(parts, list) and parts and all(isinstance(x, dict) for x in parts):
        for p in parts:
            out.append("")
            out.append("[[parts]]")
            for k, v in p.items():
                if v is not None:
                    out.append(f"{json.dumps(str(k))} = {_toml_value(v)}")
    return "\n".join(out) + "\n"


def mutate_xml(text: str, rng: random.Random, *, numeric_only: bool = False, max_ops: int = 3) -> str:
    """A structural mutation of an XML text: an attribute's value changed (numbers, with
    ``numeric_only`` only the numbers in numeric attributes), an attribute or element deleted, an
    element duplicated, a link name swapped for another (which can make cycles)."""
    root = ET.fromstring(text)
    for _ in range(rng.randint(1, max_ops)):
        elems = list(root.iter())
        el = rng.choice(elems)
        op = rng.random()
        if numeric_only or op < 0.45:
            attrs = [a for a, v in el.attrib.items() if re.fullmatch(r"[-+0-9.eE ]+", v)]
            if attrs:
                a = rng.choice(attrs)
                n = len(el.attrib[a].split())
                el.set(a, " ".join(_number(rng, True) for _ in range(n if rng.random() < 0.8 else rng.randint(0, 4))))
            continue
        if op < 0.6 and el.attrib:
            a = rng.choice(list(el.attrib))
            if rng.random() < 0.5:
                del el.attrib[a]
            else:
                names = [e.get("name") for e in root.iter("link") if e.get("name")]
                el.set(a, rng.choice(names + [_word(rng), "", "1 2", "nan"]))
        elif op < 0.8:
            parent = next((p for p in root.iter() if el in list(p)), None)
            if parent is not None:
                parent.remove(el)
        else:
            parent = next((p for p in root.iter() if el in list(p)), None)
            if parent is not None:
                parent.append(ET.fromstring(ET.tostring(el)))
    return ET.tostring(root, encoding="unicode")


# ==================================================================================== corpora

SMALL_URDF = """<?xml version="1.0"?>
<robot name="small">
  <link name="base_link">
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision>
  </link>
  <link name="upper">
    <collision><origin xyz="0 0 0.15" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0 0 0.1"/><geometry><capsule radius="0.02" length="0.2"/></geometry></collision>
  </link>
  <link name="wrist"/>
  <link name="tool0"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.3" rpy="0 0.2 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="fore"/><child link="wrist"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.05"/>
  </joint>
  <joint name="flange" type="fixed"><parent link="wrist"/><child link="tool0"/><origin xyz="0 0 0.02"/></joint>
</robot>
"""
"""A three-joint arm with every collision shape sp reads (cylinder, box, capsule, sphere)."""

_BOX_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
_BOX_F = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5),
          (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]


def box_mesh_texts() -> dict[str, str]:
    """A closed unit cube as the text of each text mesh format sp reads: ``{suffix: text}``."""
    obj = "".join(f"v {x} {y} {z}\n" for x, y, z in _BOX_V) + \
        "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in _BOX_F)
    off = "OFF\n8 12 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in _BOX_V) + \
        "".join(f"3 {a} {b} {c}\n" for a, b, c in _BOX_F)
    ply = ("ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
           "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n"
           + "".join(f"{x} {y} {z}\n" for x, y, z in _BOX_V)
           + "".join(f"3 {a} {b} {c}\n" for a, b, c in _BOX_F))
    stl = ["solid box"]
    for a, b, c in _BOX_F:
        stl += ["facet normal 0 0 0", "outer loop"] + [
            "vertex {} {} {}".format(*_BOX_V[i]) for i in (a, b, c)] + ["endloop", "endfacet"]
    stl.append("endsolid box")
    return {".obj": obj, ".off": off, ".ply": ply, ".stl": "\n".join(stl) + "\n"}


MANIFEST_VALID = {
    "format": "sp-meshes",
    "units": "mm",
    "parts": [
        {"name": "lower", "mesh": "box.obj", "translation": [0.0, 0.0, 0.0], "euler_xyz": [0.0, 0.0, 0.0],
         "attributes": ["fragile"]},
        {"name": "upper", "mesh": "box.obj", "pose": [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0], "scale": 1.0,
         "attributes": ["fastener", "tool(socket_10)", "mass(0.2)"]},
    ],
}
"""A valid two-part manifest (two unit cubes, one on the other) next to ``box.obj``."""

_MANIFEST_KEYS = ("format", "units", "parts", "source", "notes", "name", "mesh", "translation",
                  "euler_xyz", "quaternion", "pose", "scale", "attributes")


def _small_files(folder: Path, pattern: str, limit: int = 40_000) -> list[str]:
    return [p.read_text(encoding="latin-1") for p in sorted(folder.rglob(pattern)) if p.stat().st_size <= limit]


# ==================================================================================== running


class Hang(BaseException):
    """Raised by :func:`deadline` (a BaseException, so that a reader's ``except Exception`` cannot
    turn it into an error message)."""


class deadline:
    """``with deadline(seconds):`` raises :class:`Hang` in the block after ``seconds`` (SIGALRM;
    the main thread only; code inside a C call is interrupted when it returns)."""

    def __init__(self, seconds: float):
        self.seconds = seconds

    def _fire(self, *_):
        raise Hang(f"no answer within {self.seconds} s")

    def __enter__(self):
        self.old = signal.signal(signal.SIGALRM, self._fire)
        signal.setitimer(signal.ITIMER_REAL, self.seconds)
        return self

    def __exit__(self, *exc):
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self.old)
        return False


@dataclasses.dataclass
class Outcome:
    kind: str
    """``loaded``, ``rejected``, ``rejected-unnamed``, ``unexpected`` or ``hang``."""
    detail: str = ""
    where: str = ""


def classify(fn, path: Path, seconds: float) -> Outcome:
    """Run ``fn(path)`` and say how it ended."""
    from sp.errors import SpError
    try:
        with deadline(seconds):
            fn(path)
    except Hang as e:
        return Outcome("hang", str(e), _where(e))
    except SpError as e:
        msg = str(e)
        named = str(path) in msg or path.name in msg
        return Outcome("rejected" if named else "rejected-unnamed", msg[:300])
    except RecursionError as e:
        return Outcome("unexpected", f"RecursionError: {str(e)[:200]}", _where(e))
    except Exception as e:  # noqa: BLE001 - this is what is being counted
        return Outcome("unexpected", f"{type(e).__name__}: {str(e)[:200]}", _where(e))
    return Outcome("loaded")


def _where(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    own = [f for f in tb if "/sp/" in f.filename or "/planners/" in f.filename]
    f = (own or tb or [None])[-1]
    if f is None:
        return ""
    name = f.filename.split("/work/main/")[-1] if "/work/main/" in f.filename else Path(f.filename).name
    return f"{name}:{f.lineno} in {f.name}"


def _scene(path: Path) -> None:
    """Load a scene and build its collision world (every part meshed and eroded)."""
    import sp
    from sp.world import World
    asm = sp.load(path)
    try:
        World(asm)
    except ValueError as e:  # World's own errors are ValueError (a bad tolerance); sp.plan turns
        from sp.errors import SceneError  # them into PlanningError: count them as rejections
        raise SceneError(f"{path}: {e}") from None


def _urdf(path: Path) -> None:
    from sp.robot import Robot
    Robot.from_urdf(path)


_PLAN_SCENE: dict = {}


def _plan_scene():
    """A small scene (a bolted assembly) and the plan sp makes for it, once."""
    if not _PLAN_SCENE:
        from sp import generators as G
        from sp.search import plan
        asm = G.bolted_assembly(1, faces=1, max_plates=1, max_bolts=1)
        p = plan(asm, reproducible=True)
        _PLAN_SCENE["asm"] = asm
        _PLAN_SCENE["plan"] = p.to_json()
    return _PLAN_SCENE["asm"], _PLAN_SCENE["plan"]


def _plan(path: Path) -> None:
    from sp.check import check
    from sp.plan import Plan
    asm, _ = _plan_scene()
    p = Plan.load(path)
    check(asm, p)


# ------------------------------------------------------------------------------------ inputs


def _inputs_sp(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    if kind == "mutated":
        return ".sp", mutate_text(rng.choice(corpus["sp"]), rng).encode("utf-8", "surrogatepass")
    if kind == "mutated lines":
        return ".sp", mutate_lines(rng.choice(corpus["sp"]), rng).encode()
    alphabet = "abcdefxyz_0123456789()[],.-%E \n" if rng.random() < 0.8 else string.printable
    return ".sp", "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 400))).encode()


def _inputs_iges(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    base = rng.choice(corpus["iges"])
    if kind == "mutated":
        return ".igs", mutate_text(base, rng, extreme=True).encode("latin-1", "replace")
    if kind == "mutated lines":
        return ".igs", mutate_lines(base, rng).encode("latin-1")
    lines = base.split("\n")
    # random: keep the card layout, random data columns
    out = []
    for ln in lines[: rng.randint(1, len(lines))]:
        data = "".join(rng.choice(string.digits + ",;.-+EH ") for _ in range(72 if len(ln) >= 72 else len(ln)))
        out.append(data + ln[72:])
    return ".igs", "\n".join(out).encode("latin-1")


def _inputs_mesh(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    suf = rng.choice([".obj", ".off", ".ply", ".stl"])
    text = corpus["mesh"][suf]
    if kind == "mutated":
        return suf, mutate_text(text, rng, extreme=False).encode("utf-8", "replace")
    if kind == "mutated, extreme numbers":
        return suf, mutate_text(text, rng, extreme=True).encode("utf-8", "replace")
    if kind == "mutated lines":
        return suf, mutate_lines(text, rng).encode()
    n = rng.randint(0, 600)
    if rng.random() < 0.5:
        return suf, bytes(rng.randrange(256) for _ in range(n))
    return suf, ("".join(rng.choice("vf 0123456789.-\n") for _ in range(n))).encode()


def _inputs_manifest(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    as_json = rng.random() < 0.4
    if kind == "mutated, typed":
        doc = mutate_tree(MANIFEST_VALID, rng, typed=True, no_none=not as_json)
    elif kind == "mutated":
        doc = mutate_tree(MANIFEST_VALID, rng, keys=_MANIFEST_KEYS, no_none=not as_json)
    else:
        text = json.dumps(MANIFEST_VALID) if as_json else toml_dumps(MANIFEST_VALID)
        return (".json" if as_json else ".toml"), mutate_text(text, rng).encode("utf-8", "replace")
    if as_json:
        return ".json", json.dumps(doc).encode()
    return ".toml", toml_dumps(doc).encode() if isinstance(doc, dict) else b"x = 1\n"


def _inputs_urdf(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    if kind == "mutated, numbers":
        return ".urdf", mutate_xml(SMALL_URDF, rng, numeric_only=True).encode()
    if kind == "mutated":
        return ".urdf", mutate_xml(SMALL_URDF, rng).encode()
    return ".urdf", mutate_text(rng.choice(corpus["urdf"]), rng).encode("utf-8", "replace")


def _inputs_plan(rng: random.Random, kind: str, corpus) -> tuple[str, bytes]:
    _, valid = _plan_scene()
    if kind == "mutated, typed":
        return ".json", json.dumps(mutate_tree(valid, rng, typed=True, extreme=False)).encode()
    if kind == "mutated":
        keys = ("part", "parts", "reason", "blocked_by", "tried", "target", "robot", "joints", "units")
        return ".json", json.dumps(mutate_tree(valid, rng, keys=keys)).encode()
    return ".json", mutate_text(json.dumps(valid, indent=1), rng).encode("utf-8", "replace")


# ------------------------------------------------------------------------------------ hostile


def _hostile(tmp: Path) -> list[tuple[str, str, Path]]:
    """Hand-made hostile inputs at small sizes: ``(reader, label, path)``."""
    out = []

    def put(reader, label, name, data):
        p = tmp / "hostile" / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data if isinstance(data, bytes) else data.encode())
        out.append((reader, label, p))
        return p

    sq = "c(polygon([line(start(0,0,0),end(1,0,0)),line(start(1,0,0),end(1,1,0)),line(start(1,1,0),end(0,1,0)),line(start(0,1,0),end(0,0,0))]))."
    n = 5_000
    put("sp", "Boolean tree 5,000 deep (the same box), read and meshed", "deep.sp",
        "p(" + "union(" * n + "lexsolid(c,0,0,1)" + ",lexsolid(c,0,0,1))" * n + ").\n" + sq + "\n")
    put("sp", "reference cycle", "cycle.sp", "p(union(q, r)).\nq(union(p, r)).\nr(lexsolid(c,0,0,1)).\n" + sq + "\n")
    big = tmp / "hostile" / "big.sp"
    big.parent.mkdir(parents=True, exist_ok=True)
    with open(big, "wb") as f:
        f.truncate(200 * 2 ** 20)   # sparse: 200 MiB that take no disk
    out.append(("sp", "200 MiB file (sparse)", big))
    # IGES: a 180 tree that refers to itself, and 2^30-fold sharing
    sys.path.insert(0, str(REPO / "tests"))
    try:
        from test_iges import build  # the tests' tiny IGES builder
    except Exception:  # noqa: BLE001 - the tests are not installed with sp
        build = None
    if build is not None:
        put("iges", "180 tree that refers to itself", "cycle.igs",
            build([(158, "1.", {"status": "00010000"}), (180, "3,-3,-1,1", {})]))
        recs = [(158, "1.", {"status": "00010000"})]
        for k in range(30):
            recs.append((180, f"3,-{2 * k + 1},-{2 * k + 1},1", {"status": "00010000" if k < 29 else "00000000"}))
        put("iges", "2^30-fold shared tree", "sharing.igs", build(recs))
    bigi = tmp / "hostile" / "big.igs"
    with open(bigi, "wb") as f:
        f.truncate(200 * 2 ** 20)
    out.append(("iges", "200 MiB file (sparse)", bigi))
    v = box_mesh_texts()[".obj"]
    put("mesh", "coordinates of 1e150", "huge150.obj",
        re.sub(r"^v (.*)$", lambda mt: "v " + " ".join(f"{float(x) * 1e150!r}" for x in mt.group(1).split()), v,
               flags=re.M))
    put("mesh", "coordinates of 1e200", "huge200.obj",
        re.sub(r"^v (.*)$", lambda mt: "v " + " ".join(f"{float(x) * 1e200!r}" for x in mt.group(1).split()), v,
               flags=re.M))
    put("mesh", "a cube with a face missing", "open.obj", "\n".join(v.splitlines()[:-1]) + "\n")
    put("manifest", "arrays nested 50,000 deep (TOML)", "deep.toml", "x = " + "[" * 50_000 + "]" * 50_000 + "\n")
    put("manifest", "arrays nested 100,000 deep (JSON)", "deep.json", "[" * 100_000 + "]" * 100_000)
    put("manifest", "not UTF-8 (JSON)", "latin.json", b'{"parts": "\xff"}')
    cyc = SMALL_URDF.replace('<parent link="base_link"/><child link="upper"/>',
                             '<parent link="fore"/><child link="upper"/>')
    put("urdf", "joint cycle (upper -> fore -> upper)", "cycle.urdf", cyc)
    put("urdf", "XML entity expansion (billion laughs)", "laughs.urdf",
        '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">' + "".join(
            f'<!ENTITY {chr(98 + k)} "' + f"&{chr(97 + k)};" * 10 + '">' for k in range(8))
        + ']><robot name="&i;"/>')
    put("urdf", "cylinder without a radius", "noradius.urdf",
        SMALL_URDF.replace('<cylinder radius="0.06" length="0.1"/>', '<cylinder length="0.1"/>'))
    put("urdf", "elements nested 100,000 deep", "deep.urdf", "<robot>" + "<a>" * 100_000 + "</a>" * 100_000 + "</robot>")
    _, valid = _plan_scene()
    d = json.loads(json.dumps(valid))
    d["steps"][0]["path"] = d["steps"][0]["path"][:1] + [[0.0, 0.0, 50.0, 1, 0, 0, 0], [1e12, -1e9, 0.0, 1, 0, 0, 0]]
    put("plan", "a segment 1e12 long", "long.json", json.dumps(d))
    d = json.loads(json.dumps(valid))
    d["steps"][0]["path"][-1][0] = 1e308
    d["steps"][0]["path"][-1][1] = 1e308
    put("plan", "a pose at 1e308", "huge.json", json.dumps(d))
    put("plan", "arrays nested 100,000 deep", "deep.json", "[" * 100_000 + "]" * 100_000)
    d = json.loads(json.dumps(valid))
    d["unresolved"] = [{"part": "base", "reason": "blocked", "blocked_by": 5}]
    put("plan", "blocked_by is a number", "blocked_by.json", json.dumps(d))
    return out


READERS = {
    "sp": (".sp scenes", _scene, _inputs_sp, ("mutated", "mutated lines", "random")),
    "iges": ("IGES scenes", _scene, _inputs_iges, ("mutated", "mutated lines", "random")),
    "mesh": ("mesh files (.obj .off .ply .stl)", _scene, _inputs_mesh,
             ("mutated", "mutated, extreme numbers", "mutated lines", "random")),
    "manifest": ("mesh manifests (scene.toml / scene.json)", _scene, _inputs_manifest,
                 ("mutated, typed", "mutated", "mutated text")),
    "urdf": ("URDF robots", _urdf, _inputs_urdf, ("mutated, numbers", "mutated", "mutated text")),
    "plan": ("plan JSON (sp check)", _plan, _inputs_plan, ("mutated, typed", "mutated", "mutated text")),
}
"""``key: (label, run(path), make_input(rng, kind, corpus) -> (suffix, bytes), kinds)``."""


def _corpus() -> dict:
    sp_files = _small_files(REPO / "scenes", "*.sp") + _small_files(REPO / "tests" / "data" / "sp", "*.sp")
    iges_files = _small_files(REPO / "tests" / "data" / "iges", "*.igs")
    urdf = [SMALL_URDF] + _small_files(REPO / "scenes" / "robots", "*.urdf", limit=200_000)
    return {"sp": sp_files, "iges": iges_files, "mesh": box_mesh_texts(), "urdf": urdf}


def run(seconds: float, seed: int, per_input: float, only=None) -> dict:
    import logging
    logging.getLogger("sp").setLevel(logging.CRITICAL)  # repairs and skipped-entity notes
    corpus = _corpus()
    tmp = Path(tempfile.mkdtemp(prefix="sp-robustness-"))
    rows = []
    failures = []
    try:
        (tmp / "box.obj").write_text(box_mesh_texts()[".obj"])
        readers = [k for k in READERS if only is None or k in only]
        share = seconds / max(1, sum(len(READERS[k][3]) for k in readers))
        for key in readers:
            label, fn, make, kinds = READERS[key]
            for kind in kinds:
                rng = random.Random(f"{seed}:{key}:{kind}")
                counts = {"loaded": 0, "rejected": 0, "rejected-unnamed": 0, "unexpected": 0, "hang": 0}
                t_end = time.monotonic() + share
                n = 0
                while time.monotonic() < t_end:
                    suf, data = make(rng, kind, corpus)
                    name = "scene" + suf if key == "manifest" else f"input_{n}{suf}"
                    path = tmp / name
                    path.write_bytes(data)
                    o = classify(fn, path, per_input)
                    counts[o.kind] += 1
                    n += 1
                    if o.kind in ("unexpected", "hang", "rejected-unnamed"):
                        _record(failures, key, kind, o, data)
                    path.unlink(missing_ok=True)
                rows.append({"reader": key, "label": label, "kind": kind, "tried": n, **counts})
                print(f"{label:45s} {kind:26s} {n:6d} tried  {counts}", flush=True)
        hostile = [h for h in _hostile(tmp) if only is None or h[0] in only]
        for key, what, path in hostile:
            fn = READERS[key][1]
            if key == "manifest":  # a manifest is named scene.* and sits next to box.obj
                p2 = tmp / ("scene" + path.suffix)
                shutil.copyfile(path, p2)
                path = p2
            t0 = time.perf_counter()
            o = classify(fn, path, max(per_input, 20.0))
            dt = time.perf_counter() - t0
            rows.append({"reader": key, "label": READERS[key][0], "kind": f"hostile: {what}", "tried": 1,
                         "loaded": int(o.kind == "loaded"), "rejected": int(o.kind == "rejected"),
                         "rejected-unnamed": int(o.kind == "rejected-unnamed"),
                         "unexpected": int(o.kind == "unexpected"), "hang": int(o.kind == "hang"),
                         "seconds": round(dt, 2), "message": o.detail[:160]})
            print(f"hostile {key:9s} {what:45s} {o.kind:10s} {dt:6.2f} s  {o.detail[:100]}", flush=True)
            if o.kind in ("unexpected", "hang", "rejected-unnamed"):
                data = path.read_bytes()[:20000] if path.stat().st_size < 2 ** 20 else b"(a large file)"
                _record(failures, key, f"hostile: {what}", o, data)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"rows": rows, "failures": failures}


def _record(failures: list, key: str, kind: str, o: Outcome, data: bytes) -> None:
    """Count a failure under its signature; the first input that caused it is kept (its first
    20,000 bytes) in the JSON results."""
    sig = (key, o.kind, o.detail.split(":")[0], o.where)
    for f in failures:
        if f["signature"] == list(sig):
            f["count"] += 1
            return
    failures.append({"signature": list(sig), "reader": key, "kind": kind, "outcome": o.kind,
                     "exception": o.detail, "where": o.where, "count": 1,
                     "input": data[:20000].decode("utf-8", "backslashreplace")})


def markdown(res: dict, env: dict) -> str:
    out = ["# Robustness of the readers", "",
           f"Made by `{env['command']}` on {env['date']} (commit {env['commit']}), {env['machine']}; "
           f"{env['seconds']:.0f} s, seed {env['seed']}, {env['per_input']} s per input, memory limit "
           f"{env['memory']} GiB.", "",
           "Each input is run through what sp does with it: a scene is loaded and its collision world "
           "built (every part meshed and eroded); a URDF is loaded as a robot; a plan is read and "
           "checked against its scene. *Rejected* means an `SpError` whose message names the file; "
           "*unexpected* is any other exception, *hang* no answer in time (both are bugs).", "",
           "| reader | input | tried | loaded | rejected (SpError naming the file) | SpError without the file | unexpected | hangs |",
           "|---|---|---|---|---|---|---|---|"]
    tot = {"tried": 0, "loaded": 0, "rejected": 0, "rejected-unnamed": 0, "unexpected": 0, "hang": 0}
    for r in res["rows"]:
        kind = r["kind"] + (f" ({r['seconds']} s)" if "seconds" in r else "")
        out.append(f"| {r['label']} | {kind} | {r['tried']} | {r['loaded']} | {r['rejected']} | "
                   f"{r['rejected-unnamed']} | {r['unexpected']} | {r['hang']} |")
        for k in tot:
            tot[k] += r[k]
    out.append(f"| **all** | | **{tot['tried']}** | **{tot['loaded']}** | **{tot['rejected']}** | "
               f"**{tot['rejected-unnamed']}** | **{tot['unexpected']}** | **{tot['hang']}** |")
    out += ["", f"Unexpected exceptions: **{tot['unexpected']}**; hangs: **{tot['hang']}**.", ""]
    if res["failures"]:
        out += ["## What failed", "",
                "One line per distinct failure (reader, outcome, exception type, where it was raised); "
                "the first input that caused each is in `robustness.json` (`failures[].input`).", "",
                "| reader | input | outcome | count | exception | raised at |", "|---|---|---|---|---|---|"]
        for f in res["failures"]:
            exc = f["exception"].replace("|", "\\|").replace("\n", " ")[:140]
            out.append(f"| {f['reader']} | {f['kind']} | {f['outcome']} | {f['count']} | {exc} | {f['where']} |")
        out.append("")
    hostile = [r for r in res["rows"] if r["kind"].startswith("hostile")]
    if hostile:
        out += ["## Hostile inputs (small stand-ins)", "",
                "| reader | input | outcome | seconds | message |", "|---|---|---|---|---|"]
        for r in hostile:
            outcome = next(k for k in ("loaded", "rejected", "rejected-unnamed", "unexpected", "hang") if r[k])
            out.append(f"| {r['reader']} | {r['kind'][9:]} | {outcome} | {r['seconds']} | "
                       f"{r['message'].replace('|', '/')[:120]} |")
        out.append("")
    return "\n".join(out)


def _git() -> str:
    import subprocess
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=REPO).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=REPO).stdout.strip()
        return head + (" (with uncommitted changes)" if dirty else "")
    except OSError:
        return "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=180.0, help="time for the generated inputs, all readers")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-input", type=float, default=10.0, help="seconds before an input counts as a hang")
    ap.add_argument("--memory", type=float, default=6.0, help="address-space limit, GiB")
    ap.add_argument("--only", nargs="*", choices=list(READERS), help="these readers only")
    ap.add_argument("--out", default=str(HERE / "results"))
    a = ap.parse_args(argv)
    lim = int(a.memory * 2 ** 30)
    resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 1000))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    res = run(a.seconds, a.seed, a.per_input, a.only)
    env = {"command": "python benchmarks/robustness.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "commit": _git(), "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python "
           f"{platform.python_version()}", "seconds": time.time() - t0, "seed": a.seed,
           "per_input": a.per_input, "memory": a.memory}
    (out / "robustness.json").write_text(json.dumps({"environment": env, **res}, indent=1) + "\n")
    md = markdown(res, env)
    (out / "robustness.md").write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
