"""Triangle meshes as solids: the stated approximation of a surface (shells united, holes capped,
convex hull), and vertices moved inward so that each face moves in by the erosion (a mitred
offset, the erosion of a mesh)."""

from __future__ import annotations

import numpy as np

from .. import model as m
from ..errors import SceneError
from .kernel import manifold3d_module, manifold_of

__all__ = ["CACHE_MAX", "MITRE_LIMIT", "SHELLS", "mesh_approximation", "approximate_solid",
           "shrink_along_normals"]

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


MITRE_LIMIT = 6.0
"""The farthest :func:`shrink_along_normals` moves a vertex, in erosions: the mitre of a knife edge
whose faces meet at about 19 degrees (a sharper edge or a spike is eroded by less than its mitre)."""


def shrink_along_normals(v, faces, d, *, mitre_limit: float = MITRE_LIMIT):
    """Vertices moved inward so that the plane of each face around a vertex moves in by ``d``: a
    *mitred* offset, the erosion of a mesh by ``d``.

    At a vertex the move ``x`` solves ``n . x = -d`` for the unit normal ``n`` of each face around
    it, in the least-squares sense with each face weighted by its angle at the vertex (a vertex
    normal weighted so does not depend on how a face is cut into triangles). On a smooth part of
    the surface that is ``d`` along the normal; at an edge whose faces' normals are ``phi`` apart
    it is ``d / cos(phi / 2)`` along the bisector, and at a box's corner ``d * sqrt(3)``: each face
    moves in by ``d``, as the exact erosion of a convex edge does. (Moving by ``d`` along the
    averaged normal leaves a box's edges eroded by ``d * cos(45 deg)``, a rim of overlap that a
    deep allowance, many tolerances, shows at once.) Directions in which the faces' normals do
    not constrain the move (a plane's tangents) get none, and so do those that would need more than
    ``mitre_limit * d`` (the bisector of a knife edge sharper than 19 degrees: such an edge moves
    only as its other faces ask, less than its mitre); a move is capped at ``mitre_limit * d``.
    At a reflex edge (in a cavity) the mitre also moves the faces in by ``d``; the exact erosion
    would round that corner.

    Sane on surfaces too: a vertex whose faces' normals cancel (a fold, a sheet seen from both
    sides, faces of zero area) has no inward direction and stays where it is, as does every vertex
    of a surface with non-finite normals; a boundary vertex of an open surface moves along the
    normal of the faces it has."""
    v = np.asarray(v, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if not d > 0 or len(faces) == 0:
        return v
    nv = len(v)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        tri = v[faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        fa = np.linalg.norm(fn, axis=1)
        good = np.isfinite(fa) & (fa > 0)
        un = np.where(good[:, None], fn / np.where(good, fa, 1.0)[:, None], 0.0)
        # the angle of each face at each of its corners
        ang = np.zeros((len(faces), 3))
        for k in range(3):
            a = tri[:, (k + 1) % 3] - tri[:, k]
            b = tri[:, (k + 2) % 3] - tri[:, k]
            ang[:, k] = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))
        ang = np.where(good[:, None] & np.isfinite(ang), ang, 0.0)
        # per vertex: M = sum w n n^T and r = sum w n (six entries of the symmetric M, three of r)
        pairs = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
        M = np.zeros((nv, 3, 3))
        r = np.zeros((nv, 3))
        wsum = np.zeros(nv)
        for k in range(3):
            idx, w = faces[:, k], ang[:, k]
            wsum += np.bincount(idx, weights=w, minlength=nv)
            for c in range(3):
                r[:, c] += np.bincount(idx, weights=w * un[:, c], minlength=nv)
            for a_, b_ in pairs:
                M[:, a_, b_] += np.bincount(idx, weights=w * un[:, a_] * un[:, b_], minlength=nv)
        for a_, b_ in pairs[3:]:
            M[:, b_, a_] = M[:, a_, b_]
        ok = np.isfinite(wsum) & (wsum > 0) & np.all(np.isfinite(r), axis=1) & \
            (np.linalg.norm(r, axis=1) > 1e-6 * wsum)
        step = np.zeros_like(v)
        if np.any(ok):
            lam, vec = np.linalg.eigh(M[ok])
            # the least-squares move (pseudo-inverse). Two faces whose normals are phi apart have
            # eigenvalues in the ratio tan^2(phi / 2) and a mitre of 1 / cos(phi / 2): directions
            # with a ratio below 1 / (limit^2 - 1) would need more than the limit and are left out
            keep = lam > (lam[:, -1:] / (mitre_limit ** 2 - 1.0))
            coef = np.einsum("nij,ni->nj", vec, r[ok]) / np.where(keep, lam, 1.0)
            x = np.einsum("nij,nj->ni", vec, np.where(keep, coef, 0.0))
            size = np.linalg.norm(x, axis=1)
            x *= np.minimum(1.0, mitre_limit / np.where(size > 0, size, 1.0))[:, None]
            step[ok] = x
    return v - d * step
