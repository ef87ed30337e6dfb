"""STEP out: an assembly (or each state of a plan) as a STEP AP214 assembly, one product per part;
CSG primitives as exact B-rep, other parts faceted (the rules: :mod:`sp.formats.occ`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ... import model as m
from ...errors import SceneError
from .kernel import MM_OF_UNIT, STEP_UNIT_NAME, bounding_box, brep_volume, require

__all__ = ["write_step", "part_shapes", "write_plan_steps", "part_shape"]


def write_step(assembly: m.Assembly, path, *, poses: dict | None = None, shapes: dict | None = None) -> None:
    """Write ``assembly`` as a STEP (AP214) assembly: one product per part (see the module
    docstring). ``poses`` (part name -> ``[tx, ty, tz, qw, qx, qy, qz]``, applied to the assembled
    geometry as a plan's path poses are) places parts elsewhere than assembled; ``shapes`` (part
    name -> ``(local shape, centre)``, from :func:`part_shapes`) reuses shapes already made."""
    require(path, "writing STEP")
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_ColorGen, XCAFDoc_DocumentTool
    from OCP.gp import gp_Trsf, gp_Vec
    from OCP.Quantity import Quantity_Color, Quantity_TOC_RGB

    units = assembly.units or "mm"
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, MM_OF_UNIT[units] / 1000.0)
    st = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    ct = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    top = st.NewShape()
    src = Path(assembly.source).stem if assembly.source else Path(path).stem
    TDataStd_Name.Set_s(top, TCollection_ExtendedString(src or "assembly"))
    groups: dict[str, object] = {}
    made = shapes if shapes is not None else part_shapes(assembly)
    for part in assembly.parts:
        local, c = made[part.name]
        lab = st.AddShape(local, False)
        TDataStd_Name.Set_s(lab, TCollection_ExtendedString(part.name))
        col = part.attribute("color")
        if col is not None and len(col.args) == 3 and all(isinstance(x, float) for x in col.args):
            ct.SetColor(lab, Quantity_Color(*col.args, Quantity_TOC_RGB), XCAFDoc_ColorGen)
        grp = part.attribute("group")
        parent = top
        if grp is not None and grp.args:
            g = str(grp.args[0])
            if g not in groups:
                gl = st.NewShape()
                TDataStd_Name.Set_s(gl, TCollection_ExtendedString(g))
                groups[g] = gl
            parent = groups[g]
        t2 = gp_Trsf()
        pose = None if poses is None else poses.get(part.name)
        if pose is None:
            t2.SetTranslation(gp_Vec(c[0], c[1], c[2]))
        else:  # x -> R (x_local + c) + t
            from OCP.gp import gp_Quaternion
            from ... import geometry as g
            pose = np.asarray(pose, dtype=float)
            R = g.quat_matrix(pose[3:7])
            tc = R @ c + pose[:3]
            w, x, y, z = (float(q) for q in pose[3:7] / np.linalg.norm(pose[3:7]))
            t2.SetTransformation(gp_Quaternion(x, y, z, w), gp_Vec(*map(float, tc)))
        st.AddComponent(parent, lab, TopLoc_Location(t2))
    for g, gl in groups.items():
        st.AddComponent(top, gl, TopLoc_Location())
    st.UpdateAssemblies()
    w = STEPCAFControl_Writer()  # (its first construction sets the translator's defaults)
    Interface_Static.SetCVal_s("write.step.unit", STEP_UNIT_NAME[units])
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    w.SetNameMode(True)
    w.SetColorMode(True)
    w.ChangeWriter().Model().SetWriteLengthUnit(MM_OF_UNIT[units])
    if not w.Transfer(doc, STEPControl_AsIs):
        raise SceneError("OpenCASCADE could not translate the assembly to STEP", path=str(path))
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.tmp.step")
    try:
        if w.Write(str(tmp)) != IFSelect_RetDone:
            raise SceneError("OpenCASCADE could not write the STEP file", path=str(path))
        import os
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()


def part_shapes(assembly: m.Assembly) -> dict:
    """Per part name ``(shape, centre)``: the part's B-rep (:func:`part_shape`) moved so that the
    centre of its bounding box is at the origin (the part's own frame), and that centre."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf, gp_Vec
    out = {}
    for part in assembly.parts:
        shape = part_shape(part)
        lo, hi = bounding_box(shape)
        c = (lo + hi) / 2
        t = gp_Trsf()
        t.SetTranslation(gp_Vec(-c[0], -c[1], -c[2]))
        out[part.name] = (BRepBuilderAPI_Transform(shape, t, True).Shape(), c)  # a copy
    return out


def write_plan_steps(assembly: m.Assembly, plan, folder) -> list[Path]:
    """A plan as STEP files, one per state: ``step_000.step`` the start (a disassembly's assembled
    state, an assembly's parts at the start of their insertion paths), then ``step_NNN.step`` after
    step NNN, each part at the end of its step's path once its step is done and at the start of it
    before. Names and placements as :func:`write_step`; the shapes are made once."""
    require(folder, "writing STEP")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shapes = part_shapes(assembly)
    steps = list(plan.steps)
    poses: dict[str, np.ndarray] = {}
    for st in steps:  # before its step, a part is where its path starts
        for nm in st.parts:
            poses.setdefault(nm, np.asarray(st.path[0], dtype=float))
    written = []
    width = max(3, len(str(len(steps))))
    for k in range(len(steps) + 1):
        if k:
            for nm in steps[k - 1].parts:
                poses[nm] = np.asarray(steps[k - 1].path[-1], dtype=float)
        f = folder / f"step_{k:0{width}d}.step"
        write_step(assembly, f, poses=dict(poses), shapes=shapes)
        written.append(f)
    return written


def part_shape(part: m.Part):
    """A B-rep solid of a part: exact for the CSG primitives OpenCASCADE makes directly (and their
    Booleans), else faceted from sp's tessellation."""
    if part.solid is not None:
        try:
            s = _csg_shape(part.solid)
            vol, _ = brep_volume(s)
            if vol > 0:
                return s
        except _Faceted:
            pass
    return _faceted(part)


class _Faceted(Exception):
    """A CSG node that has no exact B-rep here: the part is written faceted."""


def _pnt(x):
    from OCP.gp import gp_Pnt
    return gp_Pnt(float(x[0]), float(x[1]), float(x[2]))


def _dir(x):
    from OCP.gp import gp_Dir
    return gp_Dir(float(x[0]), float(x[1]), float(x[2]))


def _csg_shape(root):
    """The exact B-rep of a CSG tree (iterative over the Booleans)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
    done: dict[int, object] = {}
    stack = [(root, False)]
    while stack:
        n, ready = stack.pop()
        if id(n) in done:
            continue
        if isinstance(n, m.Boolean):
            if not ready:
                stack.append((n, True))
                stack.append((n.b, False))
                stack.append((n.a, False))
                continue
            a, b = done[id(n.a)], done[id(n.b)]
            op = {m.Union: BRepAlgoAPI_Fuse, m.Intersection: BRepAlgoAPI_Common,
                  m.Difference: BRepAlgoAPI_Cut}[type(n)](a, b)
            if not op.IsDone():
                raise _Faceted()
            done[id(n)] = op.Shape()
        else:
            done[id(n)] = _primitive(n)
    return done[id(root)]


def _primitive(n):
    from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder,
                                 BRepPrimAPI_MakePrism, BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus)
    from OCP.gp import gp_Ax2, gp_Vec
    if isinstance(n, m.LexSolid):
        face = _planar_face(n.curve, n.vector)
        return BRepPrimAPI_MakePrism(face, gp_Vec(*map(float, n.vector))).Shape()
    if isinstance(n, m.Block):
        ax = gp_Ax2(_pnt(n.corner), _dir(n.z_axis), _dir(n.x_axis))
        return BRepPrimAPI_MakeBox(ax, *map(float, n.size)).Shape()
    if isinstance(n, m.Cylinder):
        return BRepPrimAPI_MakeCylinder(gp_Ax2(_pnt(n.center), _dir(n.axis)), n.radius, n.height).Shape()
    if isinstance(n, m.ConeFrustum):
        return BRepPrimAPI_MakeCone(gp_Ax2(_pnt(n.center), _dir(n.axis)), n.radius, n.top_radius,
                                    n.height).Shape()
    if isinstance(n, m.Sphere):
        return BRepPrimAPI_MakeSphere(_pnt(n.center), n.radius).Shape()
    if isinstance(n, m.Torus):
        return BRepPrimAPI_MakeTorus(gp_Ax2(_pnt(n.center), _dir(n.axis)), n.major, n.minor).Shape()
    raise _Faceted()


def _planar_face(curve, vector):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon, BRepBuilderAPI_MakeWire
    from OCP.gp import gp_Ax2, gp_Circ
    if isinstance(curve, m.Polygon):
        poly = BRepBuilderAPI_MakePolygon()
        for ln in curve.lines:
            poly.Add(_pnt(ln.start))
        poly.Close()
        mf = BRepBuilderAPI_MakeFace(poly.Wire(), True)
    elif isinstance(curve, m.Circle):
        nrm = curve.normal if curve.normal is not None else vector
        circ = gp_Circ(gp_Ax2(_pnt(curve.center), _dir(nrm)), curve.radius)
        wire = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(circ).Edge()).Wire()
        mf = BRepBuilderAPI_MakeFace(wire, True)
    else:
        raise _Faceted()
    if not mf.IsDone():
        raise _Faceted()
    return mf.Face()


def _faceted(part: m.Part):
    """A solid of planar triangles from sp's mesh of the part."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeShapeOnMesh, BRepBuilderAPI_MakeSolid
    from OCP.Poly import Poly_Triangle, Poly_Triangulation
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopAbs import TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    from OCP.gp import gp_Pnt
    from ...mesh import part_mesh
    tm = part_mesh(part)
    v = np.asarray(tm.vertices, dtype=float)
    f = np.asarray(tm.faces, dtype=np.int64)
    tri = Poly_Triangulation(len(v), len(f), False)
    for i, p in enumerate(v, 1):
        tri.SetNode(i, gp_Pnt(*map(float, p)))
    for i, (a, b, c) in enumerate(f, 1):
        tri.SetTriangle(i, Poly_Triangle(int(a) + 1, int(b) + 1, int(c) + 1))
    mk = BRepBuilderAPI_MakeShapeOnMesh(tri)
    mk.Build()
    shell = mk.Shape()
    ex = TopExp_Explorer(shell, TopAbs_SHELL)
    if not ex.More():  # faces that share edges, not yet a shell: sew them
        from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
        size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) if len(v) else 1.0
        sew = BRepBuilderAPI_Sewing(1e-9 * size)
        sew.Add(shell)
        sew.Perform()
        shell = sew.SewedShape()
        ex = TopExp_Explorer(shell, TopAbs_SHELL)
    if not ex.More():
        raise SceneError("OpenCASCADE could not build a faceted solid of the part", entity=part.name)
    solid = BRepBuilderAPI_MakeSolid(TopoDS.Shell(ex.Current())).Solid()
    fix = ShapeFix_Solid(solid)
    fix.Perform()
    s = fix.Solid()
    vol, _ = brep_volume(s)
    return s.Reversed() if vol < 0 else s
