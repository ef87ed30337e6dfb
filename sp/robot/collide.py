"""The arm and the tool against the world: :class:`ArmCollider` (the robot's link shapes and the
tools as FCL objects) and the sweep of a grasp along a path, through the public view of a
:class:`sp.world.World` only (``object_hits``, ``object_hits_part``, ``moving_box``,
``present_mask``, ``boundary``, ``tolerance``, ``resolution``, ``index``, ``names``).

Collision (:class:`ArmCollider`)
    The link shapes and the tool (its mesh, the fingers at the grasp's opening with 4 mm of
    clearance each side) as FCL objects in model units, collided with the world's eroded part
    meshes: the tool with the present parts but the moving ones (which it holds), the arm with all
    of them (the moving part at its path pose). Samples along the path at the world's resolution
    (at most 5 mm); shapes whose box misses the boundary are skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import geometry as g
from .ik import densify, segment_counts
from .model import Robot, model_to_m, pose_matrices, translation
from .tool import Tool

__all__ = ["ArmCollider", "sweep_hits", "path_samples", "boundary_radius", "lerp_joints"]


# ========================================================================================= collision


class ArmCollider:
    """The robot's link shapes and the tools as FCL objects in model units, collided with the present
    parts of a :class:`sp.world.World` (the tool and the arm inside the boundary: the seed's one more
    "part" for interference)."""

    def __init__(self, robot: Robot, scale: float):
        import fcl
        self._fcl = fcl
        self.robot = robot
        self.scale = scale
        self.link_objs = []
        self.link_half = np.zeros((len(robot.shapes), 3))
        self.T_link_shape = np.zeros((len(robot.shapes), 4, 4))
        for k, s in enumerate(robot.shapes):
            self.link_objs.append(fcl.CollisionObject(self._primitive(s.kind, s.size), fcl.Transform()))
            self.link_half[k] = s.half_extents / scale
            T = s.T_link_shape.copy()
            T[:3, 3] /= scale
            self.T_link_shape[k] = T
        self._tools: dict[tuple, list] = {}
        self._req = fcl.CollisionRequest()

    def _primitive(self, kind: str, size):
        fcl = self._fcl
        sz = [float(x) / self.scale for x in size]
        if kind == "cylinder":
            return fcl.Cylinder(sz[0], sz[1])
        if kind == "capsule":
            return fcl.Capsule(sz[0], sz[1])
        if kind == "box":
            return fcl.Box(*sz)
        return fcl.Sphere(sz[0])

    def tool_parts(self, tool: Tool, opening: float = 0.0) -> list["_Piece"]:
        """The tool's FCL objects, placed relative to the TCP frame (model units): its mesh and, for a
        gripper, the two fingers open to ``opening`` metres."""
        key = (id(tool), round(opening, 9))
        hit = self._tools.get(key)
        if hit is not None:
            return hit
        fcl = self._fcl
        s = self.scale
        T_tcp_flange = np.linalg.inv(tool.T_flange_tcp)
        v = (tool.vertices @ T_tcp_flange[:3, :3].T + T_tcp_flange[:3, 3]) / s
        geom = fcl.BVHModel()
        geom.beginModel(len(v), len(tool.faces))
        geom.addSubModel(v, tool.faces)
        geom.endModel()
        lo, hi = v.min(axis=0), v.max(axis=0)
        out = [_Piece(fcl.CollisionObject(geom, fcl.Transform()), np.eye(4), translation(0.5 * (lo + hi)),
                      0.5 * (hi - lo))]
        for size, T in tool.finger_boxes(opening):
            Tm = T.copy()
            Tm[:3, 3] /= s
            out.append(_Piece(fcl.CollisionObject(fcl.Box(*(size / s)), fcl.Transform()), Tm, Tm, 0.5 * size / s))
        self._tools[key] = out
        return out

    @staticmethod
    def _box(T: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ext = np.abs(T[:3, :3]) @ half
        return T[:3, 3] - ext, T[:3, 3] + ext

    def _collide(self, obj, T: np.ndarray, lo, hi, world, candidates) -> list[int]:
        fcl = self._fcl
        obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        return world.object_hits(obj, lo, hi, candidates)

    @staticmethod
    def _candidates(world, moving) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The indices of the present parts but the ``moving`` ones, and the boundary's box widened
        by the world's tolerance (shapes whose box misses it are not tested)."""
        mask = world.present_mask.copy()
        for i in moving:
            mask[i] = False
        cand = np.nonzero(mask)[0]
        bl, bh = world.boundary.lo - world.tolerance, world.boundary.hi + world.tolerance
        return cand, bl, bh

    def _tool_hits(self, world, T_model_tcp: np.ndarray, tool: Tool, opening: float, cand, bl, bh) -> set[int]:
        out: set[int] = set()
        for pc in self.tool_parts(tool, opening):
            lo, hi = self._box(T_model_tcp @ pc.T_box, pc.half)
            if np.any(hi < bl) or np.any(lo > bh):
                continue
            out.update(self._collide(pc.obj, T_model_tcp @ pc.T_local, lo, hi, world, cand))
        return out

    def tool_hits(self, world, T_model_tcp: np.ndarray, tool: Tool, opening: float,
                  moving: tuple[int, ...]) -> set[int]:
        """The parts that the tool alone overlaps (the tool part of :meth:`hits`): the present parts
        except the ``moving`` ones, which it holds."""
        cand, bl, bh = self._candidates(world, moving)
        return self._tool_hits(world, T_model_tcp, tool, opening, cand, bl, bh)

    def hits(self, world, T_model_frames: np.ndarray, T_model_tcp: np.ndarray, tool: Tool, opening: float,
             moving: tuple[int, ...], moving_pose) -> tuple[set[int], set[int]]:
        """The parts that the arm and the tool overlap, as ``(arm, tool)`` sets of part indices.

        ``T_model_frames`` ``(F, 4, 4)``: every chain frame in the model frame (model units);
        ``T_model_tcp`` ``(4, 4)``: the TCP. The tool is collided with the present parts except the
        ``moving`` ones (which it holds); the arm also with the moving parts, at ``moving_pose``.
        Only shapes whose box meets the boundary are tested (nothing else is there)."""
        fcl = self._fcl
        cand, bl, bh = self._candidates(world, moving)
        arm: set[int] = set()
        tl = self._tool_hits(world, T_model_tcp, tool, opening, cand, bl, bh)
        mv = []
        if moving:
            mp = np.asarray(moving_pose, dtype=np.float64)
            tf = fcl.Transform(g.unit(mp[3:7]), mp[:3])
            for i in moving:
                mlo, mhi = world.moving_box(world.names[i], mp)
                mv.append((i, mlo, mhi, tf))
        T_all = T_model_frames[self.robot.shape_frames] @ self.T_link_shape           # (S, 4, 4)
        ext = np.einsum("sij,sj->si", np.abs(T_all[:, :3, :3]), self.link_half)
        los, his = T_all[:, :3, 3] - ext, T_all[:, :3, 3] + ext
        inside = np.all(his >= bl, axis=1) & np.all(los <= bh, axis=1)
        for k in np.nonzero(inside)[0]:
            obj, T, lo, hi = self.link_objs[k], T_all[k], los[k], his[k]
            arm.update(self._collide(obj, T, lo, hi, world, cand))
            for i, mlo, mhi, tf in mv:
                if np.any(hi < mlo) or np.any(lo > mhi):
                    continue
                obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
                if world.object_hits_part(obj, world.names[i], mp):
                    arm.add(int(i))
        return arm, tl


