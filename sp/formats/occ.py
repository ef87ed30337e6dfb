"""The OpenCASCADE bridge: STEP in and out, B-rep IGES in, and tessellation with a stated accuracy.

OpenCASCADE comes from the optional extra ``sp[cad]`` (the ``cadquery-ocp`` wheel); without it every
entry point raises one :class:`~sp.errors.SceneError` that says what to install and why.

**Reading STEP** (:func:`read_step`) goes through XCAF (``STEPCAFControl_Reader``): the product
structure gives the parts, their names and placements. A product used by one instance keeps its
name as it is (``.sp`` quotes names that are not plain, as for IGES names); a product used by
several instances gives ``name_1``, ``name_2``, ... in the order of the product structure. Colours become a
``color(r, g, b)`` attribute (instance colour first, then the product's, then its shape's), every
sub-assembly a part lies in a ``group(name)`` attribute (the innermost sub-assembly below the
top-level assembly: the parts that a CAD engineer grouped, which a search may move as one). The
length unit is the file's (mm, cm, m, inch); a file in another unit is read in mm.

**Reading B-rep IGES** (:func:`iges_brep_parts`): sp's own IGES reader keeps the CSG entities it
translates; the parts it cannot translate because they are B-rep solids (186 with 514 shells,
faces, trimmed surfaces) are transferred one by one by OpenCASCADE's IGES reader
(``IGESCAFControl_Reader``, which is an ``IGESControl_Reader``) from their top-level entity, and
join the CSG parts in one assembly. A part whose solids are not closed (a writer that puts every
face in a solid of its own, as ``bug33327.igs`` does) is sewn (``BRepBuilderAPI_Sewing``) into
closed solids; one that does not close is refused with the number of free edges.

**Tessellation** (:func:`mesh_part`): ``BRepMesh_IncrementalMesh`` with a chordal deflection of
``mesh_accuracy`` (default :data:`DEFAULT_ACCURACY`) times the part's bounding-box diagonal and an
angular deflection of :data:`ANGULAR_DEFLECTION` radians. Chords of a convex surface lie inside the
solid; chords of a concave one (a hole) would cut into the empty space, so on every curved face
whose chords stand out of the true surface the nodes are moved into the material by 1.25 times
the largest such distance measured on the face (the surface is evaluated at the mid-point of every
triangle edge, and on faces other than cylinders and cones at every triangle's centre too): the
mesh then lies inside the true solid, and a shank in a hole of the same radius stays in contact,
never in interference (DESIGN.md, "Contact"); the price is that a hole's mesh is up to about 2.25
chordal deflections wider than the hole. Each part becomes a closed mesh, checked as every mesh
input is: a mesh that is not already closed, manifold, consistently wound outward and free of
zero-area faces goes through :func:`sp.formats.meshdir.repair`. The part keeps its B-rep volume
(``BRepGProp``, adaptive to 1e-7) as the attribute ``brep_volume(V, dV)``: ``dV`` is the stated
accuracy, per curved face its area times the largest measured distance between its mesh and the
true surface (the move into the material included; planar faces are meshed exactly), plus 1e-6 V.
``sp info`` shows ``brep_volume`` and flags (``brep_mismatch``) a part whose mesh volume is
farther than ``dV`` from ``V``.

**Writing STEP** (:func:`write_step`): one product per part, named by the part, placed by a
translation to the centre of its bounding box; CSG primitives become exact B-rep (extrusions of
polygons and circles, blocks, cylinders, cones, spheres, tori, and their Booleans); other parts
(meshes, revolutions, conics, wedges, ellipsoids) a faceted solid of sp's own tessellation. The
file's length unit is the assembly's (mm for a unitless one).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from .. import model as m
from ..errors import SceneError

__all__ = ["available", "require", "read_step", "write_step", "write_plan_steps", "part_shapes",
           "iges_brep_parts", "iges_surface_parts", "mesh_part", "isolated",
           "brep_volume", "DEFAULT_ACCURACY", "ANGULAR_DEFLECTION", "INSTALL_HINT"]

log = logging.getLogger("sp")

INSTALL_HINT = "pip install 'sp-planner[cad]'"
#: Default chordal deflection, relative to each part's bounding-box diagonal.
DEFAULT_ACCURACY = 1e-3
#: Angular deflection of the tessellation (radians): at least 18 chords on a full circle.
ANGULAR_DEFLECTION = 0.35
#: The sp unit name of a STEP length unit given in millimetres, and back.
_UNIT_OF_MM = {1.0: "mm", 10.0: "cm", 1000.0: "m", 25.4: "inch"}
_MM_OF_UNIT = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "inch": 25.4}
_STEP_UNIT_NAME = {"mm": "MM", "cm": "CM", "m": "M", "inch": "INCH"}

_quiet = False


def available() -> bool:
    """Whether OpenCASCADE (``cadquery-ocp``) can be imported."""
    try:
        import OCP  # noqa: F401
        from OCP.STEPCAFControl import STEPCAFControl_Reader  # noqa: F401
    except Exception:  # ImportError, or a broken wheel (missing shared library: OSError)
        return False
    return True


def require(path, what: str) -> None:
    """Raise the one-line :class:`SceneError` of a missing extra unless OpenCASCADE imports."""
    if not available():
        raise SceneError(f"{what} needs OpenCASCADE, which sp uses through the optional extra 'cad' "
                         f"(the cadquery-ocp wheel); install it with: {INSTALL_HINT}", path=str(path))
    _silence()


def _silence() -> None:
    """OpenCASCADE's translators print progress to stdout (which would break ``--json``): keep only
    failures, and those through sp's log."""
    global _quiet
    if _quiet:
        return
    _quiet = True
    try:
        from OCP.Message import Message, Message_Gravity
        seq = Message.DefaultMessenger_s().Printers()
        for i in range(1, seq.Size() + 1):
            seq.Value(i).SetTraceLevel(Message_Gravity.Message_Fail)
    except Exception:  # pragma: no cover - best effort: the output is cosmetic
        pass


