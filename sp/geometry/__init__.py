"""Poses, curve frames, envelopes and principal axes (a facade over the submodules below).

No collision or planning here (this package imports neither fcl, ompl nor torch).

- :mod:`.poses`: quaternions, poses (``(7,)`` arrays ``[tx, ty, tz, qw, qx, qy, qz]``, a point ``p``
  goes to ``R(q) p + t``, see ``docs/plan-format.md``), composition, interpolation, frames;
- :mod:`.curves`: plane frames and normals of planar curves, sampling of circles and conics;
- :mod:`.boxes`: :class:`Box` and the envelopes of trees and parts;
- :mod:`.axes`: principal axes of parts;
- :mod:`.transform`: trees and curves moved by a similarity;
- :mod:`.polygons`: self-intersection of 2-D polygons.

Layers: ``poses`` <- ``curves`` <- ``boxes`` <- ``axes``; ``transform`` on ``poses`` and ``curves``;
``polygons`` on its own.
"""

from __future__ import annotations

from .axes import principal_axes
from .boxes import Box, envelope, part_envelope
from .curves import conic_points, curve_loop, curve_normal, plane_frame, revsolid_plane_normal
from .polygons import edges_conflict, polygon_self_intersection
from .poses import (
    IDENTITY, compose, direction_label, frame_xz, interpolate, inverse, matrix_pose, matrix_quat, pose, pose_matrix,
    quat_angle, quat_from_axis_angle, quat_from_euler_xyz, quat_matrix, quat_multiply, rotation_between,
    transform_points, unit,
)
from .transform import transformed

__all__ = [
    "IDENTITY", "pose", "pose_matrix", "matrix_pose", "compose", "inverse", "interpolate",
    "transform_points", "quat_from_euler_xyz", "quat_from_axis_angle", "quat_matrix", "matrix_quat",
    "quat_angle", "rotation_between", "plane_frame", "curve_normal", "Box", "envelope",
    "part_envelope", "principal_axes", "transformed", "conic_points", "curve_loop", "unit",
    "revsolid_plane_normal", "polygon_self_intersection", "edges_conflict", "frame_xz", "quat_multiply",
    "direction_label",
]
