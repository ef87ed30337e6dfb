"""What the pictures of sp.viz are made of: the display meshes of an assembly's parts (coarser than
the collision world's, cached per assembly), poses along a step's path, and the small pieces of
picture geometry and colour that the plotly and the matplotlib pictures share (box corners and
edges, the approach arrow, label points, part colours, the track of a step)."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from .. import geometry as g
from .style import PART_COLORS, STATE_COLORS, Style

__all__ = ["VIEW_CHORD_REL", "PartMesh", "display_meshes", "dir_label", "along", "box_corners", "box_edges",
           "arrow", "front_point", "color_of", "track"]

# ------------------------------------------------------------------------------------ meshes

#: Coarser than the collision world's: a picture needs no 0.1 % chords.
VIEW_CHORD_REL = 0.02


@dataclass(frozen=True)
class PartMesh:
    """A part's display mesh."""

    vertices: np.ndarray
    """``(n, 3) float64`` at the assembled pose."""
    faces: np.ndarray
    """``(m, 3) int64``."""
    centre: np.ndarray
    """``(3,)``: the centre of the vertices' box."""
    radius: float
    """Largest distance of a vertex from ``centre``."""


_MESHES: dict[int, tuple[weakref.ref, dict[str, PartMesh]]] = {}


def display_meshes(assembly) -> dict[str, PartMesh]:
    """Display meshes of every part, cached per assembly object."""
    key = id(assembly)
    hit = _MESHES.get(key)
    if hit is not None and hit[0]() is assembly:
        return hit[1]
    from ..mesh import Tessellation, part_mesh
    tess = Tessellation(chord_rel=VIEW_CHORD_REL, min_segments=16, max_segments=256)
    out = {}
    for p in assembly.parts:
        m = part_mesh(p, tess=tess)
        v = np.asarray(m.vertices, dtype=np.float64)
        f = np.asarray(m.faces, dtype=np.int64)
        if len(v) == 0:
            c, r = np.zeros(3), 0.0
        else:
            c = 0.5 * (v.min(axis=0) + v.max(axis=0))
            r = float(np.max(np.linalg.norm(v - c, axis=1)))
        out[p.name] = PartMesh(v, f, c, r)
    for k in [k for k, (ref, _) in _MESHES.items() if ref() is None]:
        del _MESHES[k]
    _MESHES[key] = (weakref.ref(assembly), out)
    return out



# ------------------------------------------------------------------------------------ along a path


def dir_label(d) -> str:
    return "" if d is None else g.direction_label(d)


def _path_weights(path: np.ndarray, scale: float) -> np.ndarray:
    """Cumulative length along a path, translation plus rotation angle times ``scale``; ``(k,)``."""
    dt = np.linalg.norm(np.diff(path[:, :3], axis=0), axis=1)
    da = np.array([g.quat_angle(g.compose(g.inverse(path[i]), path[i + 1])[3:7])
                   for i in range(len(path) - 1)])
    w = dt + scale * da
    if not np.any(w > 0):
        w = np.ones(len(path) - 1)
    return np.concatenate([[0.0], np.cumsum(w)])


def along(path: np.ndarray, at: float, scale: float) -> tuple[np.ndarray, int, float]:
    """The pose a fraction ``at`` of the way along ``path``, with the segment index and the
    fraction within it."""
    cum = _path_weights(path, scale)
    target = min(max(at, 0.0), 1.0) * cum[-1]
    i = int(np.searchsorted(cum, target, side="right") - 1)
    i = min(max(i, 0), len(path) - 2)
    seg = cum[i + 1] - cum[i]
    u = 0.0 if seg <= 0 else (target - cum[i]) / seg
    u = min(max(u, 0.0), 1.0)
    return g.interpolate(path[i], path[i + 1], u), i, u



# ------------------------------------------------------------------------------------ picture geometry


def box_corners(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def box_edges(lo, hi) -> np.ndarray:
    """The 12 edges of a box, ``(12, 2, 3)``."""
    c = box_corners(lo, hi)
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[c[i], c[j]] for i, j in edges])


def arrow(box: g.Box, d) -> tuple[np.ndarray, np.ndarray]:
    """An approach arrow: from outside ``box`` on the side ``d``, pointing at it."""
    d = g.unit(d)
    c = box.center
    half = float(np.abs(d) @ (box.size / 2))
    length = 0.35 * float(np.max(box.size))
    tip = c + d * (half + 0.08 * float(np.max(box.size)))
    return tip + d * length, tip


def _centre(m: PartMesh, pose) -> np.ndarray:
    return g.transform_points(pose, m.centre[None, :])[0]


def front_point(m: PartMesh, pose, eye) -> np.ndarray:
    """The centre of a part's box moved toward the viewer to the box's face."""
    if not len(m.vertices):
        return _centre(m, pose)
    half = 0.5 * (m.vertices.max(axis=0) - m.vertices.min(axis=0))
    R = g.quat_matrix(pose[3:7])
    reach = float(np.abs(R.T @ eye) @ half)
    return _centre(m, pose) + 1.05 * reach * np.asarray(eye)


def color_of(style: Style, index: int, state: str) -> str:
    if style.color_by == "part":
        return PART_COLORS[index % len(PART_COLORS)]
    return STATE_COLORS[state]


def track(meshes, step) -> np.ndarray:
    """The track of a step's centre: ``(k, 3)`` over samples along the path."""
    m = meshes[step.parts[0]]
    scale = max(meshes[p].radius for p in step.parts)
    if len(step.path) == 2 and np.allclose(step.path[0, 3:], step.path[1, 3:]):
        ats = [0.0, 1.0]
    else:
        ats = np.linspace(0, 1, 8 * (len(step.path) - 1) + 1)
    return np.array([_centre(m, along(step.path, float(a), scale)[0]) for a in ats])
