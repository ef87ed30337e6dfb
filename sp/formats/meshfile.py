"""One mesh file as a closed, outward-wound mesh: read (trimesh), checked, repaired where it can be
(or kept as a surface, with a warning), scaled and posed without losing its shape to rounding. The
inputs that hold meshes, and what a repair does: :mod:`sp.formats.meshdir`."""

from __future__ import annotations

import logging
import math
import reprlib
from pathlib import Path

import numpy as np

from .. import geometry as g
from .. import model as m
from ..errors import SceneError, SpError

__all__ = ["load_mesh", "load_repaired", "place", "scene_parts", "repair", "repair_mesh", "brief",
           "MAX_MESH_TRIANGLES"]

log = logging.getLogger("sp")

#: The most triangles one mesh part may have. The collision world builds a bounding-volume tree of
#: each part and the search checks it thousands of times: 2 million triangles took 56 s and 4.8 GiB
#: to load, plan and check here, and 10 million ran FCL out of memory. Decimate the mesh (for example trimesh's
#: ``simplify_quadric_decimation``) or split the part.
MAX_MESH_TRIANGLES = 4_000_000

_MAX_COORDINATE = 1e50
"""The largest vertex coordinate (absolute value) a mesh may have, in the file and once placed:
trimesh's volume and moment integrals take up to the fifth power of the coordinates, which must
stay within float64."""

_PLACE_PRECISION = 1e-6
"""How far (relative to the mesh's size) a vertex may move through float64 rounding when the mesh
is scaled and posed; beyond it the mesh has lost its shape (a tiny part posed very far away)."""

_brief_repr = reprlib.Repr()
_brief_repr.maxlevel, _brief_repr.maxlist, _brief_repr.maxtuple, _brief_repr.maxdict = 3, 8, 8, 4
_brief_repr.maxstring, _brief_repr.maxother, _brief_repr.maxlong = 60, 60, 40


def brief(v) -> str:
    """``repr(v)`` cut short (depth, length), for error messages about manifest values."""
    return _brief_repr.repr(v)


def load_mesh(path, *, pose=None, scale: float = 1.0, placement: str | None = None) -> m.MeshData:
    """One mesh file as an outward-oriented :class:`~sp.model.MeshData`, placed by ``pose``
    ``(7,)`` after scaling by ``scale``; repaired where trimesh can. A mesh that stays open (or
    non-manifold, or self-intersecting) is kept as a surface (``closed`` False) with a warning;
    a file that cannot be read, or holds nothing usable, is a SceneError. The file's coordinates
    and the placed ones must be finite and at most :data:`_MAX_COORDINATE`, and placing must not
    lose the mesh's shape to rounding. ``placement`` (how the pose was found) is kept on the mesh."""
    path = Path(path)
    try:
        scale_ok = math.isfinite(float(scale)) and float(scale) > 0
    except (TypeError, ValueError, OverflowError):
        scale_ok = False
    if not scale_ok:
        raise SceneError(f"the scale must be a positive number, not {brief(scale)}", path=str(path))
    v, f, closed = load_repaired(path)
    how = " and ".join(([f"scale {scale!r}"] if scale != 1.0 else [])
                       + ([placement or "the pose"] if pose is not None else []))
    v = place(v, scale=scale, pose=pose, path=str(path), how=how)
    return m.MeshData(v, f, source=str(path), closed=closed, placement=placement)


def load_repaired(path: Path) -> tuple[np.ndarray, np.ndarray, bool]:
    """The repaired ``(vertices, faces, closed)`` of one mesh file, as the file gives them (not
    placed); ``closed`` is False for a mesh kept as a surface."""
    import trimesh
    try:
        loaded = trimesh.load(str(path), process=False, force="mesh")
    except Exception as e:  # trimesh raises many kinds for a bad file
        raise SceneError(f"cannot read the mesh: {type(e).__name__}: {e}", path=str(path)) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise SceneError("the file holds no triangles", path=str(path))
    return repair_mesh(np.asarray(loaded.vertices), np.asarray(loaded.faces), str(path))


