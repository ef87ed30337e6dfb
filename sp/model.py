"""The seed's knowledge representation as immutable values.

A part is a tree: leaves are primitives (solids of linear extrusion and of revolution over planar
curves, and the IGES CSG primitives), inner nodes are the Boolean operators union, intersection and
difference. Curves are lines, polygons, circles, conic arcs and composite curves. Everything is a
frozen dataclass holding read-only ``float64`` numpy arrays; values compare by geometry (the optional
``name`` of an entity, kept so that a written file keeps the names it was read with, takes no part in
equality).

This module does no I/O and no geometry kernels: see :mod:`sp.formats`, :mod:`sp.mesh` and
:mod:`sp.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Iterator, Literal, Union

import numpy as np

__all__ = [
    "Line", "Polygon", "Circle", "Conic", "Composite", "Curve",
    "LexSolid", "RevSolid", "Block", "Wedge", "Cylinder", "ConeFrustum", "Sphere", "Torus", "Ellipsoid",
    "Primitive", "Union", "Intersection", "Difference", "Boolean", "Node",
    "Attribute", "MeshData", "Part", "Assembly", "walk", "primitives", "UNITS", "UNIT_METRES", "plain_name",
]

#: Length units a scene may declare, and their size in metres.
UNIT_METRES: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "inch": 0.0254}
UNITS = tuple(UNIT_METRES)


def vec3(x, what: str = "vector") -> np.ndarray:
    """A read-only ``(3,) float64`` copy of ``x``."""
    a = np.array(x, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"{what} needs 3 numbers, got {a.shape[0]}")
    a.setflags(write=False)
    return a


def _frozen(a, shape_tail: tuple[int, ...] = (), dtype=np.float64) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    if shape_tail and arr.shape[1:] != shape_tail:
        raise ValueError(f"expected shape (n, {', '.join(map(str, shape_tail))}), got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
            and a.shape == b.shape and bool(np.array_equal(a, b))
        )
    return a == b


def _compared(v):
    return [getattr(v, f.name) for f in fields(v) if f.compare]


class _Value:
    """Equality and hashing over the compared fields, numpy arrays included.

    Both walk the tree with an explicit stack, so that trees 100,000 deep compare and hash without
    hitting the recursion limit; a value's hash is computed once and kept.
    """

    __slots__ = ()

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        stack = [(self, other)]
        done: set[tuple[int, int]] = set()
        while stack:
            a, b = stack.pop()
            if a is b:
                continue
            if isinstance(a, _Value):
                key = (id(a), id(b))
                if key in done:
                    continue  # shared subtrees: each pair of nodes is compared once
                done.add(key)
            if type(a) is not type(b):
                return False
            if isinstance(a, _Value):
                stack.extend(zip(_compared(a), _compared(b)))
            elif isinstance(a, tuple):
                if len(a) != len(b):
                    return False
                stack.extend(zip(a, b))
            elif not _same(a, b):
                return False
        return True

    def __hash__(self) -> int:
        cached = self.__dict__.get("_hash")
        if cached is not None:
            return cached
        # post-order over the values below that have no hash yet (each shared node once)
        stack: list[tuple[object, bool]] = [(self, False)]
        while stack:
            v, ready = stack.pop()
            if isinstance(v, _Value):
                if "_hash" in v.__dict__:
                    continue
                if ready:
                    items = [_hash_item(x) for x in _compared(v)]
                    object.__setattr__(v, "_hash", hash((type(v).__name__, *items)))
                    continue
                stack.append((v, True))
                stack.extend((x, False) for x in _compared(v))
            elif isinstance(v, tuple):
                stack.extend((x, False) for x in v)
        return self.__dict__["_hash"]


def _hash_item(x):
    if isinstance(x, np.ndarray):
        return x.tobytes()
    if isinstance(x, _Value):
        return x.__dict__["_hash"]
    if isinstance(x, tuple):
        return tuple(_hash_item(y) for y in x)
    return x


def _name_field():
    return field(default=None, compare=False, kw_only=True)


# --------------------------------------------------------------------------------------------- curves


@dataclass(frozen=True, eq=False)
class Line(_Value):
    """A straight segment from ``start`` to ``end``, each ``(3,) float``."""

    start: np.ndarray
    end: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", vec3(self.start, "line start"))
        object.__setattr__(self, "end", vec3(self.end, "line end"))

    @property
    def vector(self) -> np.ndarray:
        """``end - start``, ``(3,) float``."""
        return self.end - self.start


@dataclass(frozen=True, eq=False)
class Polygon(_Value):
    """A closed chain of coplanar lines; each line starts where the previous one ends."""

    lines: tuple[Line, ...]
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "lines", tuple(self.lines))

    @property
    def points(self) -> np.ndarray:
        """The corner points in order, ``(n, 3) float`` (the start of each line)."""
        return np.array([ln.start for ln in self.lines])


@dataclass(frozen=True, eq=False)
class Circle(_Value):
    """A full circle (the seed's ``circarc``).

    ``normal`` (``(3,) float`` or None) gives its plane; without it the plane comes from the solid
    that uses it (perpendicular to a lexsolid's vector, or containing a revsolid's axis).
    """

    center: np.ndarray
    radius: float
    normal: np.ndarray | None = None
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", vec3(self.center, "circle centre"))
        object.__setattr__(self, "radius", float(self.radius))
        if self.normal is not None:
            object.__setattr__(self, "normal", vec3(self.normal, "circle normal"))


ConicKind = Literal["ellipse", "parabola", "hyperbola"]


@dataclass(frozen=True, eq=False)
class Conic(_Value):
    """A conic arc ``A x^2 + B xy + C y^2 + D x + E y + F = 0`` in a plane frame at ``locus``.

    The plane frame's x axis is the projection of the world axis least aligned with the normal
    (see :func:`sp.geometry.plane_frame`). An ellipse without ``start``/``end`` is the full ellipse;
    with them it is the arc from ``start`` to ``end`` counter-clockwise about the normal. A parabola
    or hyperbola needs ``start`` and ``end``; as a curve of its own it is closed by the chord.
    """

    kind: ConicKind
    coefficients: np.ndarray
    locus: np.ndarray
    normal: np.ndarray | None = None
    start: np.ndarray | None = None
    end: np.ndarray | None = None
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        c = np.array(self.coefficients, dtype=np.float64).reshape(-1)
        if c.shape != (6,):
            raise ValueError(f"a conic needs 6 coefficients, got {c.shape[0]}")
        c.setflags(write=False)
        object.__setattr__(self, "coefficients", c)
        object.__setattr__(self, "locus", vec3(self.locus, "conic locus"))
        for k in ("normal", "start", "end"):
            v = getattr(self, k)
            if v is not None:
                object.__setattr__(self, k, vec3(v, f"conic {k}"))

    @property
    def is_arc(self) -> bool:
        return self.start is not None


@dataclass(frozen=True, eq=False)
class Composite(_Value):
    """A closed chain of lines and conic arcs (IGES 102)."""

    curves: tuple[Line | Conic, ...]
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "curves", tuple(self.curves))


Curve = Union[Polygon, Circle, Conic, Composite]


# ----------------------------------------------------------------------------------------- primitives


@dataclass(frozen=True, eq=False)
class LexSolid(_Value):
    """A solid of linear extrusion: the planar region of ``curve`` swept along ``vector`` ``(3,)``."""

    curve: Curve
    vector: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "vector", vec3(self.vector, "extrusion vector"))


@dataclass(frozen=True, eq=False)
class RevSolid(_Value):
    """A solid of revolution: ``curve`` revolved about the ``axis`` line from angle ``start_angle``
    to ``end_angle`` (radians, right-handed about ``axis.end - axis.start``); equal angles mean a
    full turn. The curve starts at ``start_angle`` = 0 where it is given."""

    axis: Line
    curve: Curve
    start_angle: float
    end_angle: float
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_angle", float(self.start_angle))
        object.__setattr__(self, "end_angle", float(self.end_angle))

    @property
    def full_turn(self) -> bool:
        return self.start_angle == self.end_angle


@dataclass(frozen=True, eq=False)
class Block(_Value):
    """IGES 150: a box of ``size`` (x, y, z lengths) with one corner at ``corner``, edges along
    ``x_axis``, ``z_axis`` and their cross product."""

    size: np.ndarray
    corner: np.ndarray
    x_axis: np.ndarray
    z_axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        for k in ("size", "corner", "x_axis", "z_axis"):
            object.__setattr__(self, k, vec3(getattr(self, k), f"block {k}"))


@dataclass(frozen=True, eq=False)
class Wedge(_Value):
    """IGES 152: a right-angled wedge: base ``size[0]`` by ``size[1]`` along x, y, height
    ``size[2]`` along z, top edge length ``top_x`` along x (0 <= top_x <= size[0])."""

    size: np.ndarray
    top_x: float
    corner: np.ndarray
    x_axis: np.ndarray
    z_axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        for k in ("size", "corner", "x_axis", "z_axis"):
            object.__setattr__(self, k, vec3(getattr(self, k), f"wedge {k}"))
        object.__setattr__(self, "top_x", float(self.top_x))


@dataclass(frozen=True, eq=False)
class Cylinder(_Value):
    """IGES 154: a right circular cylinder from the face centre ``center`` along ``axis``."""

    height: float
    radius: float
    center: np.ndarray
    axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "center", vec3(self.center, "cylinder centre"))
        object.__setattr__(self, "axis", vec3(self.axis, "cylinder axis"))


@dataclass(frozen=True, eq=False)
class ConeFrustum(_Value):
    """IGES 156: a right circular cone frustum: radius ``radius`` at the face centre ``center``,
    ``top_radius`` (smaller, may be 0) at ``height`` along ``axis``."""

    height: float
    radius: float
    top_radius: float
    center: np.ndarray
    axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        for k in ("height", "radius", "top_radius"):
            object.__setattr__(self, k, float(getattr(self, k)))
        object.__setattr__(self, "center", vec3(self.center, "cone centre"))
        object.__setattr__(self, "axis", vec3(self.axis, "cone axis"))


@dataclass(frozen=True, eq=False)
class Sphere(_Value):
    """IGES 158: a ball."""

    radius: float
    center: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "center", vec3(self.center, "sphere centre"))


@dataclass(frozen=True, eq=False)
class Torus(_Value):
    """IGES 160: a ring torus: tube of radius ``minor`` around a circle of radius ``major``."""

    major: float
    minor: float
    center: np.ndarray
    axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "major", float(self.major))
        object.__setattr__(self, "minor", float(self.minor))
        object.__setattr__(self, "center", vec3(self.center, "torus centre"))
        object.__setattr__(self, "axis", vec3(self.axis, "torus axis"))


@dataclass(frozen=True, eq=False)
class Ellipsoid(_Value):
    """IGES 168: semi-axis ``lengths`` along ``x_axis``, ``z_axis`` x ``x_axis`` and ``z_axis``."""

    lengths: np.ndarray
    center: np.ndarray
    x_axis: np.ndarray
    z_axis: np.ndarray
    name: str | None = _name_field()

    def __post_init__(self) -> None:
        for k in ("lengths", "center", "x_axis", "z_axis"):
            object.__setattr__(self, k, vec3(getattr(self, k), f"ellipsoid {k}"))


Primitive = Union[LexSolid, RevSolid, Block, Wedge, Cylinder, ConeFrustum, Sphere, Torus, Ellipsoid]
PRIMITIVE_TYPES = (LexSolid, RevSolid, Block, Wedge, Cylinder, ConeFrustum, Sphere, Torus, Ellipsoid)


# --------------------------------------------------------------------------------------------- trees


@dataclass(frozen=True, eq=False)
class Union(_Value):  # noqa: F811 - the seed's name for the operator
    """All points in either operand."""

    a: "Node"
    b: "Node"
    name: str | None = _name_field()


@dataclass(frozen=True, eq=False)
class Intersection(_Value):
    """The points common to both operands."""

    a: "Node"
    b: "Node"
    name: str | None = _name_field()


@dataclass(frozen=True, eq=False)
class Difference(_Value):
    """The points of ``a`` that are not in ``b``."""

    a: "Node"
    b: "Node"
    name: str | None = _name_field()


Boolean = (Union, Intersection, Difference)
Node = object  # Primitive | Union | Intersection | Difference (a typing alias kept loose on purpose)


def walk(node) -> Iterator[object]:
    """Every node of a tree once, depth-first, operands left to right (iterative: deep trees are
    fine; a subtree shared by several parents is visited once)."""
    stack = [node]
    seen: set[int] = set()
    while stack:
        n = stack.pop()
        if id(n) in seen:
            continue
        seen.add(id(n))
        yield n
        if isinstance(n, Boolean):
            stack.append(n.b)
            stack.append(n.a)


def primitives(node) -> list[tuple[object, int]]:
    """The leaves of a tree with their polarity: +1 for material, -1 for a cavity (the second operand
    of an odd number of differences)."""
    out: list[tuple[object, int]] = []
    stack = [(node, 1)]
    seen: set[tuple[int, int]] = set()
    while stack:
        n, sign = stack.pop()
        if (id(n), sign) in seen:
            continue  # a shared subtree counts once per polarity
        seen.add((id(n), sign))
        if isinstance(n, Difference):
            stack.append((n.b, -sign))
            stack.append((n.a, sign))
        elif isinstance(n, (Union, Intersection)):
            stack.append((n.b, sign))
            stack.append((n.a, sign))
        else:
            out.append((n, sign))
    return out


# ------------------------------------------------------------------------------------ parts, assembly


@dataclass(frozen=True, eq=False)
class Attribute(_Value):
    """Part knowledge, the seed's ``attributes([...])``: ``fastener``, ``tool(socket_10)``,
    ``mass(0.2)``. ``args`` holds names (str) and numbers (float)."""

    name: str
    args: tuple[str | float, ...] = ()

    def __str__(self) -> str:
        if not self.args:
            return self.name
        return f"{self.name}({', '.join(a if isinstance(a, str) else repr(float(a)) for a in self.args)})"


@dataclass(frozen=True, eq=False)
class MeshData(_Value):
    """A triangle mesh in the assembled pose: ``vertices`` ``(n, 3) float``, ``faces`` ``(m, 3) int``.

    ``closed`` is False for a surface the readers accepted although it does not enclose a volume
    exactly (open, non-manifold, or with overlapping shells): collisions then use its triangles, and
    its volume comes from an approximation (:func:`sp.mesh.mesh_approximation`). ``placement`` says
    how the reader placed the file's geometry (for example the pose file of a data-set folder)."""

    vertices: np.ndarray
    faces: np.ndarray
    source: str | None = field(default=None, compare=False)
    closed: bool = field(default=True, compare=False)
    placement: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _frozen(self.vertices, (3,)))
        object.__setattr__(self, "faces", _frozen(self.faces, (3,), dtype=np.int64))


