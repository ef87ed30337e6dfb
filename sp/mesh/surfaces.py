"""Triangle meshes as solids: the stated approximation of a surface (shells united, holes capped,
convex hull), and vertices moved inward along their normals (erosion of a mesh)."""

from __future__ import annotations

import numpy as np

from .. import model as m
from ..errors import SceneError
from .kernel import manifold3d_module, manifold_of

__all__ = ["CACHE_MAX", "SHELLS", "mesh_approximation", "approximate_solid", "shrink_along_normals"]

CACHE_MAX = 4096
"""The most entries of each of sp.mesh's caches (of parts' solids, of meshes' approximations)."""

_APPROX: dict[int, tuple] = {}
SHELLS = "the union of its"

"""How :func:`approximate_solid` begins its ``how`` where the solid is the union of the shells."""


def mesh_approximation(mesh: m.MeshData):
    """``(manifold, how)``: the solid that stands for a mesh part's volume, and what it is.

    A closed mesh is its own solid (``how`` = "the closed mesh"). A surface that the readers
    accepted (``mesh.closed`` False) is approximated by the first of: the union of its shells,
    where it is closed but its shells overlap; a copy with each hole capped by a fan of triangles,
    where its open edges form simple loops; its convex hull. A flat surface has an empty solid
    (volume 0). Cached per mesh."""
    hit = _APPROX.get(id(mesh))
    if hit is not None and hit[0] is mesh:
        return hit[1], hit[2]
    if mesh.closed:
        man, why = manifold_of(mesh.vertices, mesh.faces)
        if man is None:
            raise SceneError(f"the mesh is not a closed manifold ({why})", path=mesh.source)
        how = "the closed mesh"
    else:
        man, how = approximate_solid(mesh.vertices, mesh.faces)
    if len(_APPROX) >= CACHE_MAX:
        _APPROX.clear()
    _APPROX[id(mesh)] = (mesh, man, how)
    return man, how


def approximate_solid(vertices, faces, man=None):
    """``(manifold, how)`` for a triangle surface that is not a single closed shell (see
    :func:`mesh_approximation`). ``man``: the surface's manifold where the caller has built it."""
    mf = manifold3d_module()
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    size = float(np.max(np.ptp(v, axis=0))) if len(v) else 0.0
    floor = 1e-9 * size ** 3
    if man is None:
        man, _why = manifold_of(v, f)
    if man is not None:
        comps = man.decompose()
        vols = [float(c.volume()) for c in comps]
        if len(comps) > 1 and min(vols) > 0:
            union = mf.Manifold.batch_boolean(comps, mf.OpType.Add)
            if float(union.volume()) < sum(vols) - 1e-6 * sum(vols):
                return union, f"{SHELLS} {len(comps)} overlapping shells"
        if float(man.volume()) > floor:
            return man, "the closed mesh"
    capped = _cap_holes(v, f)
    if capped is not None:
        cman, _why = manifold_of(*capped[:2])
        if cman is not None and float(cman.volume()) > floor:
            n = capped[2]
            return cman, f"a copy with its {n} hole{'s' if n != 1 else ''} capped"
    hull = mf.Manifold.hull_points(np.ascontiguousarray(v)) if len(v) >= 4 else mf.Manifold()
    if float(hull.volume()) > floor:
        return hull, "its convex hull"
    return mf.Manifold(), "nothing (a flat surface: volume 0)"


def _cap_holes(v: np.ndarray, f: np.ndarray):
    """``(vertices, faces, holes)``: the surface with each loop of open edges closed by a fan about
    the loop's centroid, wound against the loop's faces; None where the open edges are not simple
    loops (an edge of more than two faces, a vertex on two loops) or there are none."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, inv, cnt = np.unique(np.sort(e, axis=1), axis=0, return_inverse=True, return_counts=True)
    if len(cnt) == 0 or np.any(cnt > 2):
        return None
    open_ = e[cnt[inv.reshape(-1)] == 1]
    if len(open_) == 0:
        return None
    nxt: dict[int, int] = {}
    for a, b in open_.tolist():
        if b in nxt:
            return None
        nxt[b] = a  # the cap runs along each open edge the other way
    seen: set[int] = set()
    verts, tris = [v], [f]
    n = len(v)
    holes = 0
    for s in nxt:
        if s in seen:
            continue
        loop = [s]
        seen.add(s)
        x = nxt[s]
        while x != s:
            if x in seen or x not in nxt:
                return None
            loop.append(x)
            seen.add(x)
            x = nxt[x]
        if len(loop) < 3:
            return None
        verts.append(v[loop].mean(axis=0)[None])
        tris.append(np.array([[n, loop[i], loop[(i + 1) % len(loop)]] for i in range(len(loop))],
                             dtype=np.int64))
        n += 1
        holes += 1
    return np.vstack(verts), np.vstack(tris), holes


def shrink_along_normals(v, faces, d):
    """Vertices moved inward by ``d`` along their (area-weighted) normals.

    Sane on surfaces too: a vertex whose faces' normals cancel (a fold, a sheet seen from both
    sides, faces of zero area) has no inward direction and stays where it is, as does every vertex
    of a surface with non-finite normals; a boundary vertex of an open surface moves along the
    normal of the faces it has."""
    v = np.asarray(v, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if not d > 0 or len(faces) == 0:
        return v
    with np.errstate(over="ignore", invalid="ignore"):
        tri = v[faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        fa = np.linalg.norm(fn, axis=1)
        vn = np.zeros_like(v)
        va = np.zeros(len(v))
        for k in range(3):
            np.add.at(vn, faces[:, k], fn)
            np.add.at(va, faces[:, k], fa)
        ln = np.linalg.norm(vn, axis=1)
        ok = np.isfinite(ln) & (ln > 1e-6 * va) & (ln > 0)
    step = np.zeros_like(v)
    step[ok] = vn[ok] / ln[ok, None]
    return v - d * step
