"""IGES: the seed's CAD input (fixed-format ASCII IGES, ``iges-reference.md``).

Three parts, one job each:

- :mod:`.layout` parses the file layout: cards, the Start, Global, Directory Entry and Parameter
  Data sections, Hollerith strings, delimiters, continuation over lines;
- :mod:`.translate` turns the entities of the CSG subset into :mod:`sp.model` values in one frame
  (100, 102, 104, 106, 110, 124, 150-168, 162, 164, 180, 184, 308, 408, 430) and lists the rest:
  its core (units, properties, matrices, the parts of the file) there, curves and profiles in
  :mod:`.curves`, solids and Boolean trees in :mod:`.solids`, typed parameters in :mod:`.params`,
  the entity types and the results in :mod:`.entities`;
- :mod:`.writer` writes the same subset.

The API::

    asm = read("part.igs")                       # Assembly; logs one line listing what was skipped
    asm, report = read_report("part.igs")        # ... and the IgesReport
    contents = read_entities("drawing.igs")      # parts, translated curves, failures, report
    text = dumps(asm); write(asm, "out.igs")

What a part is: each top-level 408 instance of a 308 definition that holds solids, each item of a
top-level 184, and each independent top-level solid (150-168, 162, 164, 180, 430). Its name is the
subfigure name, else a 406 form 15 name property, else the entity label and subscript, else
``type_DE`` (``block_17``), made into a ``.sp`` name (lower case, ``_`` for other characters) and
unique (``bann``, ``bann_2``). Attributes come from 406 form 27 (generic data) properties.

Units: the Assembly's unit is the Global section's when the model knows it (inch, mm, cm, m); feet,
mils and microinches are converted to inches, miles and kilometres to metres, microns to mm (the
report says so); lengths are also divided by the Global model-space scale. A units flag 3 named
``UNITLESS`` (what the writer emits for a model without units) reads as no unit.

Conventions that real files decided (where ``iges-reference.md`` says otherwise or is unsure):

- a 408 places its definition as ``M_408(S x) + (X, Y, Z)``: the instance translation is not
  turned by the 408's own matrix (the WiZ-Worx file ``408_x/f408x.igs`` and OpenCASCADE agree);
- 162 form 0 is "closed to the axis" (an open curve joined to the axis), form 1 "closed to
  itself", as the reference's three sources say;
- conics are written in IGES standard position, which other readers assume.

A written model reads back equal (``.sp -> .igs -> .sp``); the few things IGES cannot say are in
:mod:`.writer`'s docstring.
"""

from __future__ import annotations

import logging
from pathlib import Path

from ... import model as m
from ...errors import IgesError, SceneError
from ..kr import MAX_BYTES  # the one size limit of scene files: 64 MiB, as for .sp
from .layout import IgesFile, parse
from .entities import IgesContents, IgesReport, Placed, SkippedEntity, TYPE_NAMES, Unreadable
from .translate import translate
from .writer import dumps, write

__all__ = [
    "read", "reads", "read_report", "reads_report", "read_entities", "reads_entities", "parse",
    "dumps", "write", "IgesReport", "SkippedEntity", "IgesContents", "Placed", "Unreadable",
    "IgesFile", "TYPE_NAMES",
]

log = logging.getLogger("sp")


