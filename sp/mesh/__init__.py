"""CSG trees to closed, manifold triangle meshes (manifold3d), and the tessellation policy (a facade
over the submodules below).

Tessellation policy (see DESIGN.md, "Contact"): a mesh never creates interference the true solids
do not have. Material (a primitive reached through an even number of difference right-hand sides)
is tessellated *inside* its true shape: circles and conics by inscribed polygons, revolutions with
their profile pulled in by the chord's sagitta. Cavities (the right-hand side of a difference) are
tessellated *outside* their true shape: circumscribed polygons, profiles pushed out. The chord
tolerance (the largest distance between a true curve and its chords) is
``min(chord_rel * radius, chord_abs)``, with ``chord_rel = 1e-3`` by default: 0.1 % of each circle's
radius, which keeps volumes within about 0.1 % of the exact value.

``erosion`` shrinks every material primitive and grows every cavity by that distance: the collision
world uses meshes eroded by half the contact tolerance, so that parts that touch are a tolerance
apart and never collide, while a real overlap deeper than the tolerance still does.

Scale: manifold3d's 2-D sections (Clipper2) work on a fixed grid of 1e-8 and within about 2e10, so
a section much smaller than 1 (or larger than 2^20) is built in a frame scaled by a power of two
and its solid scaled back: a model meshes the same at any scale.

- :mod:`.tessellation`: :class:`Tessellation` (chord counts) and its default;
- :mod:`.kernel`: manifold3d across its versions 3.x and 4.x;
- :mod:`.primitives`: one primitive to a solid (2-D sections, extrusions, revolutions, erosion);
- :mod:`.csg`: trees to solids, and the limits on trees;
- :mod:`.surfaces`: triangle meshes as solids (approximations of surfaces, erosion along normals);
- :mod:`.parts`: parts to solids and trimeshes (cached), volumes, an assembly's scene.

Layers: ``tessellation``, ``kernel`` <- ``primitives`` <- ``csg``; ``kernel`` <- ``surfaces``;
``csg``, ``surfaces`` <- ``parts``.
"""

from __future__ import annotations

from .csg import MAX_CSG_DEPTH, MAX_CSG_PRIMITIVES, check_tree, operands, solid_manifold, tree_depth
from .kernel import manifold_errors, manifold_of
from .parts import assembly_trimesh, mesh_volume, part_manifold, part_mesh
from .primitives import MAX_SECTION_POINTS, primitive_manifold
from .surfaces import approximate_solid, mesh_approximation, shrink_along_normals
from .tessellation import DEFAULT_TESSELLATION, Tessellation

__all__ = ["Tessellation", "solid_manifold", "part_mesh", "part_manifold", "manifold_of", "manifold_errors",
           "mesh_volume", "mesh_approximation", "approximate_solid", "assembly_trimesh",
           "DEFAULT_TESSELLATION", "MAX_CSG_DEPTH", "MAX_CSG_PRIMITIVES", "MAX_SECTION_POINTS", "tree_depth",
           "check_tree", "operands", "primitive_manifold", "shrink_along_normals"]
