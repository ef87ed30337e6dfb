"""STEP in (XCAF: names, placements, colours, units, groups) and the B-rep parts of IGES files,
through OpenCASCADE in a forked child (the rules: :mod:`sp.formats.occ`)."""

from __future__ import annotations

import logging
from pathlib import Path

from ... import model as m
from ...errors import SceneError
from .kernel import (MM_OF_UNIT, closed_solids, count_shapes, isolated, label_name, require, silence,
                     solids_of)
from .tessellation import mesh_part

__all__ = ["read_step", "iges_brep_parts", "iges_surface_parts"]

log = logging.getLogger("sp")


def read_step(path, *, mesh_accuracy: float | None = None) -> m.Assembly:
    """An :class:`~sp.model.Assembly` of mesh parts from a STEP file (see the module docstring);
    OpenCASCADE runs in a child process (:func:`isolated`)."""
    require(path, "reading STEP")
    return isolated(_read_step, path, mesh_accuracy=mesh_accuracy, where=str(path))


def _read_step(path, *, mesh_accuracy: float | None = None) -> m.Assembly:
    silence()
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.OCP.collections import Sequence_TCollection_AsciiString, Sequence_TDF_Label
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    where = str(path)
    p = Path(path)
    if not p.is_file():
        raise SceneError("no such file", path=where)
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    reader.SetColorMode(True)
    reader.SetLayerMode(False)
    try:
        status = reader.ReadFile(where)
    except Exception as e:  # OpenCASCADE raises Standard_Failure on some damaged files
        raise SceneError(f"OpenCASCADE cannot read the STEP file: {e}", path=where) from None
    if status != IFSelect_RetDone:
        raise SceneError(f"not a readable STEP file (OpenCASCADE's reader says {status.name})", path=where)
    # the file's length unit: the shapes are read in it when sp knows it (else in mm)
    names = Sequence_TCollection_AsciiString()
    try:
        reader.ChangeReader().FileUnits(names, Sequence_TCollection_AsciiString(),
                                        Sequence_TCollection_AsciiString())
        file_units = {names.Value(i).ToCString().strip().upper() for i in range(1, names.Size() + 1)}
    except Exception:  # pragma: no cover - units are optional in the file
        file_units = set()
    by_name = {"MILLIMETRE": "mm", "MILLIMETER": "mm", "MM": "mm", "CENTIMETRE": "cm",
               "CENTIMETER": "cm", "CM": "cm", "METRE": "m", "METER": "m", "M": "m", "INCH": "inch",
               "IN": "inch"}
    known = {by_name[n] for n in file_units if n in by_name}
    units = next(iter(known)) if len(known) == 1 else "mm"
    if len(known) != 1 and file_units:
        log.warning("%s: length unit(s) %s; read in %s", where, ", ".join(sorted(file_units)), units)
    if reader.NbRootsForTransfer() == 0:
        raise SceneError("the STEP file holds no shape (no product or shape representation to "
                         "translate)", path=where)
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, MM_OF_UNIT[units] / 1000.0)
    try:
        ok = reader.Transfer(doc)
    except Exception as e:
        raise SceneError(f"OpenCASCADE cannot translate the STEP file: {e}", path=where) from None
    if not ok:
        raise SceneError("OpenCASCADE could not translate the STEP file's shapes", path=where)
    st = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    ct = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    free = Sequence_TDF_Label()
    st.GetFreeShapes(free)
    leaves = _leaves(st, ct, [free.Value(i) for i in range(1, free.Size() + 1)])
    if not leaves:
        raise SceneError("the STEP file holds no shape", path=where)
    # names: a product used by several instances gives name_1, name_2, ...
    uses: dict[str, int] = {}
    for lf in leaves:
        uses[lf["key"]] = uses.get(lf["key"], 0) + 1
    seen: dict[str, int] = {}
    taken: set[str] = set()
    parts = []
    skipped = []
    for lf in leaves:
        raw = (lf["name"] or "").strip()
        base = raw if raw and raw.isprintable() else (m.plain_name(raw) or "part")
        if uses[lf["key"]] > 1:
            seen[lf["key"]] = seen.get(lf["key"], 0) + 1
            cand = f"{base}_{seen[lf['key']]}"
        else:
            cand = base
        nm, k = cand, 1
        while nm in taken:
            k += 1
            nm = f"{cand}_{k}"
        taken.add(nm)
        shape = lf["shape"]
        if not solids_of(shape) and _count_faces(shape) == 0:
            skipped.append(nm)
            continue
        try:
            shape, note = closed_solids(shape, where, nm)
        except SceneError:
            if not solids_of(shape):
                skipped.append(nm)  # wire frame or surfaces only: not a part
                continue
            raise
        if note:
            log.info("%s: '%s': %s", where, nm, note)
        attrs = []
        if lf["group"]:
            g = m.plain_name(lf["group"])
            if g:
                attrs.append(m.Attribute("group", (g,)))
        if lf["color"] is not None:
            attrs.append(m.Attribute("color", tuple(round(c, 4) for c in lf["color"])))
        parts.append(mesh_part(nm, shape, accuracy=mesh_accuracy, attributes=attrs, where=where))
    if skipped:
        log.warning("%s: %d shape(s) without solids skipped: %s", where, len(skipped), ", ".join(skipped[:8]))
    if not parts:
        raise SceneError("the STEP file holds no solid (only curves or open surfaces)", path=where)
    return m.Assembly(tuple(parts), units, source=where)


