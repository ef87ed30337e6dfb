"""The view of a picture: the direction drawn upward, the direction toward the viewer, and the
extent that every frame's content must fit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import geometry as g
from .scene import arrow, box_corners, display_meshes
from .states import Frame
from .style import STATES, Style

__all__ = ["View", "make_view"]


@dataclass(frozen=True)
class View:
    """How a picture looks at the scene: ``up`` and ``eye`` (unit vectors), the extent ``lo``..``hi``
    that every frame fits in, and the plan's boundary."""

    up: np.ndarray
    eye: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    boundary: g.Box | None
    points: np.ndarray
    """``(n, 3)``: points whose pictures must fit (part box corners in every frame, arrows, boundary)."""
    states: tuple[str, ...]
    """The part states that occur in the frames."""


def _axis_like(v) -> np.ndarray:
    v = g.unit(v)
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < 1e-6:
        out = np.zeros(3)
        out[k] = math.copysign(1.0, v[k])
        return out
    return v


def make_view(assembly, plan, style: Style, all_frames: list[Frame]) -> View:
    meshes = display_meshes(assembly)
    if style.up is not None:
        up = g.unit(style.up)
    else:
        first = next((s.approach for s in plan.steps if s.approach is not None), None) if plan else None
        if first is None:
            from ..heuristics import approach_directions
            cands = approach_directions(assembly) if assembly.parts else []
            first = cands[0].direction if cands else np.array([0.0, 0.0, 1.0])
        up = _axis_like(first)
    if style.eye is not None:
        eye = g.unit(style.eye)
    else:
        # an oblique view from the up side; of the two axes most across `up`, the sides that the
        # plan's parts leave through
        across = sorted(range(3), key=lambda k: abs(up[k]))[:2]
        leave = np.zeros(3)
        if plan is not None:
            for s in plan.steps:
                d = s.path[-1, :3] - s.path[0, :3]
                if np.linalg.norm(d) > 0:
                    leave += g.unit(d) * (1 if s.action == "remove" else -1)
        eye = 0.9 * up
        for k in across:
            e = np.zeros(3)
            e[k] = -1.0 if leave[k] < -1e-9 else 1.0
            eye = eye + e - up * float(np.dot(e, up))
        eye = g.unit(eye)
    pts = []
    for fr in all_frames:
        for pv in fr.parts:
            if style.removed == "hide" and pv.state == "out":
                continue
            m = meshes[pv.name]
            if len(m.vertices):
                pts.append(g.transform_points(pv.pose, box_corners(m.vertices.min(0), m.vertices.max(0))))
        if fr.robot is not None and style.robot:
            pts.append(fr.robot.links.reshape(-1, 3))
            if fr.robot.tool_vertices is not None:
                pts.append(fr.robot.tool_vertices)
    boundary = plan.boundary if plan is not None else None
    if boundary is not None and style.boundary:
        pts.append(box_corners(boundary.lo, boundary.hi))
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if style.approach:
        box = boundary if boundary is not None else g.Box(lo, hi)
        arrows = [np.array(arrow(box, fr.approach)) for fr in all_frames if fr.approach is not None]
        if arrows:
            allp = np.concatenate([allp] + arrows)
            lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.04 * float(np.max(hi - lo) or 1.0)
    states = tuple(s for s in STATES if any(pv.state == s for fr in all_frames for pv in fr.parts))
    return View(up, eye, lo - pad, hi + pad, boundary, allp, states)