@dataclass(frozen=True, eq=False)
class _Piece:
    obj: object
    T_local: np.ndarray
    """Where the FCL object sits in the TCP frame."""
    T_box: np.ndarray
    """The centre of its box in the TCP frame (for the prefilter), with ``half`` extents."""
    half: np.ndarray


# ====================================================================================== path sweeps


def path_samples(poses: np.ndarray, world, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """``poses`` ``(K, 7)`` cut at the collision resolution (the world's, at most 5 mm): the samples
    ``(S, 7)`` and each one's segment and fraction ``(S, 2)``."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
    res = min(world.resolution, 0.005 / scale)
    radius = boundary_radius(world)
    counts = segment_counts(poses, radius, res, math.radians(2.0)) if len(poses) > 1 else []
    samples, _, where = densify(poses, counts)
    return samples, where


def boundary_radius(world) -> float:
    """The farthest a point of the boundary is from the model origin (rotations turn about it)."""
    return float(np.max(np.linalg.norm(np.stack([world.boundary.lo, world.boundary.hi]), axis=1)))


def lerp_joints(q: np.ndarray, where: np.ndarray) -> np.ndarray:
    """Joint values at samples ``where`` ``(S, 2)`` (segment, fraction), linear between ``q`` ``(K, n)``."""
    seg = where[:, 0].astype(int)
    frac = where[:, 1:2]
    nxt = np.minimum(seg + 1, len(q) - 1)
    return (1 - frac) * q[seg] + frac * q[nxt]


def sweep_hits(collider: ArmCollider, world, base, scale: float, tool: Tool, opening: float,
               T_part_tcp: np.ndarray, samples: np.ndarray, q, moving) -> tuple[frozenset[str], frozenset[str]]:
    """The parts that the arm and the tool hit with the moving part at ``samples`` ``(S, 7)`` (model
    units): the tool at the grasp, the arm (when ``q`` ``(S, n)`` is given) at those joint values."""
    Tp = pose_matrices(samples)
    T_tcp = Tp @ T_part_tcp
    frames = None
    if q is not None:
        A = collider.robot.fk(q)                                         # (F, S, 4, 4) base, m
        T_mb = model_to_m(g.pose_matrix(base), scale)
        frames = np.einsum("ij,fsjk->sfik", T_mb, A)
        frames[..., :3, 3] /= scale
    arm: set[int] = set()
    tl: set[int] = set()
    for k in range(len(samples)):
        if frames is None:
            tl |= collider.tool_hits(world, T_tcp[k], tool, opening, moving)
        else:
            a, t = collider.hits(world, frames[k], T_tcp[k], tool, opening, moving, samples[k])
            arm |= a
            tl |= t
    names = world.names
    return frozenset(names[i] for i in arm), frozenset(names[i] for i in tl)

