"""What sp's IGES translator knows of entity types (names, units, the sets of the CSG subset, why an
entity is skipped) and what it gives back (:class:`IgesContents`, :class:`IgesReport`, ...)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ... import model as m

__all__ = ["SkippedEntity", "IgesReport", "Placed", "Unreadable", "IgesContents", "Unsupported", "TYPE_NAMES",
           "PART_KIND", "UNIT_FLAGS", "UNIT_NAMES", "UNITLESS", "SP_NORMAL", "SP_AXIS", "TWO_PI", "PRIMITIVES",
           "SOLIDS", "CURVES", "BREP", "SURFACES", "ANNOTATION", "MAX_PRIMITIVES", "MAX_CHAIN", "MAX_PLACEMENTS",
           "unsupported_reason", "skip_reason"]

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
PART_KIND = {150: "block", 152: "wedge", 154: "cylinder", 156: "cone", 158: "sphere", 160: "torus",
              162: "revsolid", 164: "lexsolid", 168: "ellipsoid", 180: "tree", 184: "assembly",
              430: "instance", 408: "subfigure", 186: "brep"}

#: IGES units flag -> (file unit, model unit, factor from the file unit to the model unit).
UNIT_FLAGS: dict[int, tuple[str, str, float]] = {
    1: ("inch", "inch", 1.0), 2: ("mm", "mm", 1.0), 4: ("foot", "inch", 12.0),
    5: ("mile", "m", 1609.344), 6: ("m", "m", 1.0), 7: ("km", "m", 1000.0),
    8: ("mil", "inch", 0.001), 9: ("micron", "mm", 0.001), 10: ("cm", "cm", 1.0),
    11: ("microinch", "inch", 1e-6),
}
UNIT_NAMES = {"IN": 1, "INCH": 1, "INCHES": 1, "MM": 2, "MILLIMETER": 2, "MILLIMETRE": 2,
               "FT": 4, "FOOT": 4, "FEET": 4, "MI": 5, "MILE": 5, "M": 6, "METER": 6, "METRE": 6,
               "KM": 7, "MIL": 8, "UM": 9, "MICRON": 9, "MICRONS": 9, "CM": 10, "UIN": 11}
#: The units name sp writes (flag 3) for a model without units.
UNITLESS = "UNITLESS"
#: Generic-data (406 form 27) property names sp writes to carry exact numbers IGES has no field for.
SP_NORMAL = "sp_normal"
SP_AXIS = "sp_axis"

PRIMITIVES = {150, 152, 154, 156, 158, 160, 162, 164, 168}
SOLIDS = PRIMITIVES | {180, 184, 430, 408}
CURVES = {100, 102, 104, 106, 110}
BREP = {186, 502, 504, 508, 510, 514}
SURFACES = {108, 114, 118, 120, 122, 128, 140, 141, 142, 143, 144, 190, 192, 194, 196, 198}
ANNOTATION = {106, 125, 202, 204, 206, 208, 210, 212, 213, 214, 216, 218, 220, 222, 228, 230}
#: How far a Boolean tree may expand (primitives counted with repetition) before it is refused.
MAX_PRIMITIVES = 1_000_000
MAX_CHAIN = 256
MAX_PLACEMENTS = 200_000


def unsupported_reason(t: int) -> str:
    """Why a part that depends on an entity of type ``t`` cannot be read."""
    if t == 186:
        return ("a B-rep solid (faces, loops, edges); sp reads CSG solids only (primitives, "
                "extrusions, revolutions and Boolean trees): export the part as CSG, or as a mesh")
    if t in BREP:
        return "B-rep topology; sp reads CSG solids only"
    if t in SURFACES:
        return "a surface (NURBS or analytic); sp reads CSG solids only"
    return f"{TYPE_NAMES.get(t, 'an entity type')} is outside the CSG subset sp reads"


def skip_reason(t: int) -> str:
    if t in ANNOTATION:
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
    if t in SURFACES:
        return "surface: sp reads CSG solids only"
    if t in BREP:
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


class Unsupported(Exception):
    """A part depends on an entity sp does not read."""

    def __init__(self, etype: int, de: int, reason: str):
        super().__init__(reason)
        self.etype, self.de, self.reason = etype, de, reason

    def describe(self, top: int | None = None) -> str:
        what = f"{TYPE_NAMES.get(self.etype, f'type {self.etype}')} ({self.etype})"
        if top == self.de:
            return f"it is a {what}: {self.reason}"
        return f"it uses {what} at DE {self.de}: {self.reason}"

