"""Robot and tool reach: the seed's step 4, with batched inverse kinematics (pytorch-kinematics).

For every candidate extraction the search asks :meth:`ReachChecker.feasible`: can the robot, with a
suitable tool, hold the part and follow its removal path from the assembled pose to outside the
boundary, without the tool or the arm (the sections that enter the boundary: the seed's one more
"part" for interference) running into a present part? :meth:`ReachChecker.attach` then fills the
step's ``robot`` field (docs/plan-format.md) and :func:`check_step_robot` is what ``sp check`` runs
on it.

The robot and its units are in :mod:`sp.robot.model`, the tools and grasps in :mod:`sp.robot.tool`,
the inverse kinematics in :mod:`sp.robot.ik` and the collision of the arm and the tool with the
world in :mod:`sp.robot.collide`; this module holds the per-step check built on them, and where
the robot's base stands.

The base (:func:`base_pose`)
    In front of the approach face, as the seed has it (the assembly turned so that the approach
    direction faces the robot): the base's x axis points at the assembly (against the step's
    approach direction), its z axis is up (model +z, or +y when approaching along z), its origin
    0.8 of the robot's horizontal reach in front of the centre of the boundary's approach face, at
    the face centre's height (:class:`BasePlacement`). Or a fixed pose given by the user
    (``--robot-base x,y,z[,qw,qx,qy,qz]`` in model units) for every step: a cell where the assembly
    cannot be turned, and the robot reaches only some faces.

Choice and smoothing
    A grasp is usable when every pose converges within the joint limits, the tool and the arm hit
    no present part along the path, and the result passes the same check that ``sp check`` runs. Of
    the usable ones the most preferred tool wins (the part's ``tool(...)``, then the socket on a
    fastener, the gripper, the suction cup), then the deepest grip, then the largest joint-limit
    margin (the smallest distance of any joint to its limit along the path). The joint values are
    continuous by construction (one branch, warm-started along the path); joints with more than a
    turn of range are moved by whole turns, the same along the path, to the largest margin. For a
    six-axis arm the IK solutions are isolated, so nothing else is left to smooth. Joint values are
    stored for the plan's path poses only (plan-format.md: one per pose); between them the robot
    follows the path (a straight-line move), which the check re-traces.

The check (:func:`verify_robot_step`)
    From forward kinematics alone: joint values of the robot's shape, within the limits; the TCP
    within 1 mm and 0.5 degree of the grasp on the moving part at every path pose; no jumps
    (following each segment from its first pose's joints in 5 mm steps, as a controller's
    straight-line move does, arrives at the next pose's joints within 1e-3 rad); no overlap of the
    tool or the arm with the present parts along the path.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import geometry as g
from ..errors import RobotError
from ..model import UNIT_METRES, Assembly
from .collide import ArmCollider, boundary_radius, lerp_joints, path_samples, sweep_hits
from .ik import IKSettings, densify, flange_targets, segment_counts, solve_ik, solve_path_ik
from .model import ROBOT_DIRS, Robot, model_to_m, pose_matrices, random_configurations
from .tool import (TOOL_DIRS, Grasp, PartGeometry, Tool, default_tools, direction_label, grasp_candidates,
                   part_geometry)

__all__ = [
    "BasePlacement", "base_pose", "parse_pose", "ReachChecker", "ReachResult", "ReachOptions",
    "reach_checker", "check_step_robot", "verify_robot_step", "POS_TOL", "ROT_TOL",
]

log = logging.getLogger("sp")

#: What a plan's joint values must meet: the tool frame is within this distance (metres) and angle
#: (radians) of the grasp on the moving part at every path pose.
POS_TOL = 1e-3
ROT_TOL = math.radians(0.5)


# ===================================================================================== base placement


@dataclass(frozen=True)
class BasePlacement:
    """Where the robot stands for an approach direction: in front of the approach face (the seed's
    robot "fixed in front", the assembly turned to face it)."""

    distance: float | None = None
    """Metres from the boundary's approach face to the base origin, along the approach direction;
    None: 0.8 of the robot's horizontal reach (the removal moves the tool toward the robot, and the
    tool itself is 0.15-0.2 m long)."""
    height: float = 0.0
    """Metres from the base up to the centre of the approach face (0: the base stands on the
    assembly's table, the face centre level with its mounting face)."""
    up: tuple[float, float, float] | None = None
    """The model-frame direction that is up for the robot; None: +z, or +y when approaching along z,
    then +x."""


def _up_for(a, hint=None) -> np.ndarray:
    cands = [hint] if hint is not None else []
    cands += [(0, 0, 1.0), (0, 1.0, 0), (1.0, 0, 0)]
    for u in cands:
        u = np.asarray(u, dtype=np.float64)
        if np.linalg.norm(u) > 0 and abs(float(np.dot(g.unit(u), a))) < 0.9:
            u = g.unit(u)
            return g.unit(u - np.dot(u, a) * a)
    raise AssertionError("unreachable: one of three axes is never parallel")  # pragma: no cover


def base_pose(boundary: g.Box, approach, robot: Robot, placement: BasePlacement, scale: float) -> np.ndarray:
    """The base pose ``(7,)`` in model units for the approach direction ``approach`` (unit, pointing
    from the assembly to the robot): the base's x axis points at the assembly (``-approach``), its z
    axis is up, and the centre of the boundary's approach face is ``placement.distance`` in front
    of the base and ``placement.height`` above it (metres)."""
    a = g.unit(approach)
    up = _up_for(a, placement.up)
    c = boundary.center
    half = 0.5 * boundary.size
    face = c + a * float(np.dot(np.abs(a), half))
    dist = 0.8 * robot.horizontal_reach if placement.distance is None else placement.distance
    origin = face + a * (dist / scale) - up * (placement.height / scale)
    R = np.eye(3)
    R[:, 0] = -a
    R[:, 2] = up
    R[:, 1] = np.cross(up, -a)
    return g.pose(origin, g.matrix_quat(R))


def parse_pose(text: str, what: str = "--robot-base") -> np.ndarray:
    """``'x,y,z'`` or ``'x,y,z,qw,qx,qy,qz'`` to a pose ``(7,)``."""
    try:
        vals = [float(x) for x in str(text).replace(" ", "").split(",")]
    except ValueError:
        vals = []
    if len(vals) not in (3, 7) or not all(math.isfinite(v) for v in vals):
        raise RobotError(f"{what} must be 'x,y,z' or 'x,y,z,qw,qx,qy,qz' (model units), not {text!r}")
    if len(vals) == 3:
        vals += [1.0, 0.0, 0.0, 0.0]
    try:
        return g.pose(vals[:3], vals[3:])
    except ValueError:
        raise RobotError(f"{what}: the quaternion is zero") from None


def _tcp_errors(T_actual: np.ndarray, T_expected: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (metres) and angle (radians) differences of two stacks of poses ``(B, 4, 4)``."""
    dp = np.linalg.norm(T_actual[:, :3, 3] - T_expected[:, :3, 3], axis=1)
    Rr = np.einsum("bji,bjk->bik", T_expected[:, :3, :3], T_actual[:, :3, :3])
    c = np.clip((np.trace(Rr, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    return dp, np.arccos(c)


# ====================================================================================== the checker


@dataclass(frozen=True, eq=False)
class ReachResult:
    """The answer of :meth:`ReachChecker.reach` for one extraction."""

    ok: bool
    reason: str
    """Why not (empty when ``ok``)."""
    base: np.ndarray
    """``(7,)`` the robot base pose, model frame and units."""
    grasp: Grasp | None = None
    joints: np.ndarray | None = None
    """``(k, n)`` joint values at the plan's path poses."""
    margin: float = -math.inf
    """Smallest distance of a joint to its limit along the path (radians)."""
    blockers: frozenset[str] = frozenset()
    """Parts that the tool or the arm hit in the grasps that the IK could do."""
    candidates: int = 0
    ik_targets: int = 0
    seconds: float = 0.0


class ReachChecker:
    """Robot reach for every candidate extraction (the ``robot`` of :func:`sp.search.plan`).

    Parameters
    ----------
    assembly:
        the scene (it must have units: the robot works in metres).
    robot:
        a :class:`Robot` (``Robot.load("ur5e")``).
    tools:
        the tools the cell has (default: every tool of ``scenes/tools``); ``tool``: use only this one.
    base:
        a fixed base pose ``(7,)`` in model frame and units for every step; None: the base stands in
        front of each step's approach face (``placement``).
    ik:
        IK settings (``seed`` makes the restarts reproducible).
    ik_step, ik_turn:
        the removal path is cut into IK poses at most ``ik_step`` metres (for any point of the
        boundary) and ``ik_turn`` radians apart: a straight removal has two plan poses, but the
        arm must follow the whole line. Joint values are stored for the plan's poses only.
    """

    def __init__(self, assembly: Assembly, robot: Robot, *, tools=None, tool: Tool | None = None,
                 base=None, placement: BasePlacement = BasePlacement(), ik: IKSettings = IKSettings(),
                 ik_step: float = 0.02, ik_turn: float = math.radians(10.0)):
        self.scale = _require_units(assembly)
        self.assembly = assembly
        self.robot = robot
        self.tools = tuple(tools) if tools is not None else (default_tools() if tool is None else (tool,))
        self.forced = tool
        self.base = None if base is None else np.asarray(base, dtype=np.float64)
        self.placement = placement
        self.ik = ik
        self.ik_step = ik_step
        self.ik_turn = ik_turn
        self.seeds = random_configurations(robot, ik.restarts, ik.seed)
        self.collider = ArmCollider(robot, self.scale)
        self._geoms: dict[tuple[str, ...], PartGeometry] = {}
        self._cache: dict[tuple, ReachResult] = {}
        self.stats = {"calls": 0, "cached": 0, "unreachable": 0, "grasps": 0, "ik_targets": 0,
                      "seconds": 0.0}

    @property
    def name(self) -> str:
        return self.robot.name

    # ------------------------------------------------------------------ the hooks of sp.search

    def feasible(self, part, path, direction, world) -> tuple[bool, str]:
        """Whether the robot can do this extraction; the reason when not."""
        r = self.reach(part, path, direction, world)
        return r.ok, r.reason

    def attach(self, step, world):
        """``step`` with its ``robot`` field filled (plan-format.md): joint values for every path pose."""
        r = self.reach(step.part, step.path, step.approach, world)
        return replace(step, robot=self.robot_json(r))

    # ------------------------------------------------------------------ the work

    def base_for(self, world, direction) -> np.ndarray:
        if self.base is not None:
            return self.base
        return base_pose(world.boundary, direction, self.robot, self.placement, self.scale)

    def reach(self, part, path, direction, world) -> ReachResult:
        """Grasp candidates, batched IK along the path, tool and arm collision; the usable grasp of the
        most preferred tool with the largest joint-limit margin (see the module docstring)."""
        names = (part,) if isinstance(part, str) else tuple(part)
        path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
        d = self._direction(path, direction)
        key = (names, path.tobytes(), tuple(np.round(d, 9)), world.present_mask.tobytes())
        self.stats["calls"] += 1
        hit = self._cache.get(key)
        if hit is not None:
            self.stats["cached"] += 1
            return hit
        t0 = time.perf_counter()
        r = self._reach(names, path, d, world)
        r = replace(r, seconds=time.perf_counter() - t0)
        self.stats["seconds"] = round(self.stats["seconds"] + r.seconds, 6)
        self.stats["grasps"] += r.candidates
        self.stats["ik_targets"] += r.ik_targets
        if not r.ok:
            self.stats["unreachable"] += 1
            log.info("reach: %s along %s: %s", "+".join(names), direction_label(d), r.reason)
        self._cache[key] = r
        return r

    @staticmethod
    def _direction(path: np.ndarray, direction) -> np.ndarray:
        if direction is not None and np.linalg.norm(direction) > 0:
            return g.unit(direction)
        for a, b in zip(path[:-1], path[1:]):
            v = b[:3] - a[:3]
            if np.linalg.norm(v) > 0:
                return g.unit(v)
        return np.array([0.0, 0.0, 1.0])

    def geometry(self, names: tuple[str, ...]) -> PartGeometry:
        """The (cached) :func:`part_geometry` of the parts ``names``."""
        gm = self._geoms.get(names)
        if gm is None:
            gm = self._geoms[names] = part_geometry(self.assembly, names)
        return gm

    def _reach(self, names, path, d, world) -> ReachResult:
        robot, s = self.robot, self.scale
        base = self.base_for(world, d)
        where = "+".join(names)
        grasps, notes = grasp_candidates(self.geometry(names), d, self.tools, s, forced=self.forced)
        if not grasps:
            return ReachResult(False, f"no grasp for {where}: " + "; ".join(notes), base)
        moving = tuple(world.index[n] for n in names)
        # the IK poses: the plan's path cut into pieces of at most ik_step (metres)
        counts = segment_counts(path, boundary_radius(world), self.ik_step / s, self.ik_turn)
        dense, plan_idx, _ = densify(path, counts)
        targets = flange_targets(base, grasps, dense, s)
        # out of reach of any configuration: no IK needed
        far = np.linalg.norm(targets[:, :, :3, 3], axis=2).max(axis=1) > 1.02 * robot.max_reach
        near = [gi for gi in range(len(grasps)) if not far[gi]]
        tools = ", ".join(sorted({gr.tool.name for gr in grasps}))
        if not near:
            return ReachResult(False, f"{where} is out of reach: every grasp ({len(grasps)}, {tools}) needs "
                               f"the flange farther than {robot.max_reach:.3g} m from the base", base,
                               candidates=len(grasps))
        pik = solve_path_ik(robot, targets[near], self.seeds, self.ik)
        rows = [int(i) for i in np.nonzero(pik.ok)[0]]
        rows.sort(key=lambda i: (grasps[near[pik.grasp[i]]].tier, grasps[near[pik.grasp[i]]].rank,
                                 -pik.margin[i], i))
        tool_hits: dict[int, frozenset[str]] = {}
        arm_blockers: set[str] = set()
        problems: list[str] = []
        for i in rows:
            gi = near[pik.grasp[i]]
            gr = grasps[gi]
            # the tool first: it is fixed by the grasp, whatever the arm does
            if gi not in tool_hits:
                tool_hits[gi] = self._sweep(world, base, gr, path, None, moving)[1]
            if tool_hits[gi]:
                continue
            q_dense = pik.joints[i]
            arm, _ = self._sweep(world, base, gr, dense, q_dense, moving)
            if arm:
                arm_blockers |= arm
                continue
            joints = q_dense[plan_idx]
            rec = self._record(base, gr, joints, float(pik.margin[i]))
            problems = verify_robot_step(robot, gr.tool, s, path, rec, world, moving)
            if problems:
                log.debug("reach: %s: a path failed its own check: %s", where, problems[0])
                continue
            return ReachResult(True, "", base, gr, joints, float(pik.margin[i]), frozenset(),
                               len(grasps), pik.targets)
        hit_tool = set().union(*tool_hits.values()) if tool_hits else set()
        blockers = hit_tool | arm_blockers
        n_path = len({int(pik.grasp[i]) for i in rows})
        parts = [f"{len(grasps)} grasps of {where} ({tools})"]
        if len(near) < len(grasps):
            parts.append(f"{len(grasps) - len(near)} out of reach")
        parts.append(f"IK reaches the first pose at {int(pik.first_ok.sum())} of {len(near)} and the "
                     f"whole path at {n_path}")
        if hit_tool:
            parts.append(f"the tool hits {', '.join(sorted(hit_tool))} at "
                         f"{sum(1 for h in tool_hits.values() if h)} of them")
        if arm_blockers:
            parts.append(f"the arm hits {', '.join(sorted(arm_blockers))}")
        if problems:
            parts.append(problems[0])
        return ReachResult(False, "unreachable: " + "; ".join(parts), base, blockers=frozenset(blockers),
                           candidates=len(grasps), ik_targets=pik.targets)

    def ik_problem(self, part, path, direction, world) -> tuple[np.ndarray, list[Grasp], np.ndarray]:
        """The IK targets of an extraction, before any collision check: the base pose, the grasp
        candidates and their flange targets ``(G, K, 4, 4)`` (base frame, metres) at the IK poses of
        the path."""
        names = (part,) if isinstance(part, str) else tuple(part)
        path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
        d = self._direction(path, direction)
        base = self.base_for(world, d)
        grasps, _ = grasp_candidates(self.geometry(names), d, self.tools, self.scale, forced=self.forced)
        dense, _, _ = densify(path, segment_counts(path, boundary_radius(world), self.ik_step / self.scale,
                                                      self.ik_turn))
        return base, grasps, flange_targets(base, grasps, dense, self.scale)

    def _sweep(self, world, base, grasp: Grasp, poses, q, moving):
        """Collide the tool (and the arm, at the joint values ``q`` ``(K, n)`` of ``poses`` ``(K, 7)``,
        interpolated linearly) along ``poses``, sampled at the world's resolution."""
        samples, where = path_samples(poses, world, self.scale)
        qs = None if q is None else lerp_joints(np.asarray(q, dtype=np.float64), where)
        return sweep_hits(self.collider, world, base, self.scale, grasp.tool, grasp.opening,
                           grasp.T_part_tcp, samples, qs, moving)

    def _record(self, base, grasp: Grasp, joints: np.ndarray, margin: float) -> dict:
        rec = {
            "name": self.robot.name,
            "base": [_num(x) for x in base],
            "tool": grasp.tool.name,
            "grasp": [_num(x) for x in g.matrix_pose(grasp.T_part_tcp)],
            "joints": [[_num(round(float(x), 12)) for x in q] for q in joints],
            "reachable": True,
            "joint_names": list(self.robot.joint_names),
            "margin": _num(round(margin, 6)),
            "grasp_label": grasp.label,
        }
        if grasp.opening:
            rec["opening"] = _num(round(grasp.opening, 9))
        if not any(Path(d).resolve() == self.robot.path.parent for d in ROBOT_DIRS if Path(d).is_dir()):
            rec["urdf"] = str(self.robot.path)
        if not any(Path(d).resolve() == grasp.tool.path.parent for d in TOOL_DIRS if Path(d).is_dir()):
            rec["tool_file"] = str(grasp.tool.path)
        return rec

    def robot_json(self, r: ReachResult) -> dict:
        """The plan's ``robot`` field for a result."""
        if r.ok:
            return self._record(r.base, r.grasp, r.joints, r.margin)
        return {"name": self.robot.name, "base": [_num(x) for x in r.base], "tool": None, "grasp": None,
                "joints": None, "reachable": False, "reason": r.reason}


def _num(x) -> float:
    return float(x) + 0.0


#: Following the path from one pose's joint values, the joints of the next pose must be reached
#: within this (radians); each 5 mm step of the tool may move a joint at most ``TRACK_STEP``.
TRACK_END = 1e-3
TRACK_STEP = 0.2


def _track(robot: Robot, q0: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, int]:
    """Follow the flange poses ``targets`` ``(m, 4, 4)`` (base frame, metres) from the joint values
    ``q0``, each step warm-started from the last (what a controller's straight-line move does): the
    joint values ``(m, n)`` and the first step that failed (``m`` when none)."""
    st = IKSettings(iterations=30, pos_tol=1e-7, rot_tol=1e-7)
    out = np.zeros((len(targets), robot.n))
    q = np.asarray(q0, dtype=np.float64)
    for k in range(len(targets)):
        r = solve_ik(robot, targets[k:k + 1], q[None], st)
        if not r.converged[0] or np.max(np.abs(r.q[0] - q)) > TRACK_STEP:
            out[k:] = r.q[0]
            return out, k
        q = r.q[0]
        out[k] = q
    return out, len(targets)


def verify_robot_step(robot: Robot, tool: Tool, scale: float, path, rec: dict, world, moving) -> list[str]:
    """Problems of a step's ``robot`` record (plan-format.md), from the robot's forward kinematics:

    - the joint values have the robot's shape and stay within its limits;
    - at every path pose the TCP is within ``POS_TOL`` and ``ROT_TOL`` of the grasp on the moving
      part;
    - no jumps: following each path segment from its first pose's joint values (small steps along
      the path, as a controller's straight-line move does) arrives at the next pose's joint values;
    - the tool (at the grasp) and the arm (at the followed joint values) overlap no present part
      anywhere along the path (``world``: the parts present during the move; ``moving``: the moving
      parts' indices, which the tool holds).
    """
    out: list[str] = []
    path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
    try:
        base = np.asarray(rec["base"], dtype=np.float64).reshape(7)
        grasp = np.asarray(rec["grasp"], dtype=np.float64).reshape(7)
        q = np.asarray(rec["joints"], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        return ["robot: 'base' and 'grasp' must be poses of 7 numbers and 'joints' a list of joint lists"]
    if q.ndim != 2 or q.shape[1] != robot.n:
        return [f"robot: {robot.name} has {robot.n} joints; 'joints' must be one list of {robot.n} per pose"]
    if len(q) != len(path):
        return [f"robot: {len(q)} joint lists for {len(path)} path poses"]
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(base)) and np.all(np.isfinite(grasp))):
        return ["robot: joint values and poses must be finite numbers"]
    if not (abs(np.linalg.norm(base[3:]) - 1) < 1e-6 and abs(np.linalg.norm(grasp[3:]) - 1) < 1e-6):
        return ["robot: a quaternion of 'base' or 'grasp' is not of unit length"]
    bad = np.nonzero(~robot.within_limits(q))[0]
    for k in bad[:3]:
        j = int(np.argmax(np.maximum(robot.lower - q[k], q[k] - robot.upper)))
        out.append(f"robot: pose {k + 1}: joint {robot.joint_names[j]} = {q[k, j]:.6g} is outside "
                   f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]")
    T_mb = model_to_m(g.pose_matrix(base), scale)
    T_bm = np.linalg.inv(T_mb)
    T_pt = g.pose_matrix(grasp)
    T_ft = tool.T_flange_tcp
    expected = model_to_m(pose_matrices(path) @ T_pt, scale)
    actual = T_mb @ robot.flange(q) @ T_ft
    dp, da = _tcp_errors(actual, expected)
    for k in np.nonzero((dp > POS_TOL) | (da > ROT_TOL))[0][:3]:
        out.append(f"robot: pose {k + 1}: the tool is {dp[k] * 1000:.3g} mm and {math.degrees(da[k]):.3g} deg "
                   f"from the grasp (at most {POS_TOL * 1000:g} mm, {math.degrees(ROT_TOL):g} deg)")
    if out:
        return out
    # between poses: follow the path from each pose's joints; it must arrive at the next pose's
    samples, where = path_samples(path, world, scale)
    flange_targets = T_bm @ model_to_m(pose_matrices(samples) @ T_pt, scale) @ np.linalg.inv(T_ft)
    q_s = np.zeros((len(samples), robot.n))
    q_s[0] = q[0]
    seg = where[:, 0].astype(int)
    for k in range(len(path) - 1):
        idx = np.nonzero((seg == k) & (where[:, 1] > 0))[0]
        got, failed = _track(robot, q[k], flange_targets[idx])
        q_s[idx] = got
        if failed < len(idx):
            out.append(f"robot: between poses {k + 1} and {k + 2} the arm cannot follow the path from the "
                       f"joints of pose {k + 1} (a singularity or a jump, {100 * failed / len(idx):.0f}% of "
                       "the way)")
        elif np.max(np.abs(got[-1] - q[k + 1])) > TRACK_END:
            j = int(np.argmax(np.abs(got[-1] - q[k + 1])))
            out.append(f"robot: the joints jump between poses {k + 1} and {k + 2}: following the path "
                       f"leads to {robot.joint_names[j]} = {got[-1][j]:.6g}, the plan has {q[k + 1][j]:.6g}")
    if out:
        return out
    opening = float(rec.get("opening") or 0.0)
    collider = _collider(robot, scale)
    arm, tl = sweep_hits(collider, world, base, scale, tool, opening, T_pt, samples, q_s, tuple(moving))
    if tl:
        out.append(f"robot: the tool {tool.name} overlaps {', '.join(sorted(tl))}")
    if arm:
        out.append(f"robot: the arm of {robot.name} overlaps {', '.join(sorted(arm))}")
    return out


@functools.lru_cache(maxsize=8)
def _collider(robot: Robot, scale: float) -> ArmCollider:
    return ArmCollider(robot, scale)


def _require_units(assembly: Assembly) -> float:
    if assembly.units is None:
        where = f"{assembly.source}: " if assembly.source else ""
        raise RobotError(f"{where}the scene has no units, and the robot works in metres: add a fact such "
                         "as `units(mm).` to the scene (or cm, m, inch), or give --units mm")
    return UNIT_METRES[assembly.units]


@dataclass(frozen=True)
class ReachOptions:
    """How to build the robot check of a plan (``sp plan --robot NAME_OR_URDF [--robot-base POSE]
    [--tool NAME]``); the CLI builds one from its arguments, the API takes it as it is."""

    robot: str
    """A built-in robot's name (``ur5e``) or a URDF file."""
    base: str | None = None
    """The robot's base pose in the model frame, ``'x,y,z'`` or ``'x,y,z,qw,qx,qy,qz'`` (model
    units); None: placed beside the assembly."""
    tool: str | None = None
    """A built-in tool's name or a tool file; None: the default gripper."""
    seed: int = 0
    """Seeds the IK restarts."""


def reach_checker(assembly: Assembly, options: ReachOptions) -> ReachChecker:
    """The :class:`ReachChecker` that ``options`` describe, for ``assembly`` (which needs units)."""
    _require_units(assembly)
    robot = Robot.load(options.robot)
    base = parse_pose(options.base) if options.base else None
    tool = Tool.load(options.tool) if options.tool else None
    return ReachChecker(assembly, robot, tool=tool, base=base, ik=IKSettings(seed=int(options.seed or 0)))


def check_step_robot(assembly: Assembly, plan, step, world) -> list[str]:
    """What ``sp check`` verifies for a step whose ``robot`` has joint values (see
    :func:`verify_robot_step`); ``world`` is the checker's world with the step's present parts."""
    rec = step.robot
    units = assembly.units or getattr(plan, "units", None)
    if units is None:
        return ["robot: joint values need the scene's units: add `units(mm).` (or cm, m, inch) to the "
                "scene, or give --units"]
    if assembly.units and getattr(plan, "units", None) and plan.units != assembly.units:
        return [f"robot: the plan was made in {plan.units} but the scene is in {assembly.units}"]
    try:
        robot = Robot.load(rec.get("urdf") or rec.get("name"))
        tool = Tool.load(rec.get("tool_file") or rec.get("tool"))
    except RobotError as e:
        return [f"robot: {e}"]
    moving = tuple(world.index[p] for p in step.parts)
    return verify_robot_step(robot, tool, UNIT_METRES[units], step.path, rec, world, moving)