def _name(label) -> str | None:
    from OCP.TDataStd import TDataStd_Name
    a = TDataStd_Name()
    if label.FindAttribute(TDataStd_Name.GetID_s(), a):
        s = a.Get().ToExtString()
        return s or None
    return None


def _trsf_matrix(trsf) -> np.ndarray:
    M = np.eye(4)
    for i in range(3):
        for j in range(4):
            M[i, j] = trsf.Value(i + 1, j + 1)
    return M


# ------------------------------------------------------------------------------------ geometry


def _bbox(shape):
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    b = Bnd_Box()
    BRepBndLib.Add_s(shape, b)
    if b.IsVoid():
        return None
    lo, hi = b.CornerMin(), b.CornerMax()
    return np.array([lo.X(), lo.Y(), lo.Z()]), np.array([hi.X(), hi.Y(), hi.Z()])


def brep_volume(shape) -> tuple[float, float]:
    """``(volume, surface area)`` of a shape by ``BRepGProp``."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    g = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, g, 1e-7, False)  # adaptive: the plain rule is off by 1 %
    a = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, a, 1e-7)
    return float(g.Mass()), float(a.Mass())


def _solids(shape) -> list:
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    out = []
    ex = TopExp_Explorer(shape, TopAbs_SOLID)
    while ex.More():
        out.append(ex.Current())
        ex.Next()
    return out


def _count(shape, kind) -> int:
    from OCP.TopExp import TopExp_Explorer
    n = 0
    ex = TopExp_Explorer(shape, kind)
    while ex.More():
        n += 1
        ex.Next()
    return n


def _free_edges(shape) -> int:
    """The number of free edges (edges of one face only) of a shape's shells; 0 for closed ones."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeAnalysis import ShapeAnalysis_Shell
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer
    ex = TopExp_Explorer(shape, TopAbs_SHELL)
    shells = []
    while ex.More():
        shells.append(ex.Current())
        ex.Next()
    if not shells:
        return -1
    if all(BRep_Tool.IsClosed_s(sh) for sh in shells):
        return 0
    sas = ShapeAnalysis_Shell()
    sas.LoadShells(shape)
    sas.CheckOrientedShells(shape, True)
    n = _count(sas.FreeEdges(), TopAbs_EDGE) if sas.HasFreeEdges() else 0
    return max(n, 1)


