"""Parts to solids and meshes: a part's manifold (cached), its trimesh, its volume, an assembly's
scene."""

from __future__ import annotations

import numpy as np

from .. import model as m
from ..errors import SceneError
from .csg import solid_manifold
from .kernel import manifold3d_module, manifold_errors, manifold_of
from .surfaces import CACHE_MAX, SHELLS, mesh_approximation, shrink_along_normals
from .tessellation import DEFAULT_TESSELLATION, Tessellation

__all__ = ["part_manifold", "part_mesh", "mesh_volume", "assembly_trimesh"]


_CACHE: dict[tuple, tuple[object, object]] = {}


def part_manifold(part: m.Part, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """The manifold3d solid of a part (cached per part, erosion and tessellation)."""
    mf = manifold3d_module()
    key = (id(part), float(erosion), tess)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is part:
        return hit[1]
    if part.solid is not None:
        try:
            man = solid_manifold(part.solid, erosion=erosion, tess=tess)
        except manifold_errors(mf) as ex:  # manifold3d's own checks, in a Boolean operation
            raise SceneError(f"cannot mesh the part: {ex}", entity=part.name) from None
        except SceneError as ex:
            if ex.entity is not None or ex.path is not None:
                raise
            raise SceneError(ex.message, entity=part.name) from None
    else:
        man = _mesh_manifold(part, erosion)
    if len(_CACHE) >= CACHE_MAX:
        _CACHE.clear()
    _CACHE[key] = (part, man)
    return man


def _mesh_manifold(part: m.Part, erosion: float):
    if not part.mesh.closed:
        # a surface (open, or with overlapping shells): the solid is its stated approximation
        man, _how = mesh_approximation(part.mesh)
        if erosion > 0 and not man.is_empty():
            out = man.to_mesh64()
            av = np.asarray(out.vert_properties, dtype=np.float64)[:, :3]
            af = np.asarray(out.tri_verts, dtype=np.int64)
            eroded, _why = manifold_of(shrink_along_normals(av, af, erosion), af)
            man = eroded if eroded is not None else man
        return man
    v = np.asarray(part.mesh.vertices, dtype=np.float64)
    if erosion > 0:
        v = shrink_along_normals(v, part.mesh.faces, erosion)
    man, why = manifold_of(v, part.mesh.faces)
    if man is None:
        raise SceneError(f"mesh of part '{part.name}' is not a closed manifold ({why})",
                         path=part.mesh.source)
    return man


def part_mesh(part: m.Part, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """A part as a ``trimesh.Trimesh`` (vertices in double precision): closed for a CSG tree or a
    closed mesh. A mesh that is a surface (``MeshData.closed`` False) is its own triangles: eroded
    inward (a mitred offset, :func:`shrink_along_normals`) where it is closed and oriented (shells
    that overlap), and not eroded where it is open, non-orientable or flat. An open surface has no
    inside to shrink towards: a sheet, or a box without its lid, has parts on both sides of its
    faces, and moving its faces along their normals would close the gap on one side. So a contact
    with an open surface keeps only the other part's erosion (half the tolerance) as its margin."""
    import trimesh
    if part.mesh is not None and not part.mesh.closed:
        f = np.asarray(part.mesh.faces, dtype=np.int64)
        _man, how = mesh_approximation(part.mesh)
        d = erosion if how.startswith(SHELLS) else 0.0
        v = shrink_along_normals(part.mesh.vertices, f, d)
        return trimesh.Trimesh(v, f, process=False)
    man = part_manifold(part, erosion=erosion, tess=tess)
    mesh = man.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(v, f, process=False)


def mesh_volume(part: m.Part, tess: Tessellation = DEFAULT_TESSELLATION) -> float:
    """The volume of a part's (nominal) mesh; for a mesh that is a surface, the volume of its
    approximation (:func:`mesh_approximation` says which)."""
    return float(part_manifold(part, tess=tess).volume())


def assembly_trimesh(assembly: m.Assembly, tess: Tessellation = DEFAULT_TESSELLATION):
    """A ``trimesh.Scene`` with one named geometry per part (for STL/OBJ/GLB export)."""
    import trimesh
    scene = trimesh.Scene()
    for p in assembly.parts:
        scene.add_geometry(part_mesh(p, tess=tess), node_name=p.name, geom_name=p.name)
    return scene
