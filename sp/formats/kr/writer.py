"""``.sp`` text of an assembly: one fact per line in the seed's layout (the part, then its subparts,
curves and lines, depth-first), iteratively; names quoted where they must be. The format:
:mod:`sp.formats.kr`."""

from __future__ import annotations

import math
from pathlib import Path

from ... import model as m
from ...errors import SceneError
from ...io import atomic_write
from .syntax import ATOM, RESERVED, quote

__all__ = ["dumps", "write"]


def _num(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise SceneError(f"cannot write the non-finite number {x!r}")
    return repr(x)


def _vec(name: str, v) -> str:
    return f"{name}({', '.join(_num(x) for x in v)})"


def _check_name(s, what: str) -> str:
    """A name the writer can write (quoted where it must be): any non-empty text."""
    if not isinstance(s, str) or not s:
        raise SceneError(f"{what} {s!r} is not a name (a name is non-empty text)")
    return s


def _check_atom(s: str, what: str, reserved_ok: bool = False) -> str:
    if not isinstance(s, str) or not ATOM.match(s) or (s in RESERVED and not reserved_ok):
        raise SceneError(f"{what} '{s}' is not a valid .sp name (a lowercase letter, then letters, "
                         "digits and '_'; not a reserved word)")
    return s


class _Namer:
    def __init__(self, taken: set[str]):
        self.taken = set(taken)
        self.counters: dict[str, int] = {}
        self.by_id: dict[int, str] = {}
        self.owner: dict[str, int] = {}

    def name(self, obj, prefix: str) -> tuple[str, bool]:
        """The name of ``obj`` and whether it is new (not yet written)."""
        key = id(obj)
        if key in self.by_id:
            return self.by_id[key], False
        nm = getattr(obj, "name", None)
        if isinstance(nm, str) and nm and self.owner.get(nm, key) == key:
            chosen = nm
        else:
            k = self.counters.get(prefix, 0)
            while True:
                k += 1
                cand = f"{prefix}_{k}"
                if cand not in self.taken and cand not in self.owner:
                    break
            self.counters[prefix] = k
            chosen = cand
        self.by_id[key] = chosen
        self.owner[chosen] = key
        self.taken.add(chosen)
        return chosen, True


def dumps(assembly: m.Assembly) -> str:
    """The ``.sp`` text of an assembly (CSG parts only)."""
    taken: set[str] = set()
    for p in assembly.parts:
        _check_name(p.name, "part name")
        if p.solid is None:
            raise SceneError(f"part '{p.name}' is a mesh; the .sp format holds CSG parts only "
                             "(write a mesh format instead)")
        taken.add(p.name)
    for o in _unique_nodes(p.solid for p in assembly.parts):
        for sub in _named_children(o):
            if getattr(sub, "name", None):
                taken.add(sub.name)
        if getattr(o, "name", None):
            taken.add(o.name)
    namer = _Namer(set())
    # part names own themselves first
    for p in assembly.parts:
        namer.owner[p.name] = -1
    out: list[str] = [f"partlist([{', '.join(quote(p.name) for p in assembly.parts)}])."]
    if assembly.units is not None:
        out.append(f"units({assembly.units}).")
    namer.taken |= taken
    for p in assembly.parts:
        attrs = ""
        if p.attributes:
            attrs = ", attributes([" + ", ".join(_attr(a) for a in p.attributes) + "])"
        top = p.solid
        pending: list = []
        if top.name == p.name or top.name is None or id(top) in namer.by_id or \
                (top.name in namer.owner and namer.owner[top.name] not in (id(top),)):
            if id(top) in namer.by_id:
                out.append(f"{quote(p.name)}({quote(namer.by_id[id(top)])}{attrs}).")
            else:
                namer.by_id[id(top)] = p.name
                namer.owner[p.name] = id(top)
                out.append(f"{quote(p.name)}({_body(top, namer, pending)}{attrs}).")
        else:
            ref, new = namer.name(top, "subpart")
            out.append(f"{quote(p.name)}({quote(ref)}{attrs}).")
            if new:
                pending.append((ref, top))
        _emit(pending, namer, out)
    return "\n".join(out) + "\n"


def _unique_nodes(roots):
    """Every node of the trees once, depth-first (a subtree shared by many parents, or used twice
    by one, is visited once: ``m.walk`` would visit it once per path, exponentially often)."""
    seen: set[int] = set()
    stack = list(roots)[::-1]
    while stack:
        n = stack.pop()
        if id(n) in seen:
            continue
        seen.add(id(n))
        yield n
        if isinstance(n, m.Boolean):
            stack.append(n.b)
            stack.append(n.a)


def write(assembly: m.Assembly, path) -> None:
    """Write an assembly as ``.sp`` (atomically: a temporary file, then a rename)."""
    atomic_write(Path(path), dumps(assembly).encode())


def _attr(a: m.Attribute) -> str:
    # inside attributes([...]) any atom reads back, reserved words included (size(3), type(m6))
    _check_atom(a.name, "attribute", reserved_ok=True)
    if not a.args:
        return a.name
    args = []
    for x in a.args:
        if isinstance(x, str):
            args.append(_check_atom(x, "attribute argument", reserved_ok=True))
        elif isinstance(x, (int, float)) and not isinstance(x, bool):
            args.append(_num(x))
        else:
            raise SceneError(f"attribute '{a.name}' has the argument {x!r}; .sp attributes hold names "
                             "and numbers")
    return f"{a.name}({', '.join(args)})"


def _named_children(o):
    if isinstance(o, m.LexSolid):
        yield o.curve
        yield from _curve_children(o.curve)
    elif isinstance(o, m.RevSolid):
        yield o.axis
        yield o.curve
        yield from _curve_children(o.curve)


def _curve_children(c):
    if isinstance(c, m.Polygon):
        yield from c.lines
    elif isinstance(c, m.Composite):
        for s in c.curves:
            yield s
            yield from _curve_children(s)


def _emit(pending: list, namer: _Namer, out: list[str]) -> None:
    """Write the pending (name, entity) facts depth-first, in pre-order, iteratively."""
    stack = list(reversed(pending))
    while stack:
        name, obj = stack.pop()
        kids: list = []
        out.append(f"{quote(name)}({_body(obj, namer, kids)}).")
        stack.extend(reversed(kids))


def _body(obj, namer: _Namer, kids: list) -> str:
    """The text of one entity with its operands as references; new operands go to ``kids``."""

    def ref(x, prefix):
        nm, new = namer.name(x, prefix)
        if new:
            kids.append((nm, x))
        return quote(nm)

    if isinstance(obj, m.Boolean):
        op = {m.Union: "union", m.Intersection: "intersection", m.Difference: "difference"}[type(obj)]
        return f"{op}({ref(obj.a, 'subpart')}, {ref(obj.b, 'subpart')})"
    if isinstance(obj, m.LexSolid):
        return f"lexsolid({ref(obj.curve, 'curve')}, {', '.join(_num(x) for x in obj.vector)})"
    if isinstance(obj, m.RevSolid):
        return (f"revsolid({ref(obj.axis, 'line')}, {ref(obj.curve, 'curve')}, "
                f"{_num(obj.start_angle)}, {_num(obj.end_angle)})")
    if isinstance(obj, m.Line):
        return f"{_vec('start', obj.start)}, {_vec('end', obj.end)}"
    if isinstance(obj, m.Polygon):
        return f"polygon([{', '.join(ref(ln, 'line') for ln in obj.lines)}])"
    if isinstance(obj, m.Circle):
        s = f"circarc({_vec('center', obj.center)}, radius({_num(obj.radius)})"
        if obj.normal is not None:
            s += f", {_vec('normal', obj.normal)}"
        return s + ")"
    if isinstance(obj, m.Conic):
        s = (f"conicarc(type({obj.kind}), coefficients({', '.join(_num(x) for x in obj.coefficients)}), "
             f"{_vec('locus', obj.locus)}")
        if obj.normal is not None:
            s += f", {_vec('normal', obj.normal)}"
        if obj.start is not None:
            s += f", {_vec('start', obj.start)}, {_vec('end', obj.end)}"
        return s + ")"
    if isinstance(obj, m.Composite):
        items = [ref(s, "line" if isinstance(s, m.Line) else "curve") for s in obj.curves]
        return f"composite([{', '.join(items)}])"
    if isinstance(obj, m.Block):
        return (f"block({_vec('size', obj.size)}, {_vec('corner', obj.corner)}, "
                f"{_vec('xaxis', obj.x_axis)}, {_vec('zaxis', obj.z_axis)})")
    if isinstance(obj, m.Wedge):
        return (f"wedge({_vec('size', obj.size)}, topx({_num(obj.top_x)}), {_vec('corner', obj.corner)}, "
                f"{_vec('xaxis', obj.x_axis)}, {_vec('zaxis', obj.z_axis)})")
    if isinstance(obj, m.Cylinder):
        return (f"cylinder(height({_num(obj.height)}), radius({_num(obj.radius)}), "
                f"{_vec('center', obj.center)}, {_vec('axis', obj.axis)})")
    if isinstance(obj, m.ConeFrustum):
        return (f"cone(height({_num(obj.height)}), radius({_num(obj.radius)}), "
                f"topradius({_num(obj.top_radius)}), {_vec('center', obj.center)}, {_vec('axis', obj.axis)})")
    if isinstance(obj, m.Sphere):
        return f"sphere(radius({_num(obj.radius)}), {_vec('center', obj.center)})"
    if isinstance(obj, m.Torus):
        return (f"torus(major({_num(obj.major)}), minor({_num(obj.minor)}), {_vec('center', obj.center)}, "
                f"{_vec('axis', obj.axis)})")
    if isinstance(obj, m.Ellipsoid):
        return (f"ellipsoid({_vec('lengths', obj.lengths)}, {_vec('center', obj.center)}, "
                f"{_vec('xaxis', obj.x_axis)}, {_vec('zaxis', obj.z_axis)})")
    raise SceneError(f"cannot write {type(obj).__name__} to .sp")