def closed_solids(shape, where: str, name: str):
    """The closed solids of ``shape`` as one shape: kept as they are when every solid is closed,
    else every face sewn into shells that are made solids. Returns ``(shape, note)``; ``note`` says
    what was done (None: nothing)."""
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    solids = _solids(shape)
    if solids and all(_free_edges(s) == 0 for s in solids):
        return _compound(solids) if len(solids) > 1 else solids[0], None
    nfaces = _count(shape, TopAbs_FACE)
    if nfaces == 0:
        raise SceneError("the B-rep holds no face", path=where, entity=name)
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    lo_hi = _bbox(shape)
    size = float(np.linalg.norm(lo_hi[1] - lo_hi[0])) if lo_hi else 1.0
    sew = BRepBuilderAPI_Sewing(1e-6 * size)
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        sew.Add(ex.Current())
        ex.Next()
    sew.Perform()
    sewn = sew.SewedShape()
    free = _free_edges(sewn)
    if free:
        raise SceneError(f"the B-rep is not closed: its {nfaces} faces, sewn, leave {free} free edges "
                         "(edges of one face only); sp plans closed solids", path=where, entity=name)
    out = []
    ex = TopExp_Explorer(sewn, TopAbs_SHELL)
    while ex.More():
        ms = BRepBuilderAPI_MakeSolid(TopoDS.Shell(ex.Current()))
        fix = ShapeFix_Solid(ms.Solid())
        fix.Perform()
        out.append(fix.Solid())
        ex.Next()
    note = (f"{len(solids)} open solid(s) of {nfaces} faces sewn into {len(out)} closed solid(s)"
            if solids else f"{nfaces} faces sewn into {len(out)} closed solid(s)")
    return (_compound(out) if len(out) > 1 else out[0]), note


def _compound(shapes):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound
    c = TopoDS_Compound()
    b = BRep_Builder()
    b.MakeCompound(c)
    for s in shapes:
        b.Add(c, s)
    return c


def _tessellate(shape, deflection: float):
    """``(vertices, faces, displacement, deviation)`` of the shape meshed at ``deflection``: nodes
    welded, triangles wound outward, per vertex the move into the material that puts the chords of
    concave faces inside the true solid, and the measured volume the mesh can differ by (per curved
    face its area times the largest distance of mesh from surface, the move included)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.GeomAbs import GeomAbs_Plane
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    BRepMesh_IncrementalMesh(shape, deflection, False, ANGULAR_DEFLECTION, False)
    verts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    moves: list[np.ndarray] = []
    deviation = 0.0
    base = 0
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        face = TopoDS.Face(ex.Current())
        ex.Next()
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None or tri.NbTriangles() == 0:
            continue
        n = tri.NbNodes()
        node, tri_at = tri.Node, tri.Triangle
        pts = np.array([(p.X(), p.Y(), p.Z()) for p in map(node, range(1, n + 1))], dtype=np.float64)
        if not loc.IsIdentity():
            T = _trsf_matrix(loc.Transformation())
            pts = pts @ T[:3, :3].T + T[:3, 3]
        t = np.array([tri_at(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=np.int64) - 1
        reversed_ = face.Orientation() == TopAbs_REVERSED
        if reversed_:
            t = t[:, ::-1]
        move = np.zeros((n, 3))
        surf = BRepAdaptor_Surface(face)
        if surf.GetType() != GeomAbs_Plane:
            from OCP.BRepGProp import BRepGProp
            from OCP.GProp import GProp_GProps
            gp = GProp_GProps()
            BRepGProp.SurfaceProperties_s(face, gp)
            if tri.HasUVNodes():
                move, dev = _concave_moves(surf, tri, pts, t, reversed_)
            else:  # pragma: no cover - BRepMesh keeps the UV nodes
                dev = 2.0 * deflection
            deviation += abs(float(gp.Mass())) * dev
        verts.append(pts)
        tris.append(t + base)
        moves.append(move)
        base += n
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3)), 0.0
    v = np.concatenate(verts)
    f = np.concatenate(tris)
    mv = np.concatenate(moves)
    # weld the copies of edge nodes that each face keeps (equal up to rounding)
    lo, hi = v.min(axis=0), v.max(axis=0)
    q = max(float(np.linalg.norm(hi - lo)), 1e-300) * 1e-9
    keys = np.round((v - lo) / q).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    nv = len(first)
    best = np.zeros((nv, 3))
    d2 = (mv * mv).sum(axis=1)
    order = np.argsort(d2, kind="stable")  # larger moves last: they win
    best[inverse[order]] = mv[order]
    return v[first], inverse[f], best, deviation


def _concave_moves(surf, tri, pts: np.ndarray, t: np.ndarray, reversed_: bool) -> np.ndarray:
    """Per node of one face, the move (into the material, along the surface normal) that brings
    every chord of the face inside the true surface (zero where the chords are inside already),
    and the largest distance of the moved mesh from the surface (measured before the move, plus
    the move)."""
    from OCP.gp import gp_Pnt, gp_Vec
    n = len(pts)
    uv = np.empty((n, 2))
    for i in range(1, n + 1):
        p = tri.UVNode(i)
        uv[i - 1] = (p.X(), p.Y())
    P, V1, V2 = gp_Pnt(), gp_Vec(), gp_Vec()

    def normals_at(UV: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Surface points, outward unit normals and a validity mask at ``UV`` ``(k, 2)`` (one
        OpenCASCADE call per point; the arithmetic vectorised)."""
        d1 = surf.D1

        def one(u, v):
            d1(u, v, P, V1, V2)
            return (P.X(), P.Y(), P.Z(), V1.X(), V1.Y(), V1.Z(), V2.X(), V2.Y(), V2.Z())
        raw = np.array([one(u, v) for u, v in UV.tolist()], dtype=np.float64).reshape(-1, 9)
        nv = np.cross(raw[:, 3:6], raw[:, 6:9])
        ln = np.linalg.norm(nv, axis=1)
        ok = ln > 0
        nv[ok] /= ln[ok, None]
        return raw[:, :3], (-nv if reversed_ else nv), ok

    # sample points: the mid-point of every edge and (but on cylinders and cones) the centre of
    # every triangle
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges = np.unique(edges, axis=0)
    S = (uv[edges[:, 0]] + uv[edges[:, 1]]) / 2
    Q = (pts[edges[:, 0]] + pts[edges[:, 1]]) / 2
    from OCP.GeomAbs import GeomAbs_Cone, GeomAbs_Cylinder
    if surf.GetType() not in (GeomAbs_Cylinder, GeomAbs_Cone):  # ruled: the edges deviate most
        S = np.concatenate([S, uv[t].mean(axis=1)])
        Q = np.concatenate([Q, pts[t].mean(axis=1)])
    sp_, sn, ok = normals_at(S)
    d = np.einsum("ij,ij->i", Q - sp_, sn)[ok]  # > 0: the mesh stands out of the solid here
    worst = max(float(d.max()), 0.0) if len(d) else 0.0
    inner = max(float(-d.min()), 0.0) if len(d) else 0.0
    if worst <= 0.0:
        return np.zeros((n, 3)), inner
    _, nn, ok = normals_at(uv)
    move = np.where(ok[:, None], -1.25 * worst * nn, 0.0)  # a margin for the normals' turn
    return move, inner + 2.25 * worst