@dataclass(frozen=True, eq=False)
class Part(_Value):
    """One part of an assembly: a CSG ``solid`` tree or a ``mesh``, and its ``attributes``."""

    name: str
    solid: object | None = None
    mesh: MeshData | None = None
    attributes: tuple[Attribute, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "attributes", tuple(self.attributes))
        if (self.solid is None) == (self.mesh is None):
            raise ValueError(f"part {self.name!r} needs exactly one of a solid tree or a mesh")

    def has_attribute(self, name: str) -> bool:
        return any(a.name == name for a in self.attributes)

    def attribute(self, name: str) -> Attribute | None:
        for a in self.attributes:
            if a.name == name:
                return a
        return None


@dataclass(frozen=True, eq=False)
class Assembly(_Value):
    """The parts of one assembly, in order, and the model's length unit (None: unitless)."""

    parts: tuple[Part, ...]
    units: str | None = None
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(self.parts))
        names = [p.name for p in self.parts]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"duplicate part names: {', '.join(dup)}")
        if self.units is not None and self.units not in UNIT_METRES:
            raise ValueError(f"unknown unit {self.units!r}; use one of {', '.join(UNITS)}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parts)

    def part(self, name: str) -> Part:
        for p in self.parts:
            if p.name == name:
                return p
        raise KeyError(name)

    def __len__(self) -> int:
        return len(self.parts)

    def __iter__(self):
        return iter(self.parts)


def plain_name(name: str | None) -> str | None:
    """``name`` as a plain ``.sp`` name (no quotes needed) (a lowercase letter, then letters, digits and ``_``), or None."""
    if not name:
        return None
    out = []
    for ch in name.strip().lower():
        if ("a" <= ch <= "z") or ("0" <= ch <= "9") or ch == "_":
            out.append(ch)
        elif out and out[-1] != "_":
            out.append("_")
    s = "".join(out).strip("_")
    if not s:
        return None
    if not ("a" <= s[0] <= "z"):
        s = "p_" + s
    return s
