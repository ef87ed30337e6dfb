"""IGES entities to :mod:`sp.model`: the seed's "ingest" step.

Every curve and primitive of the subset is translated, every part is named, every transformation
matrix (chains of 124, 408 placements, 184 item matrices, the Global unit and model-space scale)
is applied so that the assembly lives in one frame, and the reverse-Polish Boolean trees (180) are
folded into :class:`~sp.model.Union`, :class:`~sp.model.Intersection` and
:class:`~sp.model.Difference` trees.

How it works: a solid entity's geometry is built once in its own definition space (memoised by DE,
bottom-up with an explicit stack, so deep trees and pointer cycles give errors, never a
``RecursionError``); a parent places a child by the child's own 124 chain. Curves are built
directly in the space of the solid that uses them. Entities outside the subset are never guessed
at: they are listed in the report, and a part that depends on one (a B-rep solid, a NURBS surface)
is an error that names it.

The round-trip rules that :mod:`sp.formats.iges.writer` relies on (so that ``.sp -> .igs -> .sp``
gives an equal model):

- a circle or conic that a 164 extrudes gets ``normal=None`` when its plane normal points along the
  extrusion direction (the ``.sp`` rule for a missing normal); inside a 162 when its normal is the
  one that the plane through the axis implies (:func:`sp.geometry.revsolid_plane_normal`).
  Otherwise the normal is explicit. A curve that carries an ``sp_normal`` property (406 form 27,
  generic data, which the writer attaches to every curve with an explicit normal) keeps that exact
  normal, provided it points the way the curve's plane does; so explicit normals survive a round
  trip even where they equal the implied one;
- a 162 that carries an ``sp_axis`` property (the exact end point of the model's axis line, along
  the written unit direction) gets that axis line;
- a 102 of only lines is a :class:`~sp.model.Polygon`, anything else a
  :class:`~sp.model.Composite`; a 100 with start = end is a :class:`~sp.model.Circle`, a 100 arc an
  ellipse :class:`~sp.model.Conic` with ``A = C``;
- numbers are used as written: a 124 rotation that is exactly a plane frame leaves conic
  coefficients as they are, a near-unit direction is not normalised, a 162 axis is the line from
  its point to point + direction (or to its ``sp_axis`` end), a 164 vector is ``L * direction``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import IgesError
from .layout import DirectoryEntry, Hollerith, IgesFile, P_WIDTH, parse_int, parse_real

__all__ = ["SkippedEntity", "IgesReport", "Placed", "Unreadable", "IgesContents", "translate",
           "TYPE_NAMES", "UNIT_FLAGS"]

TWO_PI = 2.0 * math.pi

#: Entity type -> short name, used in messages and in ``type_DE`` part names.
TYPE_NAMES: dict[int, str] = {
    0: "null", 100: "circular arc", 102: "composite curve", 104: "conic arc", 106: "copious data",
    108: "plane", 110: "line", 112: "parametric spline curve", 114: "parametric spline surface",
    116: "point", 118: "ruled surface", 120: "surface of revolution", 122: "tabulated cylinder",
    123: "direction", 124: "transformation matrix", 125: "flash", 126: "rational B-spline curve",
    128: "rational B-spline (NURBS) surface", 130: "offset curve", 132: "connect point",
    134: "node", 136: "finite element", 140: "offset surface", 141: "boundary", 142: "curve on a surface",
    143: "bounded surface", 144: "trimmed surface", 150: "block", 152: "right angular wedge",
    154: "right circular cylinder", 156: "right circular cone frustum", 158: "sphere", 160: "torus",
    162: "solid of revolution", 164: "solid of linear extrusion", 168: "ellipsoid",
    180: "Boolean tree", 182: "selected component", 184: "solid assembly",
    186: "manifold solid B-rep object", 190: "plane surface", 192: "right circular cylindrical surface",
    194: "right circular conical surface", 196: "spherical surface", 198: "toroidal surface",
    202: "angular dimension", 204: "curve dimension", 206: "diameter dimension", 208: "flag note",
    210: "general label", 212: "general note", 213: "new general note", 214: "leader (arrow)",
    216: "linear dimension", 218: "ordinate dimension", 220: "point dimension", 222: "radius dimension",
    228: "general symbol", 230: "sectioned area", 302: "associativity definition",
    304: "line font definition", 306: "macro definition", 308: "subfigure definition",
    310: "text font definition", 312: "text display template", 314: "colour definition",
    316: "units data", 320: "network subfigure definition", 322: "attribute table definition",
    402: "associativity instance", 404: "drawing", 406: "property", 408: "singular subfigure instance",
    410: "view", 412: "rectangular array subfigure instance", 414: "circular array subfigure instance",
    416: "external reference", 418: "nodal load/constraint", 420: "network subfigure instance",
    422: "attribute table instance", 430: "solid instance", 502: "vertex list", 504: "edge list",
    508: "loop", 510: "face", 514: "shell",
}

# short names for parts named type_DE
_PART_KIND = {150: "block", 152: "wedge", 154: "cylinder", 156: "cone", 158: "sphere", 160: "torus",
              162: "revsolid", 164: "lexsolid", 168: "ellipsoid", 180: "tree", 184: "assembly",
              430: "instance", 408: "subfigure", 186: "brep"}

#: IGES units flag -> (file unit, model unit, factor from the file unit to the model unit).
UNIT_FLAGS: dict[int, tuple[str, str, float]] = {
    1: ("inch", "inch", 1.0), 2: ("mm", "mm", 1.0), 4: ("foot", "inch", 12.0),
    5: ("mile", "m", 1609.344), 6: ("m", "m", 1.0), 7: ("km", "m", 1000.0),
    8: ("mil", "inch", 0.001), 9: ("micron", "mm", 0.001), 10: ("cm", "cm", 1.0),
    11: ("microinch", "inch", 1e-6),
}
_UNIT_NAMES = {"IN": 1, "INCH": 1, "INCHES": 1, "MM": 2, "MILLIMETER": 2, "MILLIMETRE": 2,
               "FT": 4, "FOOT": 4, "FEET": 4, "MI": 5, "MILE": 5, "M": 6, "METER": 6, "METRE": 6,
               "KM": 7, "MIL": 8, "UM": 9, "MICRON": 9, "MICRONS": 9, "CM": 10, "UIN": 11}
#: The units name sp writes (flag 3) for a model without units.
UNITLESS = "UNITLESS"
#: Generic-data (406 form 27) property names sp writes to carry exact numbers IGES has no field for.
SP_NORMAL = "sp_normal"
SP_AXIS = "sp_axis"

_PRIMITIVES = {150, 152, 154, 156, 158, 160, 162, 164, 168}
_SOLIDS = _PRIMITIVES | {180, 184, 430, 408}
_CURVES = {100, 102, 104, 106, 110}
_BREP = {186, 502, 504, 508, 510, 514}
_SURFACES = {108, 114, 118, 120, 122, 128, 140, 141, 142, 143, 144, 190, 192, 194, 196, 198}
_ANNOTATION = {106, 125, 202, 204, 206, 208, 210, 212, 213, 214, 216, 218, 220, 222, 228, 230}
#: How far a Boolean tree may expand (primitives counted with repetition) before it is refused.
MAX_PRIMITIVES = 1_000_000
MAX_CHAIN = 256
MAX_PLACEMENTS = 200_000


def _unsupported_reason(t: int) -> str:
    """Why a part that depends on an entity of type ``t`` cannot be read."""
    if t == 186:
        return ("a B-rep solid (faces, loops, edges); sp reads CSG solids only (primitives, "
                "extrusions, revolutions and Boolean trees): export the part as CSG, or as a mesh")
    if t in _BREP:
        return "B-rep topology; sp reads CSG solids only"
    if t in _SURFACES:
        return "a surface (NURBS or analytic); sp reads CSG solids only"
    return f"{TYPE_NAMES.get(t, 'an entity type')} is outside the CSG subset sp reads"


def _skip_reason(t: int) -> str:
    if t in _ANNOTATION:
        return "annotation"
    if t in (404, 410, 420):
        return "drawing or view"
    if t in (314,):
        return "colour"
    if t in (304, 310, 312):
        return "display definition (font, template)"
    if t in (402, 406, 422, 322, 302, 316):
        return "property or associativity"
    if t in (116, 132, 123, 134):
        return "point or direction"
    if t in (112, 126, 130):
        return "curve outside the CSG subset"
    if t in _SURFACES:
        return "surface: sp reads CSG solids only"
    if t in _BREP:
        return "B-rep topology: sp reads CSG solids only"
    if t == 0:
        return "null entity"
    if t in (308, 412, 414, 306, 320):
        return "subfigure or macro definition that is not instanced as a solid"
    return "entity type outside the CSG subset"


# ---------------------------------------------------------------------------------------- results


@dataclass(frozen=True)
class SkippedEntity:
    """Entities of one type that were not translated: ``de`` is the first of them, ``des`` all of
    them (``count`` = ``len(des)``), ``reason`` why."""

    type: int
    de: int
    count: int
    reason: str
    des: tuple[int, ...] = ()

    @property
    def type_name(self) -> str:
        return TYPE_NAMES.get(self.type, f"type {self.type}")

    def __str__(self) -> str:
        more = ", ..." if self.count > 1 else ""
        return f"{self.count} x {self.type} {self.type_name} (DE {self.de}{more}): {self.reason}"


@dataclass(frozen=True)
class IgesReport:
    """What reading an IGES file did: the Assembly's ``units`` (None: unitless), the unit the file
    was written in (``file_units``), the factor applied to its lengths (``scale``: unit conversion
    divided by the Global model-space scale), the entities ``skipped`` and the ``warnings``."""

    path: str
    units: str | None
    file_units: str | None
    scale: float
    skipped: tuple[SkippedEntity, ...] = ()
    warnings: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line: how many entities were skipped, by type."""
        n = sum(s.count for s in self.skipped)
        if not n:
            return f"{self.path}: nothing skipped"
        return (f"{self.path}: skipped {n} entit{'y' if n == 1 else 'ies'} sp does not translate: "
                + "; ".join(str(s) for s in self.skipped))