def _closed_outward(v: np.ndarray, f: np.ndarray) -> bool:
    """Whether a mesh is already what :func:`sp.formats.meshdir.repair` makes: every directed edge
    once and its reverse once (closed, manifold, consistently wound), no face of zero area, and a
    positive volume (wound outward). Then the repair (trimesh, about 0.1 s a part) is skipped."""
    if len(f) < 4:
        return False
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(e.max()) + 1
    key = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    u, counts = np.unique(key, return_counts=True)
    if counts.max() != 1:
        return False
    if not np.all(np.isin(rev, u, assume_unique=False)):
        return False
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cr = np.cross(b - a, c - a)
    size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    if np.any(np.linalg.norm(cr, axis=1) <= 1e-12 * size * size):
        return False
    vol = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0
    return vol > 0


def _round(x: float) -> float:
    """``x`` to 9 significant digits (what a ``.sp`` file or a table needs of a volume)."""
    return float(f"{x:.9g}")


def mesh_part(name: str, shape, *, accuracy: float | None = None, attributes=(), where: str,
              source: str | None = None) -> m.Part:
    """A closed mesh :class:`~sp.model.Part` of a B-rep ``shape`` (see the module docstring), with
    its ``brep_volume(V, dV)`` attribute."""
    from .meshdir import repair
    acc = DEFAULT_ACCURACY if accuracy is None else float(accuracy)
    if not (acc > 0 and math.isfinite(acc)) or acc > 0.1:
        raise SceneError(f"mesh accuracy must be a number in (0, 0.1] (a chordal deflection relative "
                         f"to each part's size), not {accuracy!r}", path=where)
    box = _bbox(shape)
    if box is None:
        raise SceneError("the B-rep part is empty", path=where, entity=name)
    size = float(np.linalg.norm(box[1] - box[0]))
    deflection = acc * size
    vol, _ = brep_volume(shape)
    if vol < 0:
        shape = shape.Reversed()
        vol = -vol

    if not vol > 0:
        raise SceneError("the B-rep part encloses no volume", path=where, entity=name)
    v, f, move, deviation = _tessellate(shape, deflection)
    if len(f) == 0:
        raise SceneError("OpenCASCADE made no triangles of the part", path=where, entity=name)
    v = v + move
    if not _closed_outward(v, f):
        v, f = repair(v, f, f"{where}:{name}")
    bound = deviation + 1e-6 * vol
    attrs = tuple(attributes) + (m.Attribute("brep_volume", (_round(vol), _round(bound))),)
    return m.Part(name, mesh=m.MeshData(v, f, source=source or f"{where}:{name}"), attributes=attrs)


# ------------------------------------------------------------------------------------ STEP in