def _load(path) -> bytes:
    """The bytes of an IGES file, refused from its size (before reading) over :data:`MAX_BYTES`."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise SceneError(f"file is {size / 2**20:.0f} MiB; IGES files are read up to "
                             f"{MAX_BYTES / 2**20:.0f} MiB", path=str(path))
        return p.read_bytes()
    except OSError as e:
        raise SceneError(f"cannot read the file: {e.strerror or e}", path=str(path)) from None


def reads_entities(data: str | bytes, path: str = "<string>") -> IgesContents:
    """Translate IGES text (or bytes): parts, the independent curves in the model frame, the parts
    that cannot be read and the report. Raises :class:`IgesError` only for a damaged file; a file
    with curves and no solids is fine here."""
    return translate(parse(data, str(path)))


def read_entities(path) -> IgesContents:
    """:func:`reads_entities` of a file."""
    return reads_entities(_load(path), str(path))


def reads_report(data: str | bytes, path: str = "<string>", *,
                 mesh_accuracy: float | None = None) -> tuple[m.Assembly, IgesReport]:
    """The Assembly of IGES text and the report of what was skipped.

    Parts that are B-rep solids (186, 514 shells, faces, trimmed surfaces) are read through
    OpenCASCADE when the extra ``sp[cad]`` is installed (:func:`sp.formats.occ.iges_brep_parts`,
    tessellated at ``mesh_accuracy``) and join the CSG parts; without it they are an error that
    says what to install. Raises :class:`IgesError` when a part depends on other entities sp does
    not read (the message names each such part and the entity), or when the file holds no solid.
    """
    c = reads_entities(data, path)
    r = c.report
    brep = [u for u in c.unreadable if u.entity_type in _BREP_TYPES]
    occ_note, extra = "", None
    if brep and len(brep) == len(c.unreadable):
        # B-rep solids: OpenCASCADE reads them (the extra sp[cad]); they join the CSG parts
        from ..occ import kernel as occ
        if not occ.available():
            occ_note = (f"; sp reads B-rep solids through OpenCASCADE, which is not installed: "
                        f"install it with: {occ.INSTALL_HINT}")
    if occ_note == "" and brep and len(brep) == len(c.unreadable):
        try:
            extra = _brep_parts(data, path, brep, r.units, mesh_accuracy)
        except SceneError as e:
            # what sp cannot translate and OpenCASCADE cannot read either: the error below, and why
            occ_note = f"; OpenCASCADE cannot read them either: {e.message}"
            extra = None
    if brep and len(brep) == len(c.unreadable) and extra is not None:
        # the 186 roots and their topology (514 shells, 510 faces, 508 loops, 504 edges, 502
        # vertices) went to OpenCASCADE; their surfaces and curves stay listed as sp skipped them
        r = _without(r, {d for u in brep for d in u.des}, {186, 502, 504, 508, 510, 514})
        c = IgesContents(c.parts + tuple(extra), c.curves, (), r)
    if c.unreadable:
        by_reason: dict[str, list[Unreadable]] = {}
        for u in c.unreadable:
            by_reason.setdefault(u.reason, []).append(u)
        lines = []
        for reason, us in list(by_reason.items())[:5]:
            names = ", ".join(f"'{u.name}' (DE {u.de})" for u in us[:6]) + (", ..." if len(us) > 6 else "")
            lines.append(f"{names}: {reason}")
        more = f"; and {len(by_reason) - 5} more causes" if len(by_reason) > 5 else ""
        first = c.unreadable[0]
        n = len(c.unreadable)
        raise IgesError(f"{n} part{'s' if n > 1 else ''} cannot be read: " + "; ".join(lines) + more
                        + occ_note,
                        path=str(path), entity=f"DE {first.entity_de or first.de}")
    surf_note = ""
    if not c.parts and any(sk.type in _SURFACE_TYPES for sk in r.skipped):
        # surfaces and no solid (a writer's B-rep as trimmed surfaces): OpenCASCADE sews them
        from ..occ import kernel as occ
        if not occ.available():
            surf_note = (f"; sp sews surfaces into solids through OpenCASCADE, which is not installed: "
                         f"install it with: {occ.INSTALL_HINT}")
        else:
            try:
                got = _surface_parts(data, path, r.units, mesh_accuracy)
            except SceneError as e:
                surf_note = f"; OpenCASCADE does not make a closed solid of its surfaces: {e.message}"
            else:
                r = _without(r, {sk_de for sk in r.skipped if sk.type in _SURFACE_TYPES | {142}
                                 for sk_de in sk.des}, {186, 502, 504, 508, 510, 514})
                c = IgesContents(tuple(got), c.curves, (), r)
    if not c.parts:
        what = f"{len(c.curves)} curve(s) and " if c.curves else ""
        biggest = sorted(r.skipped, key=lambda s: (-s.count, s.type))
        skipped = "; ".join(str(s) for s in biggest[:8])
        raise IgesError(f"no solids in the file: it holds {what}"
                        f"{sum(s.count for s in r.skipped)} entities sp does not plan with"
                        + (f" ({skipped}{'; ...' if len(r.skipped) > 8 else ''})" if skipped else "")
                        + ". sp plans CSG solids (150-168, 162, 164, 180, 184, 430 and 308/408 "
                        "subfigures of them); read_entities() gives the curves" + surf_note,
                        path=str(path))
    asm = m.Assembly(c.parts, units=r.units, source=str(path))
    return asm, r


def read_report(path, *, mesh_accuracy: float | None = None) -> tuple[m.Assembly, IgesReport]:
    """:func:`reads_report` of a file."""
    return reads_report(_load(path), str(path), mesh_accuracy=mesh_accuracy)


def reads(data: str | bytes, path: str = "<string>", *, mesh_accuracy: float | None = None) -> m.Assembly:
    """The Assembly of IGES text; what was skipped is logged as one warning line."""
    asm, report = reads_report(data, path, mesh_accuracy=mesh_accuracy)
    _log(report)
    return asm


def read(path, *, mesh_accuracy: float | None = None) -> m.Assembly:
    """The Assembly of an IGES file; what was skipped is logged as one warning line."""
    return reads(_load(path), str(path), mesh_accuracy=mesh_accuracy)


#: Entity types whose parts OpenCASCADE reads (B-rep topology and the surfaces of its faces).
_BREP_TYPES = {186, 502, 504, 508, 510, 514, 108, 114, 118, 120, 122, 128, 140, 141, 142, 143, 144,
               190, 192, 194, 196, 198}


def _without(report: IgesReport, read: set[int], types: set[int]) -> IgesReport:
    """The report less the entities that OpenCASCADE translated (``read``, and every entity of
    the B-rep topology ``types``)."""
    from dataclasses import replace
    out = []
    for sk in report.skipped:
        if sk.type in types:
            continue
        des = tuple(d for d in sk.des if d not in read)
        if des:
            out.append(replace(sk, de=des[0], count=len(des), des=des))
    return replace(report, skipped=tuple(out))


#: Surfaces a file of faces without solids is made of (sewn by OpenCASCADE).
_SURFACE_TYPES = {108, 114, 118, 120, 122, 128, 140, 143, 144, 190, 192, 194, 196, 198, 510, 514}


def _surface_parts(data, path, units, mesh_accuracy) -> list[m.Part]:
    """The closed solids OpenCASCADE sews of a file's surfaces (the file, or the text in a
    temporary file when it came as a string)."""
    from ..occ import reading as occ
    from ...model import plain_name
    name = plain_name(Path(str(path)).stem) or "surfaces"
    p = Path(path)
    if p.is_file():
        return occ.iges_surface_parts(p, name=name, units=units, mesh_accuracy=mesh_accuracy)
    import os
    import tempfile
    fd, tmp = tempfile.mkstemp(suffix=".igs")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("latin-1") if isinstance(data, str) else data)
        return occ.iges_surface_parts(tmp, name=name, units=units, mesh_accuracy=mesh_accuracy)
    finally:
        os.unlink(tmp)


def _brep_parts(data, path, brep, units, mesh_accuracy) -> list[m.Part]:
    """The B-rep parts through OpenCASCADE, which reads files: the file itself, or the text written
    to a temporary file when it came as a string."""
    from ..occ import reading as occ
    items = [(u.name, u.de, ()) for u in brep]
    p = Path(path)
    if p.is_file():
        return occ.iges_brep_parts(p, items, units=units, mesh_accuracy=mesh_accuracy)
    import os
    import tempfile
    fd, tmp = tempfile.mkstemp(suffix=".igs")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("latin-1") if isinstance(data, str) else data)
        parts = occ.iges_brep_parts(tmp, items, units=units, mesh_accuracy=mesh_accuracy)
    finally:
        os.unlink(tmp)
    return [m.Part(pt.name, mesh=m.MeshData(pt.mesh.vertices, pt.mesh.faces, source=f"{path}:{pt.name}"),
                   attributes=pt.attributes) for pt in parts]


def _log(report: IgesReport) -> None:
    """One warning line for what was skipped and one for the other warnings, if any."""
    if report.skipped:
        log.warning("%s", report.summary())
    if report.warnings:
        n = len(report.warnings)
        log.warning("%s: %d warning%s: %s", report.path, n, "s" if n > 1 else "", "; ".join(report.warnings))