@dataclass(frozen=True)
class Placed:
    """A curve translated into the model frame; ``path`` is the DE numbers from the top-level
    entity down to it (408 instances first, then the curve)."""

    path: tuple[int, ...]
    type: int
    value: object

    @property
    def de(self) -> int:
        return self.path[-1]


@dataclass(frozen=True)
class Unreadable:
    """A part that cannot be read: its ``name``, the ``de`` of its top entity, the entity it
    depends on that sp does not read (``entity_type`` at ``entity_de``) and ``reason``."""

    name: str
    de: int
    reason: str
    entity_type: int = 0
    entity_de: int = 0
    des: tuple[int, ...] = ()
    """Every entity the part's top entity reaches (for a reader that translates the part itself:
    OpenCASCADE for B-rep solids)."""


@dataclass(frozen=True)
class IgesContents:
    """Everything translated from a file: the ``parts``, the independent ``curves`` (top-level or
    subfigure members, in the model frame), the parts that could not be read and the report."""

    parts: tuple[m.Part, ...]
    curves: tuple[Placed, ...]
    unreadable: tuple[Unreadable, ...]
    report: IgesReport

    def curve(self, de: int) -> object:
        """The first translated curve whose DE is ``de``."""
        for c in self.curves:
            if c.de == de:
                return c.value
        raise KeyError(de)


# ----------------------------------------------------------------------------------------- helpers


class _Unsupported(Exception):
    """A part depends on an entity sp does not read."""

    def __init__(self, etype: int, de: int, reason: str):
        super().__init__(reason)
        self.etype, self.de, self.reason = etype, de, reason

    def describe(self, top: int | None = None) -> str:
        what = f"{TYPE_NAMES.get(self.etype, f'type {self.etype}')} ({self.etype})"
        if top == self.de:
            return f"it is a {what}: {self.reason}"
        return f"it uses {what} at DE {self.de}: {self.reason}"


_REQUIRED = object()


def _is_identity(M) -> bool:
    return M is None or bool(np.array_equal(M, np.eye(4)))


def _mul(A, B):
    """``A @ B`` for 4x4 maps where None means identity."""
    if A is None:
        return B
    if B is None:
        return A
    return A @ B