def _count_faces(shape) -> int:
    from OCP.TopAbs import TopAbs_FACE
    return count_shapes(shape, TopAbs_FACE)


def _color(ct, *labels):
    from OCP.Quantity import Quantity_Color
    from OCP.XCAFDoc import XCAFDoc_ColorCurv, XCAFDoc_ColorGen, XCAFDoc_ColorSurf
    c = Quantity_Color()
    for lab in labels:
        if lab is None:
            continue
        for kind in (XCAFDoc_ColorGen, XCAFDoc_ColorSurf, XCAFDoc_ColorCurv):
            try:
                if ct.GetColor_s(lab, kind, c):
                    return (c.Red(), c.Green(), c.Blue())
            except Exception:  # pragma: no cover
                return None
    return None


def _leaves(st, ct, roots) -> list[dict]:
    """The simple shapes of the product structure, placed: per leaf its product ``name``, a
    ``key`` of the product (its label entry), the located ``shape``, the innermost sub-assembly
    ``group`` (below the top level) and the ``color``. Iterative, depth-limited."""
    from OCP.OCP.collections import Sequence_TDF_Label
    from OCP.TCollection import TCollection_AsciiString
    from OCP.TDF import TDF_Label, TDF_Tool
    from OCP.TopLoc import TopLoc_Location

    def entry(lab) -> str:
        s = TCollection_AsciiString()
        TDF_Tool.Entry_s(lab, s)
        return s.ToCString()

    out: list[dict] = []
    # (label, location, groups (names of enclosing assemblies), instance label)
    stack = [(r, TopLoc_Location(), (), None) for r in reversed(roots)]
    count = 0
    while stack:
        lab, loc, groups, inst = stack.pop()
        count += 1
        if count > 2_000_000 or len(groups) > 64:
            raise SceneError("the STEP product structure is too deep or too large (a cycle?)")
        if st.IsAssembly_s(lab):
            comps = Sequence_TDF_Label()
            st.GetComponents_s(lab, comps, False)
            here = groups + ((label_name(lab) or "assembly"),)
            for i in range(comps.Size(), 0, -1):
                c = comps.Value(i)
                ref = TDF_Label()
                if not st.GetReferredShape_s(c, ref):
                    continue
                stack.append((ref, loc.Multiplied(st.GetLocation_s(c)), here, c))
            continue
        shape = st.GetShape_s(lab)
        if shape.IsNull():
            continue
        if not loc.IsIdentity():
            shape = shape.Moved(loc)
        color = _color(ct, inst, lab)
        if color is None:
            try:
                from OCP.Quantity import Quantity_Color
                from OCP.XCAFDoc import XCAFDoc_ColorGen, XCAFDoc_ColorSurf
                c = Quantity_Color()
                if ct.GetInstanceColor(shape, XCAFDoc_ColorSurf, c) or ct.GetInstanceColor(shape, XCAFDoc_ColorGen, c):
                    color = (c.Red(), c.Green(), c.Blue())
            except Exception:  # pragma: no cover
                pass
        out.append({"name": label_name(lab) or (label_name(inst) if inst is not None else None),
                    "key": entry(lab), "shape": shape, "color": color,
                    "group": groups[-1] if len(groups) > 1 else None})
    return out


# ------------------------------------------------------------------------------------ IGES B-rep