def _child(conn, fn, args, kwargs) -> None:  # pragma: no cover - runs in the forked child
    import os
    try:  # OpenCASCADE's parsers print to the C++ stdout, which is sp's output (--json): drop it
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)
    except OSError:
        pass
    try:
        out = ("ok", fn(*args, **kwargs))
    except SceneError as e:
        out = ("err", (e.message, e.path, e.line, e.column, e.entity))
    except Exception as e:
        out = ("exc", f"{type(e).__name__}: {e}")
    try:
        conn.send(out)
    finally:
        conn.close()


def isolated(fn, *args, where: str, **kwargs):
    """``fn(*args, **kwargs)`` in a forked child process: OpenCASCADE can crash (a segmentation
    fault on a damaged file) where Python cannot catch it; a crash becomes a :class:`SceneError`
    that names the file. ``SP_OCC_INPROCESS=1`` runs it in this process (for profiling)."""
    import multiprocessing as mp
    import os
    if os.environ.get("SP_OCC_INPROCESS") == "1":
        return fn(*args, **kwargs)
    ctx = mp.get_context("fork")
    r, w = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(w, fn, args, kwargs), daemon=True)
    proc.start()
    w.close()
    try:
        try:
            kind, val = r.recv()
        except EOFError:
            proc.join()
            raise SceneError(f"OpenCASCADE stopped while reading the file (the reader crashed: exit "
                             f"code {proc.exitcode}); the file is damaged or uses B-rep data "
                             "OpenCASCADE cannot read", path=where) from None
    finally:
        r.close()
    proc.join()
    if kind == "ok":
        return val
    if kind == "err":
        msg, path, line, column, entity = val
        raise SceneError(msg, path=path, line=line, column=column, entity=entity)
    raise SceneError(f"OpenCASCADE failed: {val}", path=where)


def read_step(path, *, mesh_accuracy: float | None = None) -> m.Assembly:
    """An :class:`~sp.model.Assembly` of mesh parts from a STEP file (see the module docstring);
    OpenCASCADE runs in a child process (:func:`isolated`)."""
    require(path, "reading STEP")
    return isolated(_read_step, path, mesh_accuracy=mesh_accuracy, where=str(path))


def _read_step(path, *, mesh_accuracy: float | None = None) -> m.Assembly:
    _silence()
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
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, _MM_OF_UNIT[units] / 1000.0)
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
        if not _solids(shape) and _count_faces(shape) == 0:
            skipped.append(nm)
            continue
        try:
            shape, note = closed_solids(shape, where, nm)
        except SceneError:
            if not _solids(shape):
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
    return _count(shape, TopAbs_FACE)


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
            here = groups + ((_name(lab) or "assembly"),)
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
        out.append({"name": _name(lab) or (_name(inst) if inst is not None else None),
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
    _silence()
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
    scale = 1.0 / _MM_OF_UNIT[units] if units in _MM_OF_UNIT else 1.0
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
        raw_solids += len(_solids(shape))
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
    _silence()
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESCAFControl import IGESCAFControl_Reader
    where = str(path)
    reader = IGESCAFControl_Reader()
    if reader.ReadFile(where) != IFSelect_RetDone:
        raise SceneError("OpenCASCADE cannot read the IGES file", path=where)
    reader.TransferRoots()
    shape = reader.OneShape()
    scale = 1.0 / _MM_OF_UNIT[units] if units in _MM_OF_UNIT else 1.0
    if scale != 1.0:
        from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
        from OCP.gp import gp_Pnt, gp_Trsf
        tr = gp_Trsf()
        tr.SetScale(gp_Pnt(0, 0, 0), scale)
        shape = BRepBuilderAPI_Transform(shape, tr, True).Shape()
    solid, note = closed_solids(shape, where, name)
    solids = _solids(solid)
    log.info("%s: %s", where, note or f"{len(solids)} solid(s)")
    names = [name] if len(solids) == 1 else [f"{name}_{k}" for k in range(1, len(solids) + 1)]
    return [mesh_part(nm, s, accuracy=mesh_accuracy, where=where) for nm, s in zip(names, solids)]


# ------------------------------------------------------------------------------------ STEP out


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
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, _MM_OF_UNIT[units] / 1000.0)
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
            from .. import geometry as g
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
    Interface_Static.SetCVal_s("write.step.unit", _STEP_UNIT_NAME[units])
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    w.SetNameMode(True)
    w.SetColorMode(True)
    w.ChangeWriter().Model().SetWriteLengthUnit(_MM_OF_UNIT[units])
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
        lo, hi = _bbox(shape)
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
    from ..mesh import part_mesh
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
