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

from .kernel import (INSTALL_HINT, MM_OF_UNIT, STEP_UNIT_NAME, available, brep_volume, closed_solids,
                     isolated, require, silence, solids_of)
from .reading import iges_brep_parts, iges_surface_parts, read_step
from .tessellation import ANGULAR_DEFLECTION, DEFAULT_ACCURACY, mesh_part
from .writing import part_shape, part_shapes, write_plan_steps, write_step

__all__ = ["available", "require", "read_step", "write_step", "write_plan_steps", "part_shapes", "part_shape",
           "iges_brep_parts", "iges_surface_parts", "mesh_part", "isolated", "closed_solids", "silence",
           "solids_of", "brep_volume", "DEFAULT_ACCURACY", "ANGULAR_DEFLECTION", "INSTALL_HINT", "MM_OF_UNIT",
           "STEP_UNIT_NAME"]