def iges_brep_parts(path, items, *, units: str | None, mesh_accuracy: float | None = None) -> list[m.Part]:
    """Mesh parts of the IGES entities that sp's CSG reader cannot translate: ``items`` is a list of
    ``(name, de, attributes)`` of top-level entities; each is transferred by OpenCASCADE's IGES
    reader and tessellated. ``units`` is the unit sp's reader gives the assembly (OpenCASCADE reads
    in mm)."""
    require(path, "reading B-rep solids from IGES")
    return isolated(_iges_brep_parts, path, items, units=units, mesh_accuracy=mesh_accuracy,
                    where=str(path))


def _iges_brep_parts(path, items, *, units: str | None, mesh_accuracy: float | None = None) -> list[m.Part]:
    silence()
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESCAFControl import IGESCAFControl_Reader
    where = str(path)
    reader = IGESCAFControl_Reader()
    try:
        status = reader.ReadFile(where)
    except Exception as e:
        raise SceneError(f"OpenCASCADE cannot read the IGES file: {e}", path=where) from None
    if status != IFSelect_RetDone:
        raise SceneError(f"OpenCASCADE cannot read the IGES file ({status.name})", path=where)
    scale = 1.0 / MM_OF_UNIT[units] if units in MM_OF_UNIT else 1.0
    parts = []
    raw_solids = 0
    for name, de, attrs in items:
        reader.ClearShapes()
        try:
            ok = reader.TransferOne((de + 1) // 2)
        except Exception as e:
            raise SceneError(f"OpenCASCADE cannot translate DE {de}: {e}", path=where, entity=name) from None
        if not ok or reader.NbShapes() == 0:
            raise SceneError(f"OpenCASCADE translates nothing of DE {de}", path=where, entity=name)
        shape = reader.OneShape()
        raw_solids += len(solids_of(shape))
        if scale != 1.0:
            from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
            from OCP.gp import gp_Pnt, gp_Trsf
            tr = gp_Trsf()
            tr.SetScale(gp_Pnt(0, 0, 0), scale)
            shape = BRepBuilderAPI_Transform(shape, tr, True).Shape()
        shape, note = closed_solids(shape, where, name)
        if note:
            log.info("%s: '%s' (DE %d): %s", where, name, de, note)
        parts.append(mesh_part(name, shape, accuracy=mesh_accuracy, attributes=attrs, where=where,
                               source=f"{where}:DE {de}"))
    log.info("%s: OpenCASCADE read %d B-rep solid(s) in %d part(s)", where, raw_solids, len(parts))
    return parts


def iges_surface_parts(path, *, name: str, units: str | None,
                       mesh_accuracy: float | None = None) -> list[m.Part]:
    """Mesh parts of an IGES file that holds surfaces and no solid (trimmed surfaces 144, bounded
    surfaces 143, faces): OpenCASCADE transfers every root, the faces are sewn, and each closed
    shell is a part (``name``, or ``name_1``, ``name_2``, ...). Faces that do not close are a
    :class:`SceneError` with the number of free edges."""
    require(path, "reading surfaces from IGES")
    return isolated(_iges_surface_parts, path, name=name, units=units, mesh_accuracy=mesh_accuracy,
                    where=str(path))


def _iges_surface_parts(path, *, name: str, units: str | None,
                        mesh_accuracy: float | None = None) -> list[m.Part]:
    silence()
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESCAFControl import IGESCAFControl_Reader
    where = str(path)
    reader = IGESCAFControl_Reader()
    if reader.ReadFile(where) != IFSelect_RetDone:
        raise SceneError("OpenCASCADE cannot read the IGES file", path=where)
    reader.TransferRoots()
    shape = reader.OneShape()
    scale = 1.0 / MM_OF_UNIT[units] if units in MM_OF_UNIT else 1.0
    if scale != 1.0:
        from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
        from OCP.gp import gp_Pnt, gp_Trsf
        tr = gp_Trsf()
        tr.SetScale(gp_Pnt(0, 0, 0), scale)
        shape = BRepBuilderAPI_Transform(shape, tr, True).Shape()
    solid, note = closed_solids(shape, where, name)
    solids = solids_of(solid)
    log.info("%s: %s", where, note or f"{len(solids)} solid(s)")
    names = [name] if len(solids) == 1 else [f"{name}_{k}" for k in range(1, len(solids) + 1)]
    return [mesh_part(nm, s, accuracy=mesh_accuracy, where=where) for nm, s in zip(names, solids)]