def place(v: np.ndarray, *, scale: float = 1.0, pose=None, path: str, entity: str | None = None,
           how: str) -> np.ndarray:
    """``v`` scaled by ``scale``, then moved by ``pose`` ``(7,)``; a SceneError (naming ``path``,
    ``entity`` and ``how`` the mesh was placed) where the placed coordinates overflow, are too large
    or have lost the mesh's shape to rounding."""
    if scale == 1.0 and pose is None:
        return v
    out = v
    with np.errstate(over="ignore", invalid="ignore"):  # checked below
        if scale != 1.0:
            out = out * scale
        if pose is not None:
            out = g.transform_points(pose, out)

    def back(x):
        if pose is not None:
            p = np.asarray(pose, dtype=np.float64)
            x = (x - p[:3]) @ g.quat_matrix(p[3:7])
        return x / scale

    _check_placed(v, out, back, path, entity, how)
    return out


def _check_placed(v: np.ndarray, out: np.ndarray, back, path: str, entity: str | None, how: str) -> None:
    """``out``, the vertices ``v`` placed, must be finite, within :data:`_MAX_COORDINATE`, and
    ``back(out)`` (the placement undone) within :data:`_PLACE_PRECISION` of ``v``."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        _check_coordinates(out, path, entity=entity, what=f"placed by {how}, the mesh's coordinates")
        try:
            err = float(np.max(np.abs(back(out) - v)))
        except np.linalg.LinAlgError:
            raise SceneError(f"{how} is singular (it flattens the mesh)", path=path, entity=entity) from None
        size = float(np.max(np.ptp(v, axis=0)))
    if not err <= _PLACE_PRECISION * size:
        raise SceneError(f"placed by {how}, the mesh loses its shape to float64 rounding (its vertices "
                         f"move by up to {err:.3g} where it is {size:.3g} across); place it nearer the "
                         "origin or scale it less", path=path, entity=entity)


def _check_coordinates(v: np.ndarray, where: str, *, entity: str | None = None,
                       what: str | None = None) -> None:
    """Vertex coordinates must be finite and at most :data:`_MAX_COORDINATE` in absolute value;
    ``what`` names them in the message (default: the mesh file's coordinates)."""
    if not np.all(np.isfinite(v)):
        raise SceneError("the mesh has non-finite vertex coordinates" if what is None else
                         f"{what} are not finite (they overflow float64)", path=where, entity=entity)
    big = float(np.max(np.abs(v))) if v.size else 0.0
    if big > _MAX_COORDINATE:
        what = what or "the mesh's coordinates"
        raise SceneError(f"{what} are too large (up to {big:.3g}; at most "
                         f"{_MAX_COORDINATE:.0e} is accepted): rescale the mesh", path=where, entity=entity)


def scene_parts(path: Path) -> tuple[m.Part, ...]:
    import trimesh
    try:
        scene = trimesh.load(str(path), process=False, force="scene")
    except Exception as e:
        raise SceneError(f"cannot read the mesh: {type(e).__name__}: {e}", path=str(path)) from None
    parts = []
    names: set[str] = set()
    for node in scene.graph.nodes_geometry:
        T, gname = scene.graph[node]
        geom = scene.geometry[gname]
        if not hasattr(geom, "faces") or len(geom.faces) == 0:
            continue
        name = str(node)
        if name in names:
            raise SceneError(f"two nodes named '{name}'", path=str(path))
        names.add(name)
        v0, f, closed = repair_mesh(np.asarray(geom.vertices), np.asarray(geom.faces), f"{path}:{name}")
        T = np.asarray(T, dtype=np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            v = v0 @ T[:3, :3].T + T[:3, 3]
        _check_placed(v0, v, lambda x: np.linalg.solve(T[:3, :3], (x - T[:3, 3]).T).T, str(path), name,
                      "the node's transform")
        if np.linalg.det(T[:3, :3]) < 0:
            f = f[:, ::-1].copy()
        parts.append(m.Part(name, mesh=m.MeshData(v, f, source=f"{path}:{name}", closed=closed,
                                                  placement="the node's transform")))
    if not parts:
        raise SceneError("the scene holds no triangle mesh", path=str(path))
    return tuple(parts)


def repair(vertices: np.ndarray, faces: np.ndarray, where: str = "<mesh>") -> tuple[np.ndarray, np.ndarray]:
    """A closed, consistently outward-wound triangle mesh from ``vertices`` ``(n, 3)`` and ``faces``
    ``(m, 3)``: what trimesh can repair is repaired (and logged), what it cannot raises SceneError."""
    v, f, _closed = repair_mesh(vertices, faces, where, allow_open=False)
    return v, f


def repair_mesh(vertices: np.ndarray, faces: np.ndarray, where: str = "<mesh>", *,
                allow_open: bool = True) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(vertices, faces, closed)``: the mesh repaired as :func:`repair` does. With ``allow_open``,
    a mesh that stays open, non-manifold or non-orientable, or whose closed shells overlap, is kept
    as a surface (``closed`` False) with a warning that says what its volume is taken from
    (:func:`sp.mesh.approximate_solid`); a surface is wound consistently where it can be, and
    outward about its centroid. Without it such a mesh raises SceneError."""
    vertices, faces = _mesh_arrays(vertices, faces, where)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a flat mesh's volume
            return _repair(vertices, faces, where, allow_open)
    except SpError:
        raise
    except Exception as e:  # trimesh and manifold3d raise many kinds for a malformed mesh
        raise SceneError(f"the mesh cannot be processed ({type(e).__name__}: {e}); it is malformed",
                         path=where) from e


def _mesh_arrays(vertices, faces, where: str) -> tuple[np.ndarray, np.ndarray]:
    """``vertices`` as float64 ``(n, 3)``, finite and not too large, ``faces`` as int64 ``(m, 3)``
    vertex indices (integers, or floats that are whole numbers), in range; else a SceneError."""
    vertices, faces = np.asarray(vertices), np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise SceneError("not a triangle mesh", path=where)
    if vertices.dtype.kind not in "iuf":
        raise SceneError(f"the vertex coordinates are not numbers ({vertices.dtype})", path=where)
    vertices = vertices.astype(np.float64, copy=False)
    _check_coordinates(vertices, where)
    if faces.dtype.kind == "f":
        if not (np.all(np.isfinite(faces)) and np.all(faces == np.floor(faces))):
            raise SceneError("a face's vertex index is not a whole number", path=where)
    elif faces.dtype.kind not in "iu":
        raise SceneError(f"the faces' vertex indices are not integers ({faces.dtype})", path=where)
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise SceneError("a face refers to a vertex that does not exist", path=where)
    if len(faces) > MAX_MESH_TRIANGLES:
        raise SceneError(f"the mesh has {len(faces):,} triangles, more than sp's limit of "
                         f"{MAX_MESH_TRIANGLES:,} per part; decimate it (e.g. trimesh's "
                         "simplify_quadric_decimation) or split the part", path=where)
    return vertices, faces.astype(np.int64, copy=False)


def _repair(vertices: np.ndarray, faces: np.ndarray, where: str,
            allow_open: bool = False) -> tuple[np.ndarray, np.ndarray, bool]:
    import trimesh
    mesh = trimesh.Trimesh(vertices, faces, process=True, validate=False)  # merges duplicate vertices
    size = float(np.max(mesh.extents)) if len(mesh.vertices) else 0.0
    if not size > 0:
        raise SceneError("the mesh is degenerate (all its vertices coincide)", path=where)
    fixes = []
    n0 = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-12 * size))
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise SceneError(f"the mesh is degenerate (all its {n0} faces have zero area)", path=where)
    if len(mesh.faces) < n0:
        fixes.append(f"dropped {n0 - len(mesh.faces)} degenerate or duplicate faces")
    if not mesh.is_watertight:
        # slivers: tiny closed components (flat or inside-out tetrahedra, typically) glued onto the
        # body along shared edges, which makes those edges non-manifold
        comps = mesh.split(only_watertight=False)
        vols = np.array([abs(float(c.volume)) for c in comps])
        closed = np.array([c.is_watertight for c in comps], dtype=bool)
        small = closed & (vols < 1e-3 * float(vols.sum()))
        keep = [c for c, s in zip(comps, small) if not s]
        if 0 < len(keep) < len(comps):
            fixes.append(f"dropped {len(comps) - len(keep)} sliver components (under 0.1 % of the volume)")
            mesh = trimesh.util.concatenate(keep) if len(keep) > 1 else keep[0]
            mesh.merge_vertices()
    if not mesh.is_watertight:
        nf = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        if mesh.is_watertight:
            fixes.append("filled holes")
        elif len(mesh.faces) > nf:
            fixes.append(f"filled small holes ({len(mesh.faces) - nf} faces)")
    if not mesh.is_watertight:
        # edges shared by four faces (two sheets that touch along an edge): manifold3d's merge
        # keeps such an edge split where the faces were given with separate vertices
        tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)].reshape(-1, 3)
        got = _manifold_merge(tri, np.arange(len(tri)).reshape(-1, 3))
        if got is not None:
            fixes.append("closed by manifold3d's merge (edges where two sheets touch kept apart)")
            log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
            return _closed_or_shells(*got, where, allow_open)
        edges = mesh.edges_sorted
        open_edges = len(trimesh.grouping.group_rows(edges, require_count=1))
        _, counts = np.unique(edges, axis=0, return_counts=True)
        nonmanifold = int(np.sum(counts > 2))
        what = f"{open_edges} open edges, {nonmanifold} edges shared by more than two faces"
        if not allow_open:
            raise SceneError(f"the mesh is not closed and could not be repaired ({what}); close it in a "
                             "mesh editor (a part must be a solid)", path=where)
        return _surface(mesh, where, fixes, f"the mesh is not closed and could not be repaired ({what})")
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        fixes.append("made the windings consistent")
        if not mesh.is_winding_consistent:
            if not allow_open:
                raise SceneError("the mesh's faces cannot be oriented consistently (a non-orientable "
                                 "surface)", path=where)
            return _surface(mesh, where, fixes, "the mesh's faces cannot be oriented consistently "
                            "(a non-orientable surface)")
    if mesh.volume < 0:
        mesh.invert()
        fixes.append("turned the faces outward")
    if not mesh.volume > 1e-12 * size ** 3:
        if not allow_open:
            raise SceneError("the mesh encloses no volume (a flat or inside-out surface)", path=where)
        return _surface(mesh, where, fixes, "the mesh encloses no volume (a flat or two-sided surface)")
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    man = None
    if allow_open:
        from ..mesh import manifold_of
        man, why = manifold_of(v, f)
        if man is None:
            return _surface(mesh, where, fixes, f"the mesh is not a closed manifold ({why})")
    else:
        _check_manifold(v, f, where)
    if fixes:
        log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
    return _closed_or_shells(v, f, where, allow_open, man)


def _closed_or_shells(v: np.ndarray, f: np.ndarray, where: str, allow_open: bool, man=None):
    """``(v, f, closed)`` of a closed mesh: with ``allow_open``, ``closed`` is False (with a
    warning) where its shells overlap, so that its volume is that of their union, not their sum.
    ``man``: the mesh's manifold where the caller has built it."""
    if not allow_open or len(f) < 8:  # fewer faces than two tetrahedra: one shell
        return v, f, True
    from ..mesh import approximate_solid
    _man, how = approximate_solid(v, f, man)
    if how.startswith("the union"):
        log.warning("%s: the mesh is self-intersecting (its closed shells overlap); read as a surface: "
                    "collisions use its triangles, its volume comes from %s", where, how)
        return v, f, False
    return v, f, True


def _surface(mesh, where: str, fixes: list, why: str):
    """A mesh that is not a solid kept as a surface: windings made consistent where they can be and
    turned outward about the centroid, and a warning that says what its volume is taken from."""
    import trimesh
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    tri = v[f] - v.mean(axis=0)
    signed = float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()) / 6.0
    size = float(np.max(np.ptp(v, axis=0)))
    if mesh.is_winding_consistent and signed < -1e-9 * size ** 3:
        f = f[:, ::-1].copy()
        fixes.append("turned the faces outward")
    from ..mesh import approximate_solid
    _man, how = approximate_solid(v, f)
    log.warning("%s: %s; read as a surface: collisions use its triangles, its volume comes from %s "
                "(principal axes and envelope from its triangles)%s", where, why, how,
                f" (repairs: {'; '.join(fixes)})" if fixes else "")
    return v, f, False


def _manifold_merge(vertices: np.ndarray, faces: np.ndarray):
    """``(vertices, faces)`` of the closed manifold that manifold3d makes of the raw triangles, or
    None where it cannot."""
    import manifold3d as mf
    from ..mesh import manifold_errors
    mesh = mf.Mesh64(vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
                     tri_verts=np.ascontiguousarray(faces, dtype=np.uint64))
    mesh.merge()
    try:
        man = mf.Manifold(mesh)
        if man.status() != mf.Error.NoError or not man.volume() > 0:
            return None
    except manifold_errors(mf):  # manifold3d 4 raises where 3 returned an error status
        return None
    out = man.to_mesh64()
    return (np.array(out.vert_properties, dtype=np.float64)[:, :3],
            np.array(out.tri_verts, dtype=np.int64))


def _check_manifold(v: np.ndarray, f: np.ndarray, where: str) -> None:
    from ..mesh import manifold_of
    man, why = manifold_of(v, f)
    if man is None:
        raise SceneError(f"the mesh is not a closed manifold ({why}) and could not be repaired", path=where)