def _pt(M, p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    if M is None:
        return p
    return M[:3, :3] @ p + M[:3, 3]


def _scale_of(M) -> float:
    """The uniform scale of a similarity; exactly 1.0 when it is 1 to rounding."""
    s = abs(float(np.linalg.det(M[:3, :3]))) ** (1.0 / 3.0)
    return 1.0 if abs(s - 1.0) < 1e-12 else s


def _unitish(v) -> np.ndarray:
    """``v`` as a unit vector; a vector already unit to rounding is kept as it is (bit for bit)."""
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if abs(n - 1.0) <= 4e-16:
        return v
    return v / n


class _Params:
    """Typed access to one entity's parameters, with errors that name the DE and the P line."""

    def __init__(self, tr: "_Translator", e: DirectoryEntry, tokens, offsets):
        self.tr, self.e, self.tokens, self.offsets = tr, e, tokens, offsets

    def __len__(self) -> int:
        return len(self.tokens)

    def line(self, k: int | None) -> int:
        if k is not None and 0 <= k < len(self.offsets):
            return self.e.pd_line + self.offsets[k] // P_WIDTH
        return self.e.pd_line

    def error(self, msg: str, k: int | None = None) -> IgesError:
        return IgesError(f"{TYPE_NAMES.get(self.e.type, 'entity')} ({self.e.type}): {msg}",
                         path=self.tr.path, line=self.line(k), entity=self.e.where)

    def raw(self, k: int) -> str:
        return self.tokens[k] if 0 <= k < len(self.tokens) else ""

    def real(self, k: int, what: str, default=_REQUIRED) -> float:
        t = self.raw(k)
        if t == "" and not isinstance(t, Hollerith):
            if default is _REQUIRED:
                raise self.error(f"parameter {k} ({what}) is missing", k)
            return default
        v = parse_real(t)
        if v is None:
            raise self.error(f"parameter {k} ({what}) must be a finite real number, not {str(t)!r}", k)
        return v

    def positive(self, k: int, what: str, default=_REQUIRED) -> float:
        v = self.real(k, what, default)
        if not v > 0:
            raise self.error(f"parameter {k} ({what}) must be greater than 0, got {v!r}", k)
        return v

    def vec(self, k: int, what: str, default) -> np.ndarray:
        return np.array([self.real(k + j, f"{what} {'xyz'[j]}", default[j]) for j in range(3)])

    def direction(self, k: int, what: str, default) -> np.ndarray:
        v = self.vec(k, what, default)
        if not float(np.linalg.norm(v)) > 0:
            raise self.error(f"parameters {k}-{k + 2} ({what}) are a zero vector", k)
        return v

    def int(self, k: int, what: str, default=_REQUIRED) -> int:
        t = self.raw(k)
        if t == "" and not isinstance(t, Hollerith):
            if default is _REQUIRED:
                raise self.error(f"parameter {k} ({what}) is missing", k)
            return default
        v = parse_int(t)
        if v is None:
            raise self.error(f"parameter {k} ({what}) must be an integer, not {str(t)!r}", k)
        return v

    def count(self, k: int, what: str, per_item: int, minimum: int = 1) -> int:
        n = self.int(k, what)
        avail = len(self.tokens) - k - 1
        if n < minimum:
            raise self.error(f"parameter {k} ({what}) is {n}; at least {minimum} needed", k)
        if n * per_item > avail:
            raise self.error(f"parameter {k} ({what}) says {n}, but only {max(avail, 0)} parameter(s) "
                             f"follow (the record is short or the count is wrong)", k)
        return n

    def pointer(self, k: int, what: str, allow_zero: bool = False) -> int:
        v = self.int(k, what, 0 if allow_zero else _REQUIRED)
        if v == 0 and allow_zero:
            return 0
        return self.tr.check_pointer(v, self, k, what)

    def string(self, k: int, default: str | None = None) -> str | None:
        t = self.raw(k)
        if isinstance(t, Hollerith):
            return str(t)
        return t or default


# -------------------------------------------------------------------------------------- translator


class _Translator:
    def __init__(self, f: IgesFile):
        self.f = f
        self.path = f.path
        self.entries = f.entries
        self.warnings: list[str] = list(f.warnings)
        self._params: dict[int, _Params] = {}
        self._own124: dict[int, np.ndarray] = {}
        self._resolved: dict[int, np.ndarray] = {}
        self._local: dict[int, object] = {}
        self._size: dict[int, int] = {}
        self._prop_des: dict[int, list[int]] = {}
        self._explicit: set[int] = set()      # ids of curves whose normal an sp_normal property gave
        self._props: dict[int, tuple[str | None, tuple[m.Attribute, ...]]] = {}
        self._units()
        size = max(1.0, abs(f.header.max_coordinate or 0.0) * self.factor)
        res = (f.header.resolution or 0.0) * self.factor
        #: how far apart two points may be and still join (Global field 19, within reason)
        self.tol = max(1e-9 * size, min(res, 1e-3 * size)) if res > 0 else 1e-9 * size

    # --- units

    def _units(self) -> None:
        h = self.f.header
        flag = h.units_flag
        name = (h.units_name or "").strip().upper()
        file_units: str | None
        if flag == 3 or flag not in UNIT_FLAGS:
            if flag == 3 and name == UNITLESS:
                self.units, self.file_units, factor = None, None, 1.0
            elif name in _UNIT_NAMES:
                if flag != 3:
                    self.warnings.append(f"units flag {flag} is not an IGES unit; using the units "
                                         f"name {h.units_name!r}")
                file_units, self.units, factor = UNIT_FLAGS[_UNIT_NAMES[name]]
                self.file_units = file_units
            else:
                self.warnings.append(f"units flag {flag} with name {h.units_name!r} is no unit sp "
                                     "knows: the model is read without units")
                self.units, self.file_units, factor = None, (h.units_name or None), 1.0
        else:
            self.file_units, self.units, factor = UNIT_FLAGS[flag]
            if name and name in _UNIT_NAMES and _UNIT_NAMES[name] != flag:
                self.warnings.append(f"units flag {flag} ({self.file_units}) disagrees with the units "
                                     f"name {h.units_name!r}; the flag is used")
            if factor != 1.0:
                self.warnings.append(f"the file is in {self.file_units}; lengths are converted to "
                                     f"{self.units} (x {factor:g})")
        scale = h.scale
        if not (scale > 0 and math.isfinite(scale)):
            self.warnings.append(f"model space scale {scale!r} is not positive; 1.0 is used")
            scale = 1.0
        if scale != 1.0:
            self.warnings.append(f"model space scale {scale:g}: lengths are divided by it")
        self.factor = factor / scale
        self.root_map = None if self.factor == 1.0 else np.diag([self.factor] * 3 + [1.0])

    # --- entities and parameters

    def params(self, de: int) -> _Params:
        p = self._params.get(de)
        if p is None:
            e = self.entries[de]
            rec = self.f.record(e)
            if not rec.terminated:
                raise IgesError(f"entity {e.type}: the parameter record does not end with "
                                f"{self.f.header.record_delim!r} (the parameter line count "
                                f"{e.pd_count} may be too small)", path=self.path,
                                line=e.pd_line + e.pd_count - 1, entity=e.where)
            first = parse_int(rec.tokens[0]) if rec.tokens else None
            if first != e.type:
                raise IgesError(f"the parameter record starts with {rec.tokens[0] if rec.tokens else ''!r}"
                                f", not the entity type {e.type}", path=self.path, line=e.pd_line,
                                entity=e.where)
            p = _Params(self, e, rec.tokens, rec.offsets)
            self._params[de] = p
        return p

    def check_pointer(self, v: int, p: _Params, k: int, what: str) -> int:
        if v <= 0 or v not in self.entries:
            raise p.error(f"parameter {k} ({what}) is {v}, which is not the DE number of an entity "
                          "(DE numbers are the odd sequence numbers of the D section)", k)
        return v

    # --- properties: names (406 form 15) and attributes (406 form 27)

    _FIXED = {100: 7, 104: 11, 110: 6, 124: 12, 150: 12, 152: 13, 154: 8, 156: 9, 158: 4, 160: 8,
              162: 8, 164: 5, 168: 12, 430: 1, 408: 5}

    def _fixed_count(self, de: int, p: _Params) -> int | None:
        t = self.entries[de].type
        if t in self._FIXED:
            return self._FIXED[t]
        try:
            if t == 102 or t == 180:
                return 1 + p.int(1, "N")
            if t == 184:
                return 1 + 2 * p.int(1, "N")
            if t == 308:
                return 3 + p.int(3, "N")
            if t == 106:
                ip, n = p.int(1, "IP"), p.int(2, "N")
                return 2 + {1: 1 + 2 * n, 2: 3 * n, 3: 6 * n}.get(ip, 0)
        except IgesError:
            return None
        return None

    def props(self, de: int) -> tuple[str | None, tuple[m.Attribute, ...]]:
        """The name (406 form 15) and attributes (406 form 27) attached to an entity by its NP
        pointer group; lenient: a malformed group is ignored."""
        got = self._props.get(de)
        if got is not None:
            return got
        name: str | None = None
        attrs: list[m.Attribute] = []
        p = self.params(de)
        k = self._fixed_count(de, p)
        if k is not None and len(p) > k + 1:
            nv = parse_int(p.raw(k + 1))
            if nv is not None and nv >= 0 and k + 2 + nv < len(p):
                npr = parse_int(p.raw(k + 2 + nv))
                base = k + 3 + nv
                if npr is not None and 0 <= npr <= len(p) - base:
                    for j in range(npr):
                        q = parse_int(p.raw(base + j))
                        if q is None or q not in self.entries or self.entries[q].type != 406:
                            continue
                        try:
                            nm, at = self._property(q)
                        except IgesError as e:
                            self.warnings.append(f"property DE {q} ignored: {e}")
                            continue
                        self._prop_des.setdefault(de, []).append(q)
                        if nm is not None and name is None:
                            name = nm
                        if at is not None:
                            attrs.append(at)
        got = (name, tuple(attrs))
        self._props[de] = got
        return got

    def _property(self, q: int):
        e = self.entries[q]
        p = self.params(q)
        if e.form == 15:
            return p.string(2), None
        if e.form == 27:
            nm = m.plain_name(p.string(2))
            n = p.int(3, "number of type/value pairs")
            if nm is None or n < 0 or 4 + 2 * n > len(p):
                return None, None
            args: list[str | float] = []
            for j in range(n):
                typ = p.int(4 + 2 * j, "type")
                if typ == 3:
                    args.append(p.string(5 + 2 * j, ""))
                elif typ in (1, 2):
                    args.append(p.real(5 + 2 * j, "value"))
            return None, m.Attribute(nm, tuple(args))
        return None, None

    def attributes(self, de: int) -> tuple[m.Attribute, ...]:
        """A part's attributes: the generic-data properties of its top entity but sp's own."""
        return tuple(a for a in self.props(de)[1] if a.name not in (SP_NORMAL, SP_AXIS))

    def name_of(self, de: int) -> str | None:
        try:
            return self.props(de)[0]
        except IgesError:
            return None

    # --- transformation matrices

    def own124(self, de: int) -> np.ndarray:
        M = self._own124.get(de)
        if M is not None:
            return M
        e = self.entries[de]
        p = self.params(de)
        v = [p.real(k, f"matrix element {k}") for k in range(1, 13)]
        M = np.eye(4)
        M[:3, :] = np.array(v).reshape(3, 4)
        A = M[:3, :3]
        s2 = float(np.mean(np.sum(A * A, axis=0)))
        if not s2 > 0 or not np.allclose(A.T @ A, s2 * np.eye(3), atol=1e-6 * s2):
            raise p.error("the matrix is not a rotation (or reflection) with uniform scale; sp "
                          "cannot apply shear or non-uniform scale", 1)
        if e.form not in (0, 1):
            self.warnings.append(f"DE {de}: transformation matrix form {e.form} (a coordinate system "
                                 "for finite elements) is applied as a plain matrix")
        self._own124[de] = M
        return M

    def resolve(self, t: int, who: DirectoryEntry) -> np.ndarray:
        """The map of the 124 at ``t`` followed by the 124s its own DE field 7 chains to."""
        got = self._resolved.get(t)
        if got is not None:
            return got
        seen: list[int] = []
        cur = t
        M = None
        while cur:
            if cur in seen:
                raise IgesError(f"the transformation matrices chain in a cycle: "
                                f"{' -> '.join(f'DE {x}' for x in seen + [cur])}", path=self.path,
                                line=self.entries[cur].line, entity=f"DE {cur}")
            if len(seen) >= MAX_CHAIN:
                raise IgesError(f"the chain of transformation matrices from DE {t} is longer than "
                                f"{MAX_CHAIN}", path=self.path, line=who.line, entity=who.where)
            e = self.entries.get(cur)
            if e is None or e.type != 124:
                owner = self.entries[seen[-1]] if seen else who
                got_t = "no entity" if e is None else f"a {TYPE_NAMES.get(e.type, e.type)} ({e.type})"
                raise IgesError(f"directory field 7 (transformation matrix) is {cur}, which is "
                                f"{got_t}, not a 124 transformation matrix", path=self.path,
                                line=owner.line, entity=owner.where)
            seen.append(cur)
            M = self.own124(cur) if M is None else self.own124(cur) @ M
            cur = e.transform
        if not np.all(np.isfinite(M)):
            raise IgesError("the chained transformation matrices overflow", path=self.path,
                            line=self.entries[t].line, entity=f"DE {t}")
        self._resolved[t] = M
        return M

    def chain(self, de: int):
        """The map from the entity's definition space to its parent's (None: identity)."""
        e = self.entries[de]
        if e.transform == 0:
            return None
        if e.transform < 0:
            raise IgesError(f"directory field 7 (transformation matrix) is negative ({e.transform})",
                            path=self.path, line=e.line, entity=e.where)
        M = self.resolve(e.transform, e)
        return None if _is_identity(M) else M

    def placement(self, de: int):
        """The map from ``de``'s definition space to its parent's: its 124 chain and, for a 408,
        the instance translation after it (the scale is applied inside the instance).

        A 408 is ``x -> M_408(S x) + (X, Y, Z)``: the translation is not turned by the 408's own
        matrix. The reference page gives ``M_408(S x + (X, Y, Z))``, but the WiZ-Worx test file
        ``408_x/f408x.igs`` (its instance origins are marked by points at (X, Y)) and OpenCASCADE's
        reader both put the instance origin at (X, Y, Z); the file wins."""
        M = self.chain(de)
        if self.entries[de].type == 408:
            p = self.params(de)
            t = (p.real(2, "X", 0.0), p.real(3, "Y", 0.0), p.real(4, "Z", 0.0))
            if t != (0.0, 0.0, 0.0):
                T = np.eye(4)
                T[:3, 3] = t
                M = _mul(T, M)
        return M

    def place(self, node, M, de: int):
        """``node`` moved by ``M`` (None: as it is)."""
        if node is None or _is_identity(M):
            return node
        try:
            with np.errstate(all="ignore"):
                return g.transformed(node, M)
        except ValueError as e:
            en = self.entries[de]
            raise IgesError(f"cannot place {TYPE_NAMES.get(en.type, en.type)}: {e}", path=self.path,
                            line=en.line, entity=en.where) from None

    # ------------------------------------------------------------------------------------- curves

    def curve(self, de: int, M, depth: int = 0) -> list:
        """The curve entity ``de`` in the space of ``M`` (its own 124 chain applied first), as a
        list of segments: Line, Circle or Conic. Raises _Unsupported for entities outside the
        subset."""
        e = self.entries[de]
        t = e.type
        if t not in _CURVES:
            raise _Unsupported(t, de, f"{_skip_reason(t)}; a profile must be made of lines (110), "
                               "arcs (100), conics (104) and copious data (106)")
        Mf = _mul(M, self.chain(de))
        p = self.params(de)
        name = self.name_of(de)
        with np.errstate(all="ignore"):
            if t == 110:
                if e.form != 0:
                    raise _Unsupported(t, de, f"line form {e.form} is unbounded (a ray or an infinite line)")
                need = (_REQUIRED,) * 3
                return [m.Line(_pt(Mf, p.vec(1, "start", need)), _pt(Mf, p.vec(4, "end", need)), name=name)]
            if t in (100, 104):
                c = self._arc(p, Mf, name) if t == 100 else self._conic(p, Mf, name)
                if M is None:
                    c = self._sp_normal(de, c)
                return [c]
            if t == 106:
                return self._copious(p, Mf, name)
            # 102
            if depth > 2:
                raise p.error("composite curves nested more than two deep")
            n = p.count(1, "number of constituents", 1)
            segs: list = []
            for k in range(2, 2 + n):
                c = p.pointer(k, f"constituent {k - 1}")
                if self.entries[c].type in (116, 132):
                    continue
                segs.extend(self.curve(c, Mf, depth + 1))
            if not segs:
                raise p.error("the composite curve has no curve constituents")
            return segs

    def sp_value(self, de: int, key: str) -> np.ndarray | None:
        """The three numbers of the ``key`` generic-data property (406 form 27) of ``de``."""
        for a in self.props(de)[1]:
            if a.name == key and len(a.args) == 3 and all(isinstance(x, float) for x in a.args):
                v = np.array(a.args)
                return v if np.all(np.isfinite(v)) else None
        return None

    def _sp_normal(self, de: int, c):
        """``c`` with the exact normal its ``sp_normal`` property gives (if it agrees with the
        curve's plane), remembered as explicit."""
        n = self.sp_value(de, SP_NORMAL)
        if n is None or not float(np.linalg.norm(n)) > 0:
            return c
        if float(np.linalg.norm(g.unit(n) - g.unit(c.normal))) > 1e-9:
            self.warnings.append(f"DE {de}: its sp_normal property does not match its plane; ignored")
            return c
        c = replace(c, normal=n)
        self._explicit.add(id(c))
        return c

    def _frame_normal(self, Mf) -> tuple[np.ndarray, float]:
        """The model normal of a curve defined in the XY plane of ``Mf``'s definition space, and the
        map's scale."""
        if Mf is None:
            return np.array([0.0, 0.0, 1.0]), 1.0
        s = _scale_of(Mf)
        R = Mf[:3, :3]
        sign = 1.0 if np.linalg.det(R) > 0 else -1.0
        n = R[:, 2] * sign if s == 1.0 else R[:, 2] * (sign / s)
        return _unitish(n), s

    def _arc(self, p: _Params, Mf, name):
        zt = p.real(1, "ZT", 0.0)
        c = np.array([p.real(2, "centre x"), p.real(3, "centre y"), zt])
        a = np.array([p.real(4, "start x"), p.real(5, "start y"), zt])
        b = np.array([p.real(6, "end x"), p.real(7, "end y"), zt])
        r = math.hypot(a[0] - c[0], a[1] - c[1])
        if not r > 0:
            raise p.error("the arc's start point is its centre (radius 0)", 4)
        normal, s = self._frame_normal(Mf)
        centre = _pt(Mf, c)
        rw = r * s
        if abs(a[0] - b[0]) <= 1e-12 * (1 + r) and abs(a[1] - b[1]) <= 1e-12 * (1 + r):
            return m.Circle(centre, rw, normal, name=name)
        return m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -rw * rw), centre, normal,
                       _pt(Mf, a), _pt(Mf, b), name=name)

    def _conic(self, p: _Params, Mf, name):
        e = p.e
        co = np.array([p.real(k, "ABCDEF"[k - 1]) for k in range(1, 7)])
        zt = p.real(7, "ZT", 0.0)
        a = np.array([p.real(8, "start x"), p.real(9, "start y"), zt])
        b = np.array([p.real(10, "end x"), p.real(11, "end y"), zt])
        A, B, C = co[:3]
        q2 = A * C - B * B / 4
        scale = float(np.max(np.abs(co[:3]))) or 1.0
        kinds = {1: "ellipse", 2: "hyperbola", 3: "parabola"}
        if e.form in kinds:
            kind = kinds[e.form]
        else:
            kind = ("ellipse" if q2 > 1e-12 * scale * scale else
                    "hyperbola" if q2 < -1e-12 * scale * scale else "parabola")
        if not np.any(co[:3] != 0):
            raise p.error("coefficients A, B and C are all 0: not a conic", 1)
        normal, s = self._frame_normal(Mf)
        locus = _pt(Mf, (0.0, 0.0, zt))
        if Mf is not None:
            x1, y1, _ = g.plane_frame(normal)
            R0, R1 = Mf[:3, 0], Mf[:3, 1]
            P = np.array([[x1 @ R0, x1 @ R1], [y1 @ R0, y1 @ R1]])
            if not np.allclose(P, np.eye(2), rtol=0, atol=1e-14):
                H = np.eye(3)
                H[:2, :2] = np.linalg.inv(P)
                Q = np.array([[A, B / 2, co[3] / 2], [B / 2, C, co[4] / 2], [co[3] / 2, co[4] / 2, co[5]]])
                Qn = H.T @ Q @ H
                co = np.array([Qn[0, 0], 2 * Qn[0, 1], Qn[1, 1], 2 * Qn[0, 2], 2 * Qn[1, 2], Qn[2, 2]])
                co[np.abs(co) < 1e-15 * (float(np.max(np.abs(co))) or 1.0)] = 0.0
        full = kind == "ellipse" and float(np.linalg.norm(a - b)) <= 1e-12 * (1 + float(np.linalg.norm(a)))
        if full:
            return m.Conic(kind, co, locus, normal, name=name)
        return m.Conic(kind, co, locus, normal, _pt(Mf, a), _pt(Mf, b), name=name)

    def _copious(self, p: _Params, Mf, name) -> list:
        e = p.e
        if e.form not in (11, 12, 13, 63):
            raise _Unsupported(106, e.de, f"copious data form {e.form} is "
                               f"{'a set of points' if e.form in (1, 2, 3) else 'annotation'}, not a curve")
        ip = p.int(1, "interpretation flag IP")
        per = {1: 2, 2: 3, 3: 6}.get(ip)
        if per is None:
            raise p.error(f"interpretation flag IP is {ip}; it must be 1, 2 or 3", 1)
        n = p.int(2, "number of points N")
        first = 4 if ip == 1 else 3
        if n < 2 or first + per * n > len(p):
            raise p.error(f"N = {n} points, but the record holds {max(0, (len(p) - first) // per)}", 2)
        zt = p.real(3, "ZT", 0.0) if ip == 1 else 0.0
        pts = []
        for j in range(n):
            k = first + per * j
            if ip == 1:
                q = (p.real(k, "x"), p.real(k + 1, "y"), zt)
            else:
                q = (p.real(k, "x"), p.real(k + 1, "y"), p.real(k + 2, "z"))
            pts.append(_pt(Mf, q))
        if e.form == 63 and float(np.linalg.norm(pts[-1] - pts[0])) > self.tol:
            pts.append(pts[0])
        lines = []
        for q0, q1 in zip(pts, pts[1:]):
            if float(np.linalg.norm(q1 - q0)) > 0:
                lines.append(m.Line(q0, q1))
        if not lines:
            raise p.error("all points of the copious data coincide", 2)
        if len(lines) == 1 and not name:
            return lines
        return [_PolyMark(lines, name)]

    # ------------------------------------------------------------------------- profiles (164/162)

    def profile(self, de: int, owner: DirectoryEntry, closure=None) -> object:
        """The closed profile curve ``de`` of a 164 or 162 in the solid's definition space.

        ``closure(start, end)`` gives the segments that close an open curve (a chord by default).
        """
        segs = self.curve(de, None)
        name = self.name_of(de)
        flat: list = []
        for s in segs:
            if isinstance(s, _PolyMark):
                flat.extend(s.lines)
            else:
                flat.append(s)
        if len(flat) == 1 and isinstance(flat[0], m.Circle):
            return flat[0]
        if any(isinstance(s, m.Circle) for s in flat):
            raise self._perr(owner, de, "a full circle cannot be one piece of a longer profile")
        if len(flat) == 1 and isinstance(flat[0], m.Conic):
            c = flat[0]
            if closure is None or not c.is_arc:
                return c
        if len(segs) == 1 and isinstance(segs[0], _PolyMark) and segs[0].name:
            name = segs[0].name
        flat = self._chain(flat, owner, de)
        start, end = _ends(flat[0])[0], _ends(flat[-1])[1]
        gap = float(np.linalg.norm(end - start))
        if gap > self.tol:
            if closure is None:
                self.warnings.append(f"DE {owner.de}: the profile DE {de} is open; it is closed by a "
                                     "straight line")
            flat = self._chain(flat + (closure or _chord)(start, end, self.tol), owner, de)
            start, end = _ends(flat[0])[0], _ends(flat[-1])[1]
            gap = float(np.linalg.norm(end - start))
        elif closure is not None:
            self.warnings.append(f"DE {owner.de}: solid of revolution form 0 (closed to the axis) "
                                 f"with a closed profile DE {de}; the profile is used as it is")
        if 0 < gap <= self.tol:
            flat = self._snap_last(flat, start)
        if all(isinstance(s, m.Line) for s in flat):
            return m.Polygon(tuple(flat), name=name)
        return m.Composite(tuple(flat), name=name)

    def _perr(self, owner: DirectoryEntry, de: int, msg: str) -> IgesError:
        return IgesError(f"{TYPE_NAMES.get(owner.type, owner.type)} ({owner.type}): profile curve "
                         f"DE {de}: {msg}", path=self.path, line=owner.pd_line, entity=owner.where)

    def _chain(self, segs: list, owner: DirectoryEntry, de: int) -> list:
        """Check that consecutive segments join; lines are snapped onto their neighbours' ends so
        that the joins are exact."""
        out = list(segs)
        for k in range(len(out) - 1):
            a_end = _ends(out[k])[1]
            b_start = _ends(out[k + 1])[0]
            gap = float(np.linalg.norm(a_end - b_start))
            if gap > self.tol:
                raise self._perr(owner, de, f"piece {k + 1} ends at {_fmt(a_end)} but piece {k + 2} "
                                 f"starts at {_fmt(b_start)} (gap {gap:.3g})")
            if gap > 0:
                if isinstance(out[k + 1], m.Line):
                    out[k + 1] = m.Line(a_end, out[k + 1].end, name=out[k + 1].name)
                elif isinstance(out[k], m.Line):
                    out[k] = m.Line(out[k].start, b_start, name=out[k].name)
        return out

    def _snap_last(self, segs: list, start) -> list:
        last = segs[-1]
        if isinstance(last, m.Line):
            return segs[:-1] + [m.Line(last.start, start, name=last.name)]
        if isinstance(segs[0], m.Line):
            first = segs[0]
            return [m.Line(_ends(last)[1], first.end, name=first.name)] + segs[1:]
        return segs

    def _implied_none(self, curve, implied) -> object:
        """``curve`` with ``normal=None`` where its normal is the implied one (see the module doc)."""
        implied = g.unit(implied)

        def fix(c):
            if isinstance(c, (m.Circle, m.Conic)) and c.normal is not None:
                if id(c) not in self._explicit and float(np.linalg.norm(g.unit(c.normal) - implied)) < 1e-9:
                    return replace(c, normal=None)
            return c

        if isinstance(curve, m.Composite):
            return m.Composite(tuple(fix(s) for s in curve.curves), name=curve.name)
        return fix(curve)

    # ------------------------------------------------------------------------------------- solids

    def solid_children(self, de: int) -> list[int]:
        """The solid entities whose local geometry ``de`` needs (no curves)."""
        e = self.entries[de]
        t = e.type
        p = self.params(de)
        if t == 180:
            n = p.count(1, "number of items N", 1)
            out = []
            for k in range(2, 2 + n):
                v = p.int(k, f"item {k - 1}")
                if v < 0:
                    out.append(self.check_pointer(-v, p, k, f"operand (item {k - 1})"))
            return out
        if t == 184:
            n = p.count(1, "number of items N", 2)
            return [p.pointer(k, f"item {k - 1}") for k in range(2, 2 + n)]
        if t == 430:
            return [p.pointer(1, "solid")]
        if t == 408:
            d = p.pointer(1, "subfigure definition")
            if self.entries[d].type != 308:
                raise p.error(f"parameter 1 points to DE {d}, a {TYPE_NAMES.get(self.entries[d].type, '?')}"
                              f" ({self.entries[d].type}), not a 308 subfigure definition", 1)
            return [x for x in self.members(d) if self.entries[x].type in _SOLIDS | {186}]
        if t == 308:
            return [x for x in self.members(de) if self.entries[x].type in _SOLIDS | {186}]
        return []

    def members(self, d: int) -> list[int]:
        p = self.params(d)
        n = p.count(3, "number of members N", 1, minimum=0)
        return [p.pointer(k, f"member {k - 3}") for k in range(4, 4 + n)]

    def local(self, root: int):
        """The solid of entity ``root`` in its definition space (None: it holds no solid).

        Bottom-up with an explicit stack; results (and _Unsupported failures) are memoised."""
        if root in self._local:
            return self._get_local(root)
        stack: list[tuple[int, bool]] = [(root, False)]
        onpath: dict[int, int] = {}
        while stack:
            de, done = stack.pop()
            if de in self._local:
                if done:
                    onpath.pop(de, None)
                continue
            if done:
                try:
                    self._local[de] = self._build(de)
                except _Unsupported as u:
                    self._local[de] = u
                onpath.pop(de, None)
                continue
            if de in onpath:
                e = self.entries[de]
                raise IgesError(f"{TYPE_NAMES.get(e.type, e.type)} ({e.type}) contains itself (a "
                                "pointer cycle)", path=self.path, line=e.pd_line, entity=e.where)
            e = self.entries[de]
            if e.type not in _SOLIDS | {308}:
                if e.type in _CURVES | {124, 116, 406, 0}:
                    raise IgesError(f"a {TYPE_NAMES.get(e.type, e.type)} ({e.type}) is used where a "
                                    "solid is expected", path=self.path, line=e.line, entity=e.where)
                self._local[de] = _Unsupported(e.type, de, _unsupported_reason(e.type))
                continue
            onpath[de] = 1
            stack.append((de, True))
            for c in self.solid_children(de):
                if c in onpath:
                    ce = self.entries[c]
                    raise IgesError(f"{TYPE_NAMES.get(ce.type, ce.type)} ({ce.type}) at DE {c} "
                                    f"contains itself through DE {de} (a pointer cycle)",
                                    path=self.path, line=e.pd_line, entity=e.where)
                if c not in self._local:
                    stack.append((c, False))
        return self._get_local(root)

    def _get_local(self, de: int):
        v = self._local[de]
        if isinstance(v, _Unsupported):
            raise v
        return v

    def _child(self, de: int):
        """A child solid placed in its parent's definition space."""
        node = self._get_local(de)
        return self.place(node, self.placement(de), de)

    def _add_size(self, de: int, *children: int, own: int = 0) -> None:
        n = own + sum(self._size.get(c, 0) for c in children)
        if n > MAX_PRIMITIVES:
            e = self.entries[de]
            raise IgesError(f"{TYPE_NAMES.get(e.type, e.type)} ({e.type}) expands to more than "
                            f"{MAX_PRIMITIVES} primitives (entities referenced many times over)",
                            path=self.path, line=e.pd_line, entity=e.where)
        self._size[de] = n

    def _build(self, de: int):
        e = self.entries[de]
        t = e.type
        p = self.params(de)
        name = self.name_of(de)
        with np.errstate(all="ignore"):
            if t in _PRIMITIVES:
                self._add_size(de, own=1)
                return self._primitive(de, p, name)
            if t == 180:
                return self._tree(de, p, name)
            if t == 430:
                ref = p.pointer(1, "solid")
                self._add_size(de, ref)
                node = self._child(ref)
                if node is None:
                    raise p.error(f"the instanced entity DE {ref} holds no solid", 1)
                return node
            if t == 184:
                items = self._assembly_items(de)
                self._add_size(de, *[i for i, _ in items])
                return _union([self.place(self._child(i), M, i) for i, M in items], name)
            if t in (408, 308):
                kids = self.solid_children(de)
                self._add_size(de, *kids)
                S = self._instance_map(p) if t == 408 else None
                solids = [self.place(self._child(c), S, c) for c in kids]
                solids = [s for s in solids if s is not None]
                if not solids:
                    return None
                return _union(solids, None)
        raise AssertionError(t)  # pragma: no cover

    def _instance_map(self, p: _Params):
        """The scale of a 408 about its definition's origin (None: 1)."""
        s = p.positive(5, "scale S", 1.0)
        return None if s == 1.0 else np.diag([s, s, s, 1.0])

    def _assembly_items(self, de: int) -> list[tuple[int, object]]:
        p = self.params(de)
        n = p.count(1, "number of items N", 2)
        out = []
        for k in range(2, 2 + n):
            item = p.pointer(k, f"item {k - 1}")
            mp = p.pointer(2 + n + (k - 2), f"matrix of item {k - 1}", allow_zero=True)
            M = None
            if mp:
                if self.entries[mp].type != 124:
                    raise p.error(f"the matrix of item {k - 1} is DE {mp}, not a 124 transformation "
                                  "matrix", 2 + n + (k - 2))
                M = self.resolve(mp, p.e)
                M = None if _is_identity(M) else M
            out.append((item, M))
        return out

    def _tree(self, de: int, p: _Params, name):
        from ...mesh import MAX_CSG_DEPTH
        depths = self.__dict__.setdefault("_csg_depth", {})  # DE of a tree -> its Boolean depth
        n = p.count(1, "number of items N", 1)
        stack: list = []
        level: list[int] = []  # the Boolean depth of each item on the stack
        kids = []
        for k in range(2, 2 + n):
            v = p.int(k, f"item {k - 1}")
            if v < 0:
                c = self.check_pointer(-v, p, k, f"operand (item {k - 1})")
                node = self._child(c)
                if node is None:
                    raise p.error(f"operand DE {c} holds no solid", k)
                kids.append(c)
                stack.append(node)
                level.append(depths.get(c, 0))
            elif v in (1, 2, 3):
                if len(stack) < 2:
                    raise p.error(f"item {k - 1} (operator {v}) needs two operands, but only "
                                  f"{len(stack)} precede it", k)
                b = stack.pop()
                a = stack.pop()
                stack.append((m.Union, m.Intersection, m.Difference)[v - 1](a, b))
                d = 1 + max(level.pop(), level.pop())
                if d > MAX_CSG_DEPTH:
                    raise p.error(f"item {k - 1}: Boolean operations nest more than {MAX_CSG_DEPTH} deep "
                                  "(through the trees this one references); sp reads trees up to that "
                                  "depth", k)
                level.append(d)
            else:
                raise p.error(f"item {k - 1} is {v}: an operand is a negative DE pointer and an "
                              "operator is 1 (union), 2 (intersection) or 3 (difference)", k)
        if len(stack) != 1:
            raise p.error(f"the postfix list leaves {len(stack)} results instead of one (an "
                          "operator is missing)" if stack else "the postfix list is empty", 1)
        self._add_size(de, *kids)
        depths[de] = level[0]
        node = stack[0]
        if name is not None and isinstance(node, m.Boolean):
            node = replace(node, name=name)
        return node

    def _primitive(self, de: int, p: _Params, name):
        t = p.e.type
        Z, X, ORIGIN = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if t == 150:
            size = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            return m.Block(size, p.vec(4, "corner", ORIGIN), p.direction(7, "local X axis", X),
                           p.direction(10, "local Z axis", Z), name=name)
        if t == 152:
            size = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            ltx = p.real(4, "LTX")
            if not 0 <= ltx <= size[0]:
                raise p.error(f"parameter 4 (LTX) must be between 0 and LX = {size[0]!r}, got {ltx!r}", 4)
            return m.Wedge(size, ltx, p.vec(5, "corner", ORIGIN), p.direction(8, "local X axis", X),
                           p.direction(11, "local Z axis", Z), name=name)
        if t == 154:
            return m.Cylinder(p.positive(1, "height H"), p.positive(2, "radius R"),
                              p.vec(3, "face centre", ORIGIN), p.direction(6, "axis", Z), name=name)
        if t == 156:
            h, r1 = p.positive(1, "height H"), p.positive(2, "radius R1")
            r2 = p.real(3, "radius R2", 0.0)
            if not 0 <= r2 <= r1:
                raise p.error(f"parameter 3 (R2) must be between 0 and R1 = {r1!r}, got {r2!r}", 3)
            return m.ConeFrustum(h, r1, r2, p.vec(4, "face centre", ORIGIN), p.direction(7, "axis", Z),
                                 name=name)
        if t == 158:
            return m.Sphere(p.positive(1, "radius R"), p.vec(2, "centre", ORIGIN), name=name)
        if t == 160:
            r1, r2 = p.positive(1, "major radius R1"), p.positive(2, "minor radius R2")
            if not r2 < r1:
                raise p.error(f"the minor radius R2 = {r2!r} must be smaller than R1 = {r1!r}", 2)
            return m.Torus(r1, r2, p.vec(3, "centre", ORIGIN), p.direction(6, "axis", Z), name=name)
        if t == 168:
            L = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            return m.Ellipsoid(L, p.vec(4, "centre", ORIGIN), p.direction(7, "local X axis", X),
                               p.direction(10, "local Z axis", Z), name=name)
        if t == 164:
            c = p.pointer(1, "profile curve")
            L = p.positive(2, "length L")
            d = p.direction(3, "direction", Z)
            nd = float(np.linalg.norm(d))
            if abs(nd - 1.0) > 1e-9:
                d = d / nd
            vec = L * d
            if not np.all(np.isfinite(vec)):
                raise p.error("the extrusion vector overflows", 2)
            curve = self._profile_or_fail(c, p)
            curve = self._implied_none(curve, d)
            return m.LexSolid(curve, vec, name=name)
        if t == 162:
            c = p.pointer(1, "profile curve")
            f = p.real(2, "fraction of a turn F", 1.0)
            if not f > 0:
                raise p.error(f"parameter 2 (fraction of a turn) must be greater than 0, got {f!r}", 2)
            if f > 1.0:
                self.warnings.append(f"DE {de}: fraction of a turn {f!r} > 1 is read as a full turn")
                f = 1.0
            a0 = p.vec(3, "axis point", ORIGIN)
            d = p.direction(6, "axis direction", Z)
            dn = g.unit(d)
            end = self.sp_value(de, SP_AXIS)
            if end is not None and float(np.linalg.norm(end - a0)) > 0 and float(
                    np.linalg.norm(g.unit(end - a0) - dn)) < 1e-9:
                axis = m.Line(a0, end)
            else:
                axis = m.Line(a0, a0 + d)

            def to_axis(start, end, tol):
                segs = []
                pe = a0 + np.dot(end - a0, dn) * dn
                ps = a0 + np.dot(start - a0, dn) * dn
                for u, v in ((end, pe), (pe, ps), (ps, start)):
                    if float(np.linalg.norm(v - u)) > tol:
                        segs.append(m.Line(u, v))
                return segs

            closure = to_axis if p.e.form == 0 else None
            curve = self._profile_or_fail(c, p, closure)
            rs = m.RevSolid(axis, curve, 0.0, 0.0 if f == 1.0 else f * TWO_PI, name=name)
            try:
                implied = g.revsolid_plane_normal(replace(rs, curve=_without_normals(curve)))
            except ValueError as err:
                raise p.error(f"the profile: {err}", 1) from None
            return replace(rs, curve=self._implied_none(curve, implied))
        raise AssertionError(t)  # pragma: no cover

    def _profile_or_fail(self, c: int, p: _Params, closure=None):
        try:
            return self.profile(c, p.e, closure)
        except _Unsupported as u:
            raise _Unsupported(u.etype, u.de, f"{u.reason} (it is the profile of DE {p.e.de})") from None

    # ---------------------------------------------------------------------------------- the file

    def run(self) -> IgesContents:
        entries = self.entries
        referenced: set[int] = set()
        for de, e in entries.items():
            if e.type in (102, 162, 164, 180, 184, 430, 308, 408):
                referenced.update(self._references(de))
        parts: list[tuple[str | None, int, object, tuple]] = []   # (name, de, solid, attrs)
        self._ok_roots: list[int] = []
        unreadable: list[Unreadable] = []
        curves: list[Placed] = []
        curve_fail: dict[int, str] = {}

        for de, e in entries.items():
            t = e.type
            if de in referenced:
                continue
            if t in _SOLIDS or t == 186:
                if t == 184:
                    self._assembly_parts(de, parts, unreadable)
                    continue
                try:
                    node = self.place(self.local(de), _mul(self.root_map, self.placement(de)), de)
                except _Unsupported as u:
                    unreadable.append(Unreadable(self._part_name(de), de, u.describe(de), u.etype, u.de))
                    continue
                if t == 408:
                    self._collect_curves(de, curves, curve_fail)
                self._ok_roots.append(de)
                if node is None:
                    continue
                parts.append((self._part_name(de), de, node, self.attributes(de)))
            elif t in _CURVES and e.subordinate == 0:
                try:
                    segs = self.curve(de, self.root_map)
                except _Unsupported as u:
                    curve_fail[de] = u.reason if u.de == de else u.describe().replace("it uses", "uses")
                    continue
                except IgesError as err:
                    curve_fail[de] = f"cannot be translated: {err.message}"
                    self.warnings.append(str(err))
                    continue
                curves.append(Placed((de,), t, _as_curve(segs, self.name_of(de))))
                self._ok_roots.append(de)
            elif t == 308:
                self.warnings.append(f"subfigure definition DE {de} is never instanced")

        # solids that nothing outside a pointer cycle reaches: evaluating them reports the cycle
        reached = self._reach([d for d in entries if d not in referenced])
        for de, e in entries.items():
            if e.type in _SOLIDS and de not in reached:
                try:
                    self.local(de)
                except _Unsupported:
                    pass
        out_parts = []
        taken: set[str] = set()
        bad = []
        for u in unreadable:
            cand, k = u.name, 1
            while cand in taken:
                k += 1
                cand = f"{u.name}_{k}"
            taken.add(cand)
            bad.append(replace(u, name=cand, des=tuple(sorted(self._reach([u.de])))))
        unreadable = bad
        for de in [d for d, e in entries.items() if e.type == 184 and d not in referenced]:
            self._ok_roots.append(de)
        for nm, de, node, attrs in parts:
            self._check_finite(node, de)
            cand, k = nm, 1
            while cand in taken:
                k += 1
                cand = f"{nm}_{k}"
            taken.add(cand)
            out_parts.append(m.Part(cand, solid=node, attributes=attrs))
        failed = {u.de: u.name for u in unreadable}
        report = IgesReport(self.path, self.units, self.file_units, self.factor,
                            self._skipped(curve_fail, failed), tuple(dict.fromkeys(self.warnings)))
        return IgesContents(tuple(out_parts), tuple(curves), tuple(unreadable), report)

    def _references(self, de: int) -> list[int]:
        e = self.entries[de]
        p = self.params(de)
        t = e.type
        if t == 102:
            n = p.count(1, "number of constituents", 1)
            return [p.pointer(k, f"constituent {k - 1}") for k in range(2, 2 + n)]
        if t in (162, 164):
            return [p.pointer(1, "profile curve")]
        if t == 180:
            return self.solid_children(de)
        if t == 184:
            n = p.count(1, "number of items N", 2)
            return [p.pointer(k, f"item {k - 1}") for k in range(2, 2 + n)]
        if t == 430:
            return [p.pointer(1, "solid")]
        if t == 308:
            return self.members(de)
        if t == 408:
            return [p.pointer(1, "subfigure definition")]
        return []

    def _assembly_parts(self, de: int, parts: list, unreadable: list) -> None:
        top = _mul(self.root_map, self.chain(de))
        base = self._part_name(de)
        for j, (item, M) in enumerate(self._assembly_items(de), 1):
            nm = self._part_name(item, fallback=f"{base}_{j}")
            try:
                node = self.local(item)
                node = self.place(node, _mul(top, _mul(M, self.placement(item))), item)
            except _Unsupported as u:
                unreadable.append(Unreadable(nm, item, u.describe(item), u.etype, u.de))
                continue
            self._ok_roots.append(item)
            if node is not None:
                parts.append((nm, item, node, self.attributes(item) or self.attributes(de)))

    def _part_name(self, de: int, fallback: str | None = None) -> str:
        e = self.entries[de]
        cands: list[str | None] = []
        if e.type == 408:
            try:
                d = self.params(de).pointer(1, "subfigure definition")
                cands.append(self.params(d).string(2))
            except IgesError:
                pass
        cands.append(self.name_of(de))
        if e.label:
            cands.append(f"{e.label}_{e.subscript}" if e.subscript else e.label)
        if e.type == 430:
            try:
                ref = self.params(de).pointer(1, "solid")
                cands.append(self.name_of(ref))
            except IgesError:
                pass
        cands.append(fallback)
        # the entity's own name property (406 form 15, which sp writes for a part whose name is not a
        # plain .sp name) is kept as it is: .sp quotes any name, so names round-trip (issue 16). The
        # subfigure's name, the 8-column DE label and the fallbacks become plain .sp names, as before.
        own = self.name_of(de)
        if own and own.strip() and own.isprintable():
            return own.strip()
        for c in cands:
            a = m.plain_name(c)
            if a:
                return a
        return f"{_PART_KIND.get(e.type, 'entity')}_{de}"

    def _collect_curves(self, root: int, curves: list, fails: dict) -> None:
        """The curves inside subfigure instances (nested ones too), placed in the model frame."""
        stack = [(root, self.root_map, (root,))]
        count = 0
        while stack:
            de, M, path = stack.pop()
            count += 1
            if count > MAX_PLACEMENTS:
                self.warnings.append(f"DE {root}: more than {MAX_PLACEMENTS} nested subfigure "
                                     "placements; the rest of the curves are not listed")
                return
            p = self.params(de)
            d = p.pointer(1, "subfigure definition")
            Mi = _mul(_mul(M, self.placement(de)), self._instance_map(p))
            for mem in reversed(self.members(d)):
                t = self.entries[mem].type
                if t == 408:
                    if len(path) > 64:
                        raise p.error("subfigure instances nested more than 64 deep (a cycle?)")
                    stack.append((mem, Mi, path + (mem,)))
                elif t in _CURVES:
                    try:
                        segs = self.curve(mem, Mi)
                    except _Unsupported as u:
                        fails[mem] = u.reason if u.de == mem else u.describe().replace("it uses", "uses")
                        continue
                    curves.append(Placed(path + (mem,), t, _as_curve(segs, self.name_of(mem))))
        curves.sort(key=lambda c: c.path)

    def _check_finite(self, node, de: int) -> None:
        for n in m.walk(node):
            if isinstance(n, m.Boolean):
                continue
            vals = []
            for v in vars(n).values():
                if isinstance(v, np.ndarray):
                    vals.append(v)
                elif isinstance(v, float):
                    vals.append(np.array([v]))
                elif isinstance(v, m.Line):
                    vals.extend((v.start, v.end))
            c = getattr(n, "curve", None)
            if c is not None:
                for s in _curve_parts(c):
                    vals.extend(x for x in vars(s).values() if isinstance(x, np.ndarray))
            if any(not np.all(np.isfinite(v)) for v in vals):
                e = self.entries[de]
                raise IgesError("the geometry overflows (a scale or coordinate too large)",
                                path=self.path, line=e.line, entity=e.where)

    def _deps(self, de: int) -> list[int]:
        """The entities that ``de`` uses: its parameter-data references, its 124 and its
        properties (lenient: what cannot be read adds nothing)."""
        e = self.entries[de]
        out = list(self._prop_des.get(de, ()))
        if e.transform > 0 and e.transform in self.entries:
            out.append(e.transform)
        try:
            if e.type == 184:
                p = self.params(de)
                n = p.count(1, "number of items N", 2)
                out += [p.pointer(k, "item") for k in range(2, 2 + 2 * n) if p.int(k, "item") != 0]
            elif e.type in (102, 162, 164, 180, 430, 308, 408):
                out += self._references(de)
        except IgesError:
            pass
        return out

    def _reach(self, roots) -> set[int]:
        seen: set[int] = set()
        stack = list(roots)
        while stack:
            de = stack.pop()
            if de in seen or de not in self.entries:
                continue
            seen.add(de)
            stack.extend(self._deps(de))
        return seen

    def _skipped(self, curve_fail: dict[int, str], failed: dict[int, str]) -> tuple[SkippedEntity, ...]:
        used = self._reach(self._ok_roots)
        in_failed: dict[int, str] = {}
        for root, name in failed.items():
            for de in self._reach([root]):
                in_failed.setdefault(de, name)
        groups: dict[int, dict[str, list[int]]] = {}
        for de, e in self.entries.items():
            if de in used:
                continue
            if de in curve_fail:
                reason = curve_fail[de]
            elif de in in_failed and (e.type in _SOLIDS or e.type in _CURVES or e.type in (124, 308, 406)):
                reason = "in a part that cannot be read"
            elif e.type in _CURVES:
                reason = "curve that no solid uses and that is not independent"
            elif e.type in _SOLIDS:
                reason = "solid entity that no part uses"
            elif e.type == 124:
                reason = "transformation matrix that no translated entity uses"
            else:
                reason = _skip_reason(e.type)
            groups.setdefault(e.type, {}).setdefault(reason, []).append(de)
        out = []
        for t, by_reason in sorted(groups.items()):
            des = sorted(d for v in by_reason.values() for d in v)
            reasons = sorted(by_reason, key=lambda r: -len(by_reason[r]))
            reason = "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else "")
            out.append(SkippedEntity(t, des[0], len(des), reason, tuple(des)))
        return tuple(out)


