"""The robot in the pictures: where a step has a ``robot`` with joint values, the arm as lines
between its link frames and the tool as its mesh on the flange, by forward kinematics
(:class:`sp.robot.Robot`) of the joints interpolated along the path. This is the only place where
sp.viz imports torch (through :mod:`sp.robot`, when a robot is drawn)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import geometry as g
from .scene import box_corners
from .style import VizError

__all__ = ["RobotView", "robot_views"]


@dataclass(frozen=True)
class RobotView:
    """The robot at one moment: its links as segments and its tool as a mesh, world frame and model
    units."""

    links: np.ndarray
    """``(s, 2, 3)``: from each link frame's origin to the next one's, base to flange."""
    tool_vertices: np.ndarray | None = None
    """``(v, 3)``: the tool mesh on the flange, or None."""
    tool_faces: np.ndarray | None = None
    """``(f, 3) int``."""


def _box_mesh(size, T) -> tuple[np.ndarray, np.ndarray]:
    """A box of ``size`` (3,) centred on the frame ``T`` (4, 4): 8 vertices, 12 triangles."""
    c = (box_corners(-0.5 * np.asarray(size), 0.5 * np.asarray(size)))
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
                  [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return c @ T[:3, :3].T + T[:3, 3], f


def robot_views(assembly, plan, step, where: list[tuple[int, float]]) -> list[RobotView]:
    """The robot of a step (its ``robot`` record, ``plan-format.md``) at each (path segment,
    fraction): the arm by forward kinematics (:class:`sp.robot.Robot`) of the joint values
    interpolated along the path, the tool (and a gripper's fingers, at the record's ``opening``) where
    the grasp holds the moving part."""
    from ..errors import RobotError
    from ..model import UNIT_METRES
    rec = step.robot
    hint = "; draw without it (robot=False, --no-robot)"
    units = assembly.units or getattr(plan, "units", None)
    if units is None:
        raise VizError("the plan has a robot but the scene has no units (the robot is in metres): give "
                       "--units" + hint)
    try:
        from .. import robot as reach
        robot = reach.Robot.load(rec.get("urdf") or rec.get("name"))
        tool_name = rec.get("tool_file") or rec.get("tool")
        tool = reach.Tool.load(tool_name) if tool_name else None
    except RobotError as e:
        raise VizError(f"cannot draw the robot: {e}" + hint) from None
    joints = np.asarray(rec["joints"], dtype=np.float64)
    if joints.ndim != 2 or joints.shape[1] != robot.n or len(joints) != len(step.path):
        raise VizError(f"robot {robot.name!r}: the step's joints are {joints.shape}, for {len(step.path)} "
                       f"poses of a robot with {robot.n} joints" + hint)
    q = np.stack([(1 - u) * joints[i] + u * joints[i + 1] for i, u in where])
    T = robot.fk(q)                                         # (F, B, 4, 4), metres, base frame
    s = UNIT_METRES[units]
    T_base = g.pose_matrix(np.asarray(rec.get("base") or g.IDENTITY, dtype=np.float64))
    frames_idx = robot.chain_frames()
    tool_mesh = None
    if tool is not None and rec.get("grasp") is not None:
        # the tool's mesh and fingers in the TCP frame, model units
        T_tcp_flange = np.linalg.inv(tool.T_flange_tcp)
        pieces = [(tool.vertices @ T_tcp_flange[:3, :3].T + T_tcp_flange[:3, 3], np.asarray(tool.faces))]
        pieces += [_box_mesh(size, T) for size, T in tool.finger_boxes(float(rec.get("opening") or 0.0))]
        v, f, k = [], [], 0
        for pv, pf in pieces:
            v.append(pv / s)
            f.append(np.asarray(pf, dtype=np.int64) + k)
            k += len(pv)
        tool_mesh = (np.concatenate(v), np.concatenate(f), g.pose_matrix(rec["grasp"]))
    out = []
    for b, (i, u) in enumerate(where):
        pts = T[frames_idx, b, :3, 3] / s
        pts = pts @ T_base[:3, :3].T + T_base[:3, 3]
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        segs = segs[np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1) > 1e-12]
        tv = tf = None
        if tool_mesh is not None:
            v, tf, T_part_tcp = tool_mesh
            T_world_tcp = g.pose_matrix(g.interpolate(step.path[i], step.path[i + 1], u)) @ T_part_tcp
            tv = v @ T_world_tcp[:3, :3].T + T_world_tcp[:3, 3]
        out.append(RobotView(segs, tv, tf))
    return out
