"""Tessellation with a stated accuracy: a B-rep shape as a closed mesh part whose chords lie inside
the true solid, with its ``brep_volume(V, dV)`` attribute (the method: :mod:`sp.formats.occ`)."""

from __future__ import annotations

import math

import numpy as np

from ... import model as m
from ...errors import SceneError
from .kernel import bounding_box, brep_volume, trsf_matrix

__all__ = ["mesh_part", "DEFAULT_ACCURACY", "ANGULAR_DEFLECTION"]

#: Default chordal deflection, relative to each part's bounding-box diagonal.
DEFAULT_ACCURACY = 1e-3
#: The finest accuracy accepted: finer, a tessellation takes unbounded time and memory (a sphere
#: at 1e-5 already has about half a million triangles).
MIN_ACCURACY = 1e-5
#: Angular deflection of the tessellation (radians): at least 18 chords on a full circle.
ANGULAR_DEFLECTION = 0.35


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
            T = trsf_matrix(loc.Transformation())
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
    from ..meshfile import repair
    acc = DEFAULT_ACCURACY if accuracy is None else float(accuracy)
    if not (acc >= MIN_ACCURACY and math.isfinite(acc)) or acc > 0.1:
        raise SceneError(f"mesh accuracy must be a number in [{MIN_ACCURACY:g}, 0.1] (a chordal deflection "
                         f"relative to each part's size), not {accuracy!r}", path=where)
    box = bounding_box(shape)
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