# --------------------------------------------------------------------------------------- helpers


class _PolyMark:
    """The lines of one copious-data polyline (kept together so that a closed one becomes one
    Polygon)."""

    def __init__(self, lines, name):
        self.lines, self.name = lines, name


def _ends(seg) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(seg, m.Line):
        return seg.start, seg.end
    if isinstance(seg, m.Conic) and seg.is_arc:
        return seg.start, seg.end
    raise ValueError("not an open segment")  # pragma: no cover - circles are handled before


def _chord(start, end, tol) -> list:
    if float(np.linalg.norm(end - start)) > tol:
        return [m.Line(end, start)]
    return []


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"


def _union(nodes: list, name):
    nodes = [n for n in nodes if n is not None]
    if not nodes:
        return None
    acc = nodes[0]
    for n in nodes[1:]:
        acc = m.Union(acc, n)
    if name is not None and isinstance(acc, m.Boolean):
        acc = replace(acc, name=name)
    return acc


def _as_curve(segs: list, name):
    """A standalone curve: one segment as it is; a closed chain of lines a Polygon; else Composite."""
    flat: list = []
    for s in segs:
        flat.extend(s.lines if isinstance(s, _PolyMark) else [s])
    if len(segs) == 1 and isinstance(segs[0], _PolyMark):
        name = name or segs[0].name
    if len(flat) == 1:
        return flat[0] if name is None or flat[0].name else replace(flat[0], name=name)
    if all(isinstance(s, m.Line) for s in flat) and np.array_equal(flat[0].start, flat[-1].end):
        return m.Polygon(tuple(flat), name=name)
    return m.Composite(tuple(flat), name=name)


def _without_normals(curve):
    if isinstance(curve, (m.Circle, m.Conic)):
        return replace(curve, normal=None)
    if isinstance(curve, m.Composite):
        return m.Composite(tuple(replace(s, normal=None) if isinstance(s, m.Conic) else s
                                 for s in curve.curves), name=curve.name)
    return curve


def _curve_parts(c):
    if isinstance(c, m.Polygon):
        return c.lines
    if isinstance(c, m.Composite):
        return c.curves
    return (c,)


def translate(f: IgesFile) -> IgesContents:
    """Translate a parsed file (see the module docstring)."""
    return _Translator(f).run()
