"""What ``sp info`` reports: per part the primitives, volume, envelope and principal axes; for the
assembly the bounding box and every pair of parts that overlaps by more than the tolerance.

The JSON keys (``parts``: ``name, volume, envelope{min,max}, principal_axes, primitives,
attributes``, and ``volume_from, surface, placement`` (:func:`_mesh_keys`); ``bounds``;
``overlaps``: ``[part_a, part_b, volume]``) are read by other tools: keep them.
"""

from __future__ import annotations

import numpy as np

from . import geometry as g
from . import model as m
from .mesh import mesh_volume, part_manifold

__all__ = ["scene_info"]


def scene_info(assembly: m.Assembly, tolerance: float | None = None) -> dict:
    """The ``sp info --json`` document of an assembly."""
    from .world import World
    parts = []
    for p in assembly.parts:
        env = g.part_envelope(p)
        vol = mesh_volume(p)
        parts.append({
            "name": p.name,
            "volume": vol,
            "envelope": env.to_json(),
            "principal_axes": [[float(x) + 0.0 for x in a] for a in g.principal_axes(p)],
            "primitives": len(m.primitives(p.solid)) if p.solid is not None else 0,
            "attributes": [str(a) for a in p.attributes],
            **_brep_keys(p, vol),
            **_mesh_keys(p),
        })
    world = World(assembly, tolerance=tolerance)
    overlaps = []
    for a, b in world.overlapping_pairs():
        vol = float((part_manifold(assembly.part(a)) ^ part_manifold(assembly.part(b))).volume())
        overlaps.append([a, b, vol])
    return {
        "parts": parts,
        "bounds": world.bounds.to_json(),
        "overlaps": overlaps,
        # pairs that overlap as assembled and the overlap each may keep (sp plan's allowances),
        # and the gross ones that sp plan refuses
        "allowances": [[a, b, float(d)] for (a, b), d in sorted(world.allowances.items())],
        "gross_overlaps": [[a, b, float(d) if np.isfinite(d) else None]  # None: deeper than the part
                           for (a, b), d in sorted(world.gross_overlaps.items())],
        "units": assembly.units,
        "tolerance": world.tolerance,
    }


def _mesh_keys(p: m.Part) -> dict:
    """``volume_from``: what the volume was computed from ("the CSG tree", "the closed mesh", or
    the approximation of a mesh that is a surface: see :func:`sp.mesh.mesh_approximation`);
    ``surface``: True for a mesh kept as a surface (open, non-manifold or self-intersecting), whose
    collisions use its triangles and whose principal axes and envelope come from its triangles;
    ``placement``: how the reader placed a mesh part (its data set's pose file, a manifest, as
    stored), None for a CSG part."""
    if p.mesh is None:
        return {"volume_from": "the CSG tree", "surface": False, "placement": None}
    from .mesh import mesh_approximation
    return {"volume_from": mesh_approximation(p.mesh)[1], "surface": not p.mesh.closed,
            "placement": p.mesh.placement}


def _brep_keys(p: m.Part, volume: float) -> dict:
    """``brep_volume`` (OpenCASCADE's volume of the part read from STEP or B-rep IGES, else None)
    and ``brep_mismatch`` (True when the mesh volume is farther from it than the stated accuracy,
    the attribute's second number; None without a B-rep)."""
    a = p.attribute("brep_volume")
    if a is None or not a.args or not isinstance(a.args[0], float):
        return {"brep_volume": None, "brep_mismatch": None}
    bound = a.args[1] if len(a.args) > 1 and isinstance(a.args[1], float) else 0.0
    return {"brep_volume": a.args[0], "brep_mismatch": bool(abs(volume - a.args[0]) > bound)}
