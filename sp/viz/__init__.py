"""Pictures and animations of an assembly and its plan: an interactive HTML page (plotly), a PNG
still (matplotlib, headless) and an animated GIF.

::

    import sp, sp.viz as viz
    asm = sp.load("scenes/blocks_model.sp")
    plan = sp.plan(asm)
    viz.figure(asm, plan)                        # plotly figure: play/pause and a slider
    viz.still(asm, plan, step=3, labels=True)    # matplotlib figure of step 3, half way out
    viz.animation(asm, plan)                     # an animated GIF (shows itself in a notebook)
    viz.save(asm, plan, "plan.html")             # .html, .png or .gif by suffix

The command line: ``sp show SCENE [--plan PLAN] -o OUT.html|.png|.gif`` (``-o`` may repeat).

**States.** Every part is in one of four states at each moment of a plan, and is coloured by it:
``present`` (in the assembly, fixed), ``moving`` (the part of the current step), ``out`` (removed, or
not yet inserted: drawn faintly where it waits, or hidden with ``removed="hide"``) and
``unresolved`` (present, and listed in the plan's ``unresolved``). With ``color_by="part"`` each part
keeps a colour of its own and only the faintness of ``out`` parts tells the state.

**Steps.** ``step=0`` is the assembly before the first step, ``step=k`` (1-based, as numbered in
``sp plan``'s table) is step ``k`` a fraction ``at`` of the way along its path, and
``step=len(plan.steps) + 1`` is the end (every step done).

**Options.** The drawing options are the fields of :class:`Style`, given as keywords
(``labels=True``) or as ``style=Style(...)``; an unknown one is an error.

**Robot.** Where a step has a ``robot`` with joint values (``plan-format.md``: ``name, base, tool,
grasp, joints``, one joint vector per path pose), the arm is drawn as lines between its link frames
and the tool as its mesh on the flange, by forward kinematics (:class:`sp.robot.Robot`) of the
joints interpolated along the path; the robot and tool are found as ``sp check`` finds them
(``urdf``/``name``, ``tool_file``/``tool``). The robot works in metres, the base pose is in model
units. This is the only place where sp.viz imports torch.

Nothing here plans: the pictures are made from an :class:`sp.Assembly` and an :class:`sp.Plan`.
plotly, matplotlib and pillow are imported where they are used.
"""

from __future__ import annotations

import base64
import io
import logging
import math
import weakref
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import geometry as g
from ..errors import SpError

__all__ = ["Style", "PartView", "Frame", "RobotView", "Gif", "VizError", "STATE_COLORS", "PART_COLORS", "frame_at",
           "frames", "figure", "save_html", "still", "save_png", "animation", "save", "add_arguments",
           "run"]

log = logging.getLogger("sp")

#: Colours of the part states.
STATE_COLORS = {"present": "#4c78a8", "moving": "#f58518", "out": "#b9b2ab", "unresolved": "#e45756"}
#: Colours of the parts with ``color_by="part"`` (Tableau 10), in ``assembly.names`` order, cycled.
PART_COLORS = ("#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
               "#9c755f", "#bab0ac")
STATES = tuple(STATE_COLORS)
ROBOT_COLOR = "#666666"
OUT_OPACITY = 0.22

SUFFIXES = (".html", ".png", ".gif")


class VizError(SpError):
    """A picture cannot be made: bad options, a plan that does not fit the scene, a missing package."""


# ------------------------------------------------------------------------------------ options


@dataclass(frozen=True)
class Style:
    """What is drawn, and how (every field is a keyword argument of the drawing functions)."""

    labels: bool = False
    """Part names at the parts' centres."""
    boundary: bool = False
    """The plan's boundary box (the seed's enclosing boundary), dashed."""
    approach: bool = False
    """The step's approach direction: an arrow from outside the boundary toward the assembly."""
    paths: bool = False
    """The removal paths of every step (the track of each moving part's centre), dotted."""
    robot: bool = True
    """The robot's links where a step has a robot."""
    xray: bool = True
    """In stills and GIFs, the moving part shows through the parts in front of it (a part taken
    out of a slot or a maze is seen inside it)."""
    color_by: str = "state"
    """``"state"`` (see :data:`STATE_COLORS`) or ``"part"`` (:data:`PART_COLORS`)."""
    removed: str = "ghost"
    """Parts that are out of the assembly: ``"ghost"`` (faint, where they are) or ``"hide"``."""
    up: tuple[float, float, float] | None = None
    """The direction drawn upward; None: the plan's first approach direction (the seed's "top"),
    else the assembly's best approach direction."""
    eye: tuple[float, float, float] | None = None
    """Direction from the model toward the viewer; None: an oblique view from the up side that
    shows the faces the parts leave through."""
    title: str | None = None
    """A title; None: the scene name and the step."""

    def __post_init__(self) -> None:
        if self.color_by not in ("state", "part"):
            raise VizError(f"color_by must be 'state' or 'part', not {self.color_by!r}")
        if self.removed not in ("ghost", "hide"):
            raise VizError(f"removed must be 'ghost' or 'hide', not {self.removed!r}")
        for name in ("up", "eye"):
            v = getattr(self, name)
            if v is not None:
                a = np.asarray(v, dtype=float).reshape(-1)
                if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
                    raise VizError(f"{name} must be 3 numbers, not all zero")
                object.__setattr__(self, name, tuple(float(x) for x in a))


def _style(options: dict) -> Style:
    if isinstance(options.get("style"), Style):
        base = options.pop("style")
        if options:
            from dataclasses import replace
            try:
                return replace(base, **options)
            except TypeError as e:
                raise VizError(f"unknown drawing option: {e}") from None
        return base
    try:
        return Style(**options)
    except TypeError as e:
        raise VizError(f"unknown drawing option: {e}; options are "
                       f"{', '.join(Style.__dataclass_fields__)}") from None


# ------------------------------------------------------------------------------------ meshes

#: Coarser than the collision world's: a picture needs no 0.1 % chords.
VIEW_CHORD_REL = 0.02


@dataclass(frozen=True)
class _PartMesh:
    vertices: np.ndarray
    """``(n, 3) float64`` at the assembled pose."""
    faces: np.ndarray
    """``(m, 3) int64``."""
    centre: np.ndarray
    """``(3,)``: the centre of the vertices' box."""
    radius: float
    """Largest distance of a vertex from ``centre``."""


_MESHES: dict[int, tuple[weakref.ref, dict[str, _PartMesh]]] = {}


def _meshes(assembly) -> dict[str, _PartMesh]:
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
        out[p.name] = _PartMesh(v, f, c, r)
    for k in [k for k, (ref, _) in _MESHES.items() if ref() is None]:
        del _MESHES[k]
    _MESHES[key] = (weakref.ref(assembly), out)
    return out


# ------------------------------------------------------------------------------------ states


@dataclass(frozen=True)
class PartView:
    """A part in one picture."""

    name: str
    pose: np.ndarray
    """``(7,)`` pose applied to the assembled geometry."""
    state: str
    """``"present"``, ``"moving"``, ``"out"`` or ``"unresolved"``."""


@dataclass(frozen=True)
class Frame:
    """One moment of a plan: where every part is, and in what state."""

    step: int
    """0: before the first step; 1..n: during step ``step``; n + 1: after the last."""
    at: float
    """How far along the step's path, 0..1."""
    parts: tuple[PartView, ...]
    """In ``assembly.names`` order."""
    caption: str
    """``"step 3/12: remove overhang_1 along +y (straight)"``."""
    approach: np.ndarray | None = None
    """The step's approach direction, ``(3,)``, or None."""
    robot: RobotView | None = None
    """The robot, where the step has one with joint values."""
    key: bool = True
    """The first frame of a step (every part is redrawn); other frames move only the step's parts."""
    moving: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return f"{self.step}:{self.at:.4f}"


def _check_plan(assembly, plan) -> None:
    if plan is None:
        return
    names = set(assembly.names)
    for k, s in enumerate(plan.steps, 1):
        unknown = [p for p in s.parts if p not in names]
        if unknown:
            raise VizError(f"step {k} of the plan moves {', '.join(unknown)}, which the scene does not "
                           f"have (is the plan for another scene? it names {plan.scene!r})")


def _dir_label(d) -> str:
    if d is None:
        return ""
    d = np.asarray(d, dtype=float)
    for k, ax in enumerate("xyz"):
        if abs(abs(d[k]) - 1.0) < 1e-9:
            return ("+" if d[k] > 0 else "-") + ax
    return "(" + ", ".join(f"{x:.3g}" for x in d) + ")"


def _path_weights(path: np.ndarray, scale: float) -> np.ndarray:
    """Cumulative length along a path, translation plus rotation angle times ``scale``; ``(k,)``."""
    dt = np.linalg.norm(np.diff(path[:, :3], axis=0), axis=1)
    da = np.array([g.quat_angle(g.compose(g.inverse(path[i]), path[i + 1])[3:7])
                   for i in range(len(path) - 1)])
    w = dt + scale * da
    if not np.any(w > 0):
        w = np.ones(len(path) - 1)
    return np.concatenate([[0.0], np.cumsum(w)])


def _along(path: np.ndarray, at: float, scale: float) -> tuple[np.ndarray, int, float]:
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


def _timeline(assembly, plan):
    """Poses and states of every part before the first step, then after each step."""
    names = assembly.names
    pose = {n: g.IDENTITY.copy() for n in names}
    state = {n: "present" for n in names}
    if plan is None:
        return [(pose, state)]
    seen: set[str] = set()
    for s in plan.steps:
        for p in s.parts:
            if p not in seen:
                seen.add(p)
                if s.action == "insert":
                    pose[p], state[p] = s.path[0].copy(), "out"
    stuck = {p for u in plan.unresolved for p in u.parts}
    for n in names:
        if n in stuck and state[n] == "present":
            state[n] = "unresolved"
    out = [(dict(pose), dict(state))]
    for s in plan.steps:
        for p in s.parts:
            pose[p] = s.path[-1].copy()
            state[p] = "out" if s.action == "remove" else ("unresolved" if p in stuck else "present")
        out.append((dict(pose), dict(state)))
    return out


def _caption(assembly, plan, step: int) -> str:
    scene = Path(plan.scene).stem if plan is not None and plan.scene else (
        Path(assembly.source).stem if getattr(assembly, "source", None) else "assembly")
    if plan is None:
        return f"{scene}: {len(assembly.parts)} parts"
    n = len(plan.steps)
    if step == 0:
        return f"{scene}: {plan.operation}, {n} steps (assembled)" if plan.operation != "assembly" \
            else f"{scene}: assembly, {n} steps (parts laid out)"
    if step > n:
        tail = "" if plan.complete else f", {len(plan.unresolved)} unresolved"
        return f"{scene}: {plan.operation} done ({n} steps{tail})"
    s = plan.steps[step - 1]
    d = np.diff(s.path[:, :3], axis=0)
    moves = [_dir_label(g.unit(x)) for x in d if np.linalg.norm(x) > 0]
    if np.allclose(s.path[:, 3:], s.path[0, 3:]) and moves and len(moves) <= 6:
        how = " along " + ", ".join(moves)
    else:
        how = f" ({len(s.path)} poses{'' if np.allclose(s.path[:, 3:], s.path[0, 3:]) else ', turning'})"
    return f"step {step}/{n}: {s.action} {', '.join(s.parts)}{how} [{s.planner}]"


def frame_at(assembly, plan=None, step: int = 0, at: float = 0.5, *, robot: bool = True) -> Frame:
    """The moment ``at`` (0..1) of step ``step`` (see the module's "Steps")."""
    _check_plan(assembly, plan)
    n = 0 if plan is None else len(plan.steps)
    if not 0 <= step <= n + 1:
        raise VizError(f"step must be 0..{n + 1} (0: assembled, {n + 1}: done), not {step}")
    tl = _timeline(assembly, plan)
    meshes = _meshes(assembly)
    if step == 0 or step > n:
        pose, state = tl[0] if step == 0 else tl[-1]
        parts = tuple(PartView(nm, pose[nm], state[nm]) for nm in assembly.names)
        return Frame(step, 0.0 if step == 0 else 1.0, parts, _caption(assembly, plan, step))
    s = plan.steps[step - 1]
    pose, state = tl[step - 1]
    scale = max(meshes[p].radius for p in s.parts)
    p_at, seg, u = _along(s.path, at, scale)
    moving = set(s.parts)
    parts = tuple(PartView(nm, p_at if nm in moving else pose[nm], "moving" if nm in moving else state[nm])
                  for nm in assembly.names)
    arm = None
    if robot and s.robot is not None and s.robot.get("joints"):
        arm = _robot_views(assembly, plan, s, [(seg, u)])[0]
    return Frame(step, float(at), parts, _caption(assembly, plan, step), s.approach, arm,
                 key=(at == 0.0), moving=s.parts)


def frames(assembly, plan, frames_per_step: int = 8, *, robot: bool = True) -> list[Frame]:
    """Every frame of an animation of ``plan``: the assembled state, then for each step a key frame
    (``at=0``) and ``frames_per_step`` frames along its path, then the end."""
    if frames_per_step < 1:
        raise VizError("frames_per_step must be at least 1")
    _check_plan(assembly, plan)
    tl = _timeline(assembly, plan)
    meshes = _meshes(assembly)
    names = assembly.names
    out = [Frame(0, 0.0, tuple(PartView(nm, tl[0][0][nm], tl[0][1][nm]) for nm in names),
                 _caption(assembly, plan, 0))]
    n = len(plan.steps)
    for k, s in enumerate(plan.steps, 1):
        pose, state = tl[k - 1]
        moving = set(s.parts)
        scale = max(meshes[p].radius for p in s.parts)
        ats = np.linspace(0.0, 1.0, frames_per_step + 1)
        samples = [_along(s.path, float(a), scale) for a in ats]
        arms = [None] * len(ats)
        if robot and s.robot is not None and s.robot.get("joints"):
            arms = _robot_views(assembly, plan, s, [(seg, u) for _, seg, u in samples])
        caption = _caption(assembly, plan, k)
        for j, (a, (p_at, _, _)) in enumerate(zip(ats, samples)):
            parts = tuple(PartView(nm, p_at if nm in moving else pose[nm],
                                   "moving" if nm in moving else state[nm]) for nm in names)
            out.append(Frame(k, float(a), parts, caption, s.approach, arms[j], key=(j == 0),
                             moving=s.parts))
    out.append(Frame(n + 1, 1.0, tuple(PartView(nm, tl[-1][0][nm], tl[-1][1][nm]) for nm in names),
                     _caption(assembly, plan, n + 1)))
    return out


# ------------------------------------------------------------------------------------ robot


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
    c = (_box_corners(-0.5 * np.asarray(size), 0.5 * np.asarray(size)))
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
                  [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return c @ T[:3, :3].T + T[:3, 3], f


def _robot_views(assembly, plan, step, where: list[tuple[int, float]]) -> list[RobotView]:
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


# ------------------------------------------------------------------------------------ the view


@dataclass(frozen=True)
class _View:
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


def _view(assembly, plan, style: Style, all_frames: list[Frame]) -> _View:
    meshes = _meshes(assembly)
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
                pts.append(g.transform_points(pv.pose, _box_corners(m.vertices.min(0), m.vertices.max(0))))
        if fr.robot is not None and style.robot:
            pts.append(fr.robot.links.reshape(-1, 3))
            if fr.robot.tool_vertices is not None:
                pts.append(fr.robot.tool_vertices)
    boundary = plan.boundary if plan is not None else None
    if boundary is not None and style.boundary:
        pts.append(_box_corners(boundary.lo, boundary.hi))
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if style.approach:
        box = boundary if boundary is not None else g.Box(lo, hi)
        arrows = [np.array(_arrow(box, fr.approach)) for fr in all_frames if fr.approach is not None]
        if arrows:
            allp = np.concatenate([allp] + arrows)
            lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.04 * float(np.max(hi - lo) or 1.0)
    states = tuple(s for s in STATES if any(pv.state == s for fr in all_frames for pv in fr.parts))
    return _View(up, eye, lo - pad, hi + pad, boundary, allp, states)


def _box_corners(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _box_edges(lo, hi) -> np.ndarray:
    """The 12 edges of a box, ``(12, 2, 3)``."""
    c = _box_corners(lo, hi)
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[c[i], c[j]] for i, j in edges])


def _arrow(box: g.Box, d) -> tuple[np.ndarray, np.ndarray]:
    """An approach arrow: from outside ``box`` on the side ``d``, pointing at it."""
    d = g.unit(d)
    c = box.center
    half = float(np.abs(d) @ (box.size / 2))
    length = 0.35 * float(np.max(box.size))
    tip = c + d * (half + 0.08 * float(np.max(box.size)))
    return tip + d * length, tip


def _centre(m: _PartMesh, pose) -> np.ndarray:
    return g.transform_points(pose, m.centre[None, :])[0]


def _front_point(m: _PartMesh, pose, eye) -> np.ndarray:
    """The centre of a part's box moved toward the viewer to the box's face."""
    if not len(m.vertices):
        return _centre(m, pose)
    half = 0.5 * (m.vertices.max(axis=0) - m.vertices.min(axis=0))
    R = g.quat_matrix(pose[3:7])
    reach = float(np.abs(R.T @ eye) @ half)
    return _centre(m, pose) + 1.05 * reach * np.asarray(eye)


def _color(style: Style, index: int, state: str) -> str:
    if style.color_by == "part":
        return PART_COLORS[index % len(PART_COLORS)]
    return STATE_COLORS[state]


def _track(meshes, step) -> np.ndarray:
    """The track of a step's centre: ``(k, 3)`` over samples along the path."""
    m = meshes[step.parts[0]]
    scale = max(meshes[p].radius for p in step.parts)
    if len(step.path) == 2 and np.allclose(step.path[0, 3:], step.path[1, 3:]):
        ats = [0.0, 1.0]
    else:
        ats = np.linspace(0, 1, 8 * (len(step.path) - 1) + 1)
    return np.array([_centre(m, _along(step.path, float(a), scale)[0]) for a in ats])


# ------------------------------------------------------------------------------------ plotly


def _plotly():
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise VizError("the HTML page and figure() need plotly (pip install plotly)") from None
    return go


def figure(assembly, plan=None, *, step: int | None = None, at: float = 0.5, frames_per_step: int = 8,
           frame_ms: int = 90, **style):
    """An interactive plotly figure.

    With a plan and ``step=None``: the whole plan as an animation with play/pause and a slider (one
    slider position per step). With ``step``: that moment only (see the module's "Steps"). Without
    a plan: the assembly. Options: the fields of :class:`Style`. Returns a
    ``plotly.graph_objects.Figure`` (a notebook shows it; :func:`save_html` writes it).
    """
    go = _plotly()
    st = _style(style)
    _check_plan(assembly, plan)
    if plan is not None and step is None:
        fr = frames(assembly, plan, frames_per_step, robot=st.robot)
    else:
        fr = [frame_at(assembly, plan, step or 0, at, robot=st.robot)]
    meshes = _meshes(assembly)
    view = _view(assembly, plan, st, fr)
    names = assembly.names
    index = {n: k for k, n in enumerate(names)}

    def mesh_data(pv: PartView, full: bool) -> dict:
        m = meshes[pv.name]
        v = g.transform_points(pv.pose, m.vertices).astype(np.float32) if len(m.vertices) else \
            np.zeros((0, 3), np.float32)
        d = {"type": "mesh3d", "x": v[:, 0], "y": v[:, 1], "z": v[:, 2]}
        if full:
            hidden = st.removed == "hide" and pv.state == "out"
            d.update(color=_color(st, index[pv.name], pv.state),
                     opacity=OUT_OPACITY if pv.state == "out" else 1.0, visible=not hidden)
        return d

    def labels_data(f: Frame) -> dict:
        shown = [pv for pv in f.parts if not (st.removed == "hide" and pv.state == "out")]
        # in front of each part (plotly hides text inside a solid)
        c = np.array([_front_point(meshes[pv.name], pv.pose, view.eye) for pv in shown]).reshape(-1, 3)
        return {"type": "scatter3d", "x": c[:, 0], "y": c[:, 1], "z": c[:, 2],
                "text": [pv.name for pv in shown]}

    def approach_data(f: Frame) -> list[dict]:
        if f.approach is None:
            return [{"type": "scatter3d", "x": [], "y": [], "z": []},
                    {"type": "cone", "x": [0], "y": [0], "z": [0], "u": [0], "v": [0], "w": [0],
                     "visible": False}]
        box = view.boundary or g.Box(view.lo, view.hi)
        a, b = _arrow(box, f.approach)
        d = b - a
        return [{"type": "scatter3d", "x": [a[0], b[0]], "y": [a[1], b[1]], "z": [a[2], b[2]],
                 "text": ["approach " + _dir_label(f.approach), ""]},
                {"type": "cone", "x": [b[0]], "y": [b[1]], "z": [b[2]], "u": [d[0]], "v": [d[1]], "w": [d[2]],
                 "visible": True}]

    def robot_data(f: Frame) -> list[dict]:
        if f.robot is None:
            return [{"type": "scatter3d", "x": [], "y": [], "z": []},
                    {"type": "mesh3d", "x": [], "y": [], "z": [], "i": [], "j": [], "k": []}]
        xs, ys, zs = [], [], []
        for a, b in f.robot.links:
            xs += [a[0], b[0], None]
            ys += [a[1], b[1], None]
            zs += [a[2], b[2], None]
        tool = {"type": "mesh3d", "x": [], "y": [], "z": [], "i": [], "j": [], "k": []}
        if f.robot.tool_vertices is not None:
            v, t = f.robot.tool_vertices.astype(np.float32), f.robot.tool_faces.astype(np.int32)
            tool = {"type": "mesh3d", "x": v[:, 0], "y": v[:, 1], "z": v[:, 2], "i": t[:, 0], "j": t[:, 1],
                    "k": t[:, 2]}
        return [{"type": "scatter3d", "x": xs, "y": ys, "z": zs}, tool]

    first = fr[0]
    light = 9e4 * g.unit(view.eye + 0.5 * view.up)
    traces = []
    for pv in first.parts:
        d = mesh_data(pv, True)
        m = meshes[pv.name]
        traces.append(go.Mesh3d(x=d["x"], y=d["y"], z=d["z"], i=m.faces[:, 0].astype(np.int32),
                                j=m.faces[:, 1].astype(np.int32), k=m.faces[:, 2].astype(np.int32),
                                color=d["color"], opacity=d["opacity"], visible=d["visible"], name=pv.name,
                                flatshading=True, hovertemplate=f"{pv.name}<extra></extra>",
                                lighting=dict(ambient=0.45, diffuse=0.75, specular=0.15, roughness=0.6,
                                              fresnel=0.1),
                                lightposition=dict(x=light[0], y=light[1], z=light[2]),
                                showlegend=False))
    t_labels = t_approach = t_robot = None
    if st.labels:
        t_labels = len(traces)
        d = labels_data(first)
        traces.append(go.Scatter3d(x=d["x"], y=d["y"], z=d["z"], text=d["text"], mode="text",
                                   textfont=dict(size=11, color="#222"), hoverinfo="skip", showlegend=False))
    if st.approach:
        t_approach = len(traces)
        la, co = approach_data(first)
        traces.append(go.Scatter3d(x=la["x"], y=la["y"], z=la["z"], text=la.get("text"), mode="lines+text",
                                   line=dict(color="#222", width=6), textposition="top center",
                                   hoverinfo="skip", showlegend=False))
        traces.append(go.Cone(x=co["x"], y=co["y"], z=co["z"], u=co["u"], v=co["v"], w=co["w"],
                              visible=co["visible"], anchor="tip", sizemode="absolute",
                              sizeref=0.25 * float(np.max(view.hi - view.lo)) * 0.35,
                              colorscale=[[0, "#222"], [1, "#222"]], showscale=False, hoverinfo="skip"))
    has_robot = st.robot and any(f.robot is not None for f in fr)
    if has_robot:
        t_robot = len(traces)
        arm, tool = robot_data(first)
        traces.append(go.Scatter3d(x=arm["x"], y=arm["y"], z=arm["z"], mode="lines+markers",
                                   line=dict(color=ROBOT_COLOR, width=9), marker=dict(size=4, color="#222"),
                                   name="robot", hoverinfo="skip", showlegend=False))
        traces.append(go.Mesh3d(x=tool["x"], y=tool["y"], z=tool["z"], i=tool["i"], j=tool["j"], k=tool["k"],
                                color=ROBOT_COLOR, flatshading=True, name="tool", hoverinfo="skip",
                                lighting=dict(ambient=0.45, diffuse=0.75, specular=0.15),
                                lightposition=dict(x=light[0], y=light[1], z=light[2]), showlegend=False))
    if st.boundary and view.boundary is not None:
        e = _box_edges(view.boundary.lo, view.boundary.hi)
        xs, ys, zs = ([c for a, b in e for c in (a[k], b[k], None)] for k in range(3))
        traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#888", width=2, dash="dash"),
                                   hoverinfo="skip", showlegend=False, name="boundary"))
    if st.paths and plan is not None:
        xs, ys, zs = [], [], []
        for s in plan.steps:
            tr = _track(meshes, s)
            for k, lst in enumerate((xs, ys, zs)):
                lst += list(tr[:, k]) + [None]
        traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#f58518", width=3,
                                                                          dash="dot"),
                                   hoverinfo="skip", showlegend=False, name="paths"))
        # the other removal paths kept per step (sp plan --paths K)
        xs, ys, zs = [], [], []
        for s in plan.steps:
            for _, alt in s.alternatives:
                tr = _track(meshes, replace(s, path=np.asarray(alt, dtype=float)))
                for k, lst in enumerate((xs, ys, zs)):
                    lst += list(tr[:, k]) + [None]
        if xs:
            traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#54a24b", width=2,
                                                                              dash="dash"),
                                       hoverinfo="skip", showlegend=False, name="alternative paths"))

    size = view.hi - view.lo
    ratio = size / float(np.max(size))
    title = st.title if st.title is not None else first.caption
    axis = dict(showbackground=True, backgroundcolor="#f4f4f4", gridcolor="#ddd", zerolinecolor="#ccc")
    unit = f" [{assembly.units}]" if assembly.units else ""
    layout = dict(
        title=dict(text=title, x=0.02, xanchor="left"),
        scene=dict(xaxis=dict(range=[view.lo[0], view.hi[0]], autorange=False, title="x" + unit, **axis),
                   yaxis=dict(range=[view.lo[1], view.hi[1]], autorange=False, title="y" + unit, **axis),
                   zaxis=dict(range=[view.lo[2], view.hi[2]], autorange=False, title="z" + unit, **axis),
                   aspectmode="manual", aspectratio=dict(x=ratio[0], y=ratio[1], z=ratio[2]),
                   camera=dict(up=dict(x=view.up[0], y=view.up[1], z=view.up[2]),
                               eye=dict(x=1.7 * view.eye[0], y=1.7 * view.eye[1], z=1.7 * view.eye[2]))),
        margin=dict(l=0, r=0, t=40, b=0), paper_bgcolor="white", uirevision="sp",
        annotations=[_legend(st, view.states)],
    )
    fig = go.Figure(data=traces, layout=layout)
    if len(fr) > 1:
        frs, slider_steps = [], []
        for f in fr:
            if f.key:
                data = [mesh_data(pv, True) for pv in f.parts]
                idx = list(range(len(names)))
            else:
                data = [mesh_data(pv, False) for pv in f.parts if pv.name in f.moving]
                idx = [index[n] for n in f.moving]
            if t_labels is not None:
                data.append(labels_data(f))
                idx.append(t_labels)
            if t_approach is not None and f.key:
                data += approach_data(f)
                idx += [t_approach, t_approach + 1]
            if t_robot is not None:
                data += robot_data(f)
                idx += [t_robot, t_robot + 1]
            frs.append(go.Frame(name=f.name, data=data, traces=idx,
                                layout=dict(title=dict(text=f.caption)) if f.key and st.title is None
                                else None))
            if f.key:
                label = "assembled" if f.step == 0 else ("done" if f.step > len(plan.steps)
                                                         else f"{f.step} {', '.join(f.moving)}")
                slider_steps.append(dict(method="animate", label=label, args=[[f.name], dict(
                    mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))]))
        fig.frames = frs
        play = dict(frame=dict(duration=frame_ms, redraw=True), fromcurrent=True, transition=dict(duration=0),
                    mode="immediate")
        fig.update_layout(
            updatemenus=[dict(type="buttons", direction="left", showactive=False, x=0.02, y=0.02,
                              xanchor="left", yanchor="bottom", pad=dict(r=8, t=4),
                              buttons=[dict(label="play", method="animate", args=[None, play]),
                                       dict(label="pause", method="animate",
                                            args=[[None], dict(frame=dict(duration=0, redraw=False),
                                                               mode="immediate", transition=dict(duration=0))])])],
            sliders=[dict(active=0, x=0.16, y=0.02, len=0.82, xanchor="left", yanchor="bottom",
                          pad=dict(t=4, b=4), currentvalue=dict(prefix="step ", visible=True),
                          transition=dict(duration=0), steps=slider_steps)],
            margin=dict(l=0, r=0, t=40, b=0))
        fig.update_layout(scene_domain=dict(x=[0, 1], y=[0.1, 1]))
    return fig


def _legend(st: Style, states) -> dict:
    if st.color_by == "state":
        text = "  ".join(f"<span style='color:{STATE_COLORS[s]}'>\u25a0</span> {s}" for s in states)
    else:
        text = "faint: out of the assembly"
    return dict(text=text, showarrow=False, xref="paper", yref="paper", x=0.98, y=0.99, xanchor="right",
                yanchor="top", font=dict(size=12, color="#333"))


#: In the page: ``plan.html#step=K`` opens at step K (the slider follows).
_GO_TO_STEP = """
(function () {
  var gd = document.getElementById('{plot_id}');
  function go() {
    var m = /step=(\\d+)/.exec(window.location.hash);
    var frames = (gd._transitionData || {})._frames || [];
    if (!m) return;
    for (var i = 0; i < frames.length; i++) {
      if (frames[i].name.indexOf(m[1] + ':') === 0) {
        Plotly.animate(gd, [frames[i].name], {mode: 'immediate', frame: {duration: 0, redraw: true},
                                               transition: {duration: 0}});
        return;
      }
    }
  }
  go();
  window.addEventListener('hashchange', go);
})();
"""


def save_html(fig, path) -> Path:
    """Write a plotly figure as one self-contained HTML page (plotly.js embedded: works offline)."""
    from ..io import atomic_write
    path = Path(path)
    title = fig.layout.title.text if fig.layout.title and fig.layout.title.text else "sp"
    html = fig.to_html(include_plotlyjs=True, full_html=True, div_id="sp-viz", auto_play=False,
                       config={"displaylogo": False, "responsive": True}, post_script=_GO_TO_STEP,
                       default_height="96vh")
    import html as _html
    html = html.replace("<head>", f"<head><title>{_html.escape(title)}</title>", 1)
    atomic_write(path, html.encode("utf-8"))
    log.info("wrote %s", path)
    return path


# ------------------------------------------------------------------------------------ matplotlib


_STILL_CLASS = None


def _mpl():
    """matplotlib's Agg canvas and a Figure that shows itself in a notebook as a PNG (a figure made
    without pyplot has no notebook display of its own)."""
    global _STILL_CLASS
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise VizError("PNG and GIF pictures need matplotlib (pip install matplotlib)") from None
    if _STILL_CLASS is None:
        class Still(Figure):
            """A matplotlib figure from :func:`still`; a notebook shows it as a PNG."""

            def _repr_png_(self) -> bytes:
                buf = io.BytesIO()
                self.savefig(buf, format="png", dpi=self.dpi, facecolor=self.get_facecolor())
                return buf.getvalue()

        _STILL_CLASS = Still
    return _STILL_CLASS, FigureCanvasAgg


def _rgb(hexcolor: str) -> np.ndarray:
    h = hexcolor.lstrip("#")
    return np.array([int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4)])


def _rasterize(P: np.ndarray, width: int, height: int, chunk: int = 1 << 21) -> tuple[np.ndarray, np.ndarray]:
    """A z-buffer: for triangles ``P (n, 3, 3)`` in pixels (x right, y down, depth: larger is
    nearer), the nearest triangle at each pixel centre. Returns ``(depth, index)``, each
    ``(height * width,)``; index -1 where no triangle covers the pixel."""
    depth = np.full(width * height, -np.inf)
    index = np.full(width * height, -1, dtype=np.int64)
    if not len(P):
        return depth, index
    x, y, z = P[:, :, 0], P[:, :, 1], P[:, :, 2]
    x0 = np.clip(np.ceil(x.min(axis=1) - 0.5), 0, width).astype(np.int64)
    x1 = np.clip(np.floor(x.max(axis=1) - 0.5) + 1, 0, width).astype(np.int64)
    y0 = np.clip(np.ceil(y.min(axis=1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(y.max(axis=1) - 0.5) + 1, 0, height).astype(np.int64)
    bw, bh = np.maximum(x1 - x0, 0), np.maximum(y1 - y0, 0)
    area2 = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    keep = np.flatnonzero((bw > 0) & (bh > 0) & (np.abs(area2) > 1e-12))
    counts = bw[keep] * bh[keep]
    start = 0
    while start < len(keep):
        cum = np.cumsum(counts[start:])
        stop = start + max(1, int(np.searchsorted(cum, chunk, side="right")))
        t_sel, c = keep[start:stop], counts[start:stop]
        start = stop
        t = np.repeat(t_sel, c)
        off = np.arange(int(c.sum())) - np.repeat(np.cumsum(c) - c, c)
        px = x0[t] + off % bw[t]
        py = y0[t] + off // bw[t]
        sx, sy = px + 0.5, py + 0.5
        xa, ya, xb, yb, xc, yc = x[t, 0], y[t, 0], x[t, 1], y[t, 1], x[t, 2], y[t, 2]
        a = area2[t]
        w0 = ((xb - sx) * (yc - sy) - (xc - sx) * (yb - sy)) / a
        w1 = ((xc - sx) * (ya - sy) - (xa - sx) * (yc - sy)) / a
        w2 = 1.0 - w0 - w1
        inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9)
        if not np.any(inside):
            continue
        pix = (py * width + px)[inside]
        d = (w0 * z[t, 0] + w1 * z[t, 1] + w2 * z[t, 2])[inside]
        t = t[inside]
        np.maximum.at(depth, pix, d)
        win = d >= depth[pix]
        index[pix[win]] = t[win]
    return depth, index


SUPERSAMPLE = 2


class _Painter:
    """Draws frames into one matplotlib figure (reused for every frame of a GIF): the parts by a
    z-buffer (correct where parts touch, which the painter's algorithm is not), outlines where
    parts meet and at creases, and labels, arrows, boundary and robot drawn over it."""

    def __init__(self, assembly, plan, style: Style, all_frames: list[Frame], size, dpi: int):
        Figure, FigureCanvasAgg = _mpl()
        self.asm, self.plan, self.st = assembly, plan, style
        self.view = view = _view(assembly, plan, style, all_frames)
        self.meshes = _meshes(assembly)
        self.index = {n: k for k, n in enumerate(assembly.names)}
        self._cache: dict = {}
        self._where: dict[int, tuple[float, float]] = {}
        self.tri = {}
        for n in assembly.names:
            m = self.meshes[n]
            tri = m.vertices[m.faces] if len(m.faces) else np.zeros((0, 3, 3))
            nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            ln = np.linalg.norm(nrm, axis=1)
            ok = ln > 0
            nrm[ok] /= ln[ok, None]
            self.tri[n] = (tri, nrm)
        # an orthographic camera: e toward the viewer, r to the right, u up on the picture
        e = g.unit(view.eye)
        r = np.cross(view.up, e)
        if np.linalg.norm(r) < 1e-9:
            r = np.cross(g.plane_frame(e)[0], e)
        r = g.unit(r)
        u = np.cross(e, r)
        self.cam = np.stack([r, u, e])
        self.light = g.unit(e + 0.55 * view.up + 0.35 * r)
        w, h = size
        self.size = (int(w), int(h))
        self.fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi, facecolor="white")
        FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0, 0, 1, 1))
        # fit every frame's content between a title line and a legend line
        c = view.points @ self.cam.T
        lo, hi = c.min(axis=0), c.max(axis=0)
        pad = 0.03 * float(np.max(hi - lo) or 1.0)
        lo, hi = lo - pad, hi + pad
        top, bottom, side = 0.09 * h, 0.07 * h, 0.03 * w
        span = np.maximum(hi[:2] - lo[:2], 1e-12)
        self.scale = min((w - 2 * side) / span[0], (h - top - bottom) / span[1])
        self.offset = np.array([side + 0.5 * (w - 2 * side - self.scale * span[0]) - self.scale * lo[0],
                                top + 0.5 * (h - top - bottom - self.scale * span[1]) + self.scale * hi[1]])

    def project(self, pts) -> np.ndarray:
        """World points ``(n, 3)`` to picture pixels ``(n, 2)`` (x right, y down)."""
        c = np.asarray(pts, dtype=float).reshape(-1, 3) @ self.cam.T
        return np.column_stack([self.offset[0] + self.scale * c[:, 0], self.offset[1] - self.scale * c[:, 1]])

    def _triangles(self, parts: list[PartView], ss: int):
        """Front-facing triangles of ``parts`` in pixels, with their colours, parts and normals."""
        P, colors, part, normals = [], [], [], []
        for pv in parts:
            tri, nrm = self.tri[pv.name]
            if not len(tri):
                continue
            R = g.quat_matrix(pv.pose[3:7])
            n = nrm @ R.T
            front = n @ self.cam[2] > 1e-9
            tri, n = tri[front], n[front]
            c = (tri.reshape(-1, 3) @ R.T + pv.pose[:3]) @ self.cam.T
            px = np.column_stack([ss * (self.offset[0] + self.scale * c[:, 0]),
                                  ss * (self.offset[1] - self.scale * c[:, 1]), c[:, 2]])
            P.append(px.reshape(-1, 3, 3))
            shade = 0.45 + 0.55 * np.clip(n @ self.light, 0.0, 1.0)
            base = _rgb(_color(self.st, self.index[pv.name], pv.state))
            colors.append(np.clip(base[None, :] * shade[:, None] + 0.06 * (1 - shade[:, None]), 0, 1))
            part.append(np.full(len(n), self.index[pv.name]))
            normals.append(n)
        if not P:
            return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        return np.concatenate(P), np.concatenate(colors), np.concatenate(part), np.concatenate(normals)

    def _tool_triangles(self, rv: RobotView, ss: int):
        """The robot's tool (world coordinates already), every face: its winding is not trusted."""
        tri = rv.tool_vertices[rv.tool_faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(n, axis=1)
        n[ln > 0] /= ln[ln > 0, None]
        n *= np.where(n @ self.cam[2] < 0, -1.0, 1.0)[:, None]
        c = tri.reshape(-1, 3) @ self.cam.T
        px = np.column_stack([ss * (self.offset[0] + self.scale * c[:, 0]),
                              ss * (self.offset[1] - self.scale * c[:, 1]), c[:, 2]]).reshape(-1, 3, 3)
        shade = 0.45 + 0.55 * np.clip(n @ self.light, 0.0, 1.0)
        col = np.clip(_rgb(ROBOT_COLOR)[None, :] * shade[:, None], 0, 1)
        return px, col, np.full(len(n), len(self.index)), n

    def _layer(self, f: Frame, ghosts: bool, ss: int):
        """The z-buffer of the parts that are out (``ghosts``) or not. The parts that stay still
        during a step are rasterized once per step (a GIF redraws only the moving part)."""
        w, h = self.size[0] * ss, self.size[1] * ss
        key = (f.step, ghosts, ss)
        if key not in self._cache:
            if len(self._cache) > 4:
                self._cache.clear()
            still = [pv for pv in f.parts if (pv.state == "out") == ghosts and pv.state != "moving"]
            P, col, part, nrm = self._triangles(still, ss)
            depth, idx = _rasterize(P, w, h)
            self._cache[key] = (depth, idx, col, part, nrm)
        depth, idx, col, part, nrm = self._cache[key]
        hidden = None
        moving = [pv for pv in f.parts if pv.state == "moving"] if not ghosts else []
        tool = None if ghosts or not self.st.robot or f.robot is None or f.robot.tool_vertices is None \
            else f.robot
        if moving or tool is not None:
            P, col2, part2, nrm2 = self._triangles(moving, ss)
            if tool is not None:
                Pt, colt, partt, nrmt = self._tool_triangles(tool, ss)
                P, col2 = np.concatenate([P, Pt]), np.concatenate([col2, colt])
                part2, nrm2 = np.concatenate([part2, partt]), np.concatenate([nrm2, nrmt])
            d2, i2 = _rasterize(P, w, h)
            near = d2 > depth
            # where a still part is in front of the moving part: the moving part's own buffer
            behind = (i2 >= 0) & ~near
            hidden = (np.where(behind, d2, -np.inf).reshape(h, w),
                      np.where(behind, i2 + len(col), -1).reshape(h, w))
            depth = np.where(near, d2, depth)
            idx = np.where(near, i2 + len(col), idx)
            col, part, nrm = np.concatenate([col, col2]), np.concatenate([part, part2]), np.concatenate([nrm, nrm2])
        if not np.any(idx >= 0):
            return None
        return depth.reshape(h, w), idx.reshape(h, w), col, part, nrm, hidden

    @staticmethod
    def _edges(idx, part, normals, depth, jump: float) -> np.ndarray:
        """Pixels on an outline: where the part changes, at creases and at depth jumps (tested only
        where the triangle changes, which is rare)."""
        edge = np.zeros(idx.shape, dtype=bool)
        h, w = idx.shape
        flat_i, flat_d, flat_e = idx.ravel(), depth.ravel(), edge.ravel()
        for shift in (1, w):
            a = np.flatnonzero(flat_i[:-shift] != flat_i[shift:])
            if shift == 1:
                a = a[(a % w) != w - 1]
            b = a + shift
            ia, ib = flat_i[a], flat_i[b]
            both = (ia >= 0) & (ib >= 0)
            e = ~both  # a part against the background
            pa, pb = part[np.maximum(ia, 0)], part[np.maximum(ib, 0)]
            e |= both & (pa != pb)
            same = both & (pa == pb)
            crease = np.einsum("ij,ij->i", normals[ia[same]], normals[ib[same]]) < 0.85
            with np.errstate(invalid="ignore"):
                crease |= np.abs(flat_d[a[same]] - flat_d[b[same]]) > jump
            e[np.flatnonzero(same)[crease]] = True
            flat_e[a[e]] = True
            flat_e[b[e]] = True
        return edge

    def render(self, f: Frame) -> np.ndarray:
        """The parts of a frame as an ``(h, w, 3) float`` picture."""
        ss = SUPERSAMPLE
        w, h = self.size[0] * ss, self.size[1] * ss
        img = np.ones((h, w, 3), dtype=np.float32)
        jump = 0.03 * float(np.max(self.view.hi - self.view.lo))
        solid = self._layer(f, False, ss)
        opaque_depth = np.full((h, w), -np.inf)
        pid = np.full((h, w), -1, dtype=np.int64)
        if solid is not None:
            depth, idx, col, part, nrm, hidden = solid
            hit = idx >= 0
            img[hit] = col[idx[hit]]
            pid[hit] = part[idx[hit]]
            edge = self._edges(idx, part, nrm, depth, jump)
            img[edge] *= 0.35
            opaque_depth = depth
            if self.st.xray and hidden is not None and np.any(hidden[1] >= 0):
                # the moving part shows through the parts in front of it
                d_m, i_m = hidden
                seen = i_m >= 0
                img[seen] = 0.45 * img[seen] + 0.55 * col[i_m[seen]]
                pid[seen] = part[i_m[seen]]
                e_m = self._edges(i_m, part, nrm, d_m, jump) & seen
                img[e_m] *= 0.5
        if self.st.removed == "ghost":
            ghost = self._layer(f, True, ss)
            if ghost is not None:
                depth, idx, col, part, nrm, _ = ghost
                over = (idx >= 0) & (depth > opaque_depth)
                a = OUT_OPACITY + 0.1
                img[over] = (1 - a) * img[over] + a * col[idx[over]]
                pid[over] = part[idx[over]]
                edge = self._edges(idx, part, nrm, depth, jump) & over
                img[edge] *= 0.8
        self._where = self._label_points(pid[::ss, ::ss])
        out = img[0::ss, 0::ss].copy()
        for i in range(ss):
            for j in range(ss):
                if i or j:
                    out += img[i::ss, j::ss]
        return out / (ss * ss)

    @staticmethod
    def _label_points(pid: np.ndarray) -> dict[int, tuple[float, float]]:
        """For each part seen in the picture: a pixel of it near the middle of what is seen."""
        ys, xs = np.nonzero(pid >= 0)
        ids = pid[ys, xs]
        out = {}
        if not len(ids):
            return out
        n = np.bincount(ids)
        mx, my = np.bincount(ids, xs) / np.maximum(n, 1), np.bincount(ids, ys) / np.maximum(n, 1)
        for k in np.flatnonzero(n):
            sel = ids == k
            d = (xs[sel] - mx[k]) ** 2 + (ys[sel] - my[k]) ** 2
            j = int(np.argmin(d))
            out[int(k)] = (float(xs[sel][j]) + 0.5, float(ys[sel][j]) + 0.5)
        return out

    def draw(self, f: Frame) -> None:
        ax, st = self.ax, self.st
        ax.cla()
        ax.set_axis_off()
        w, h = self.size
        ax.imshow(self.render(f), extent=(0, w, h, 0), interpolation="antialiased")
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        view = self.view
        fs = max(6.0, min(w, h) / 70)
        if st.boundary and view.boundary is not None:
            for a, b in _box_edges(view.boundary.lo, view.boundary.hi):
                p = self.project([a, b])
                ax.plot(p[:, 0], p[:, 1], color="#888888", lw=0.8, ls=(0, (4, 3)))
        if st.paths and self.plan is not None:
            for s in self.plan.steps:
                p = self.project(_track(self.meshes, s))
                ax.plot(p[:, 0], p[:, 1], color="#f58518", lw=1.0, ls=":")
                for _, alt in s.alternatives:
                    p = self.project(_track(self.meshes, replace(s, path=np.asarray(alt, dtype=float))))
                    ax.plot(p[:, 0], p[:, 1], color="#54a24b", lw=0.8, ls="--")
        if st.robot and f.robot is not None and len(f.robot.links):
            for a, b in f.robot.links:
                p = self.project([a, b])
                ax.plot(p[:, 0], p[:, 1], color=ROBOT_COLOR, lw=3.0, solid_capstyle="round")
            p = self.project(f.robot.links.reshape(-1, 3))
            ax.plot(p[:, 0], p[:, 1], ls="none", marker="o", ms=3, color="#222222")
        if st.approach and f.approach is not None:
            a, b = _arrow(view.boundary or g.Box(view.lo, view.hi), f.approach)
            pa, pb = self.project([a, b])
            ax.annotate("", xy=pb, xytext=pa, arrowprops=dict(arrowstyle="-|>", color="#222222", lw=1.6))
            ax.text(pa[0], pa[1], " approach " + _dir_label(f.approach), fontsize=fs, color="#222222",
                    ha="left", va="center")
        if st.labels:
            em = 0.85 * fs * self.fig.dpi / 72
            placed: list[tuple[float, float, float, float]] = []
            for pv in f.parts:
                p = self._where.get(self.index[pv.name])
                if p is None:  # hidden behind other parts, or out and not drawn
                    continue
                # a free place near the part: the first of a few shifts up and down that overlaps no
                # label placed before
                half_w, half_h = 0.33 * em * len(pv.name) + 0.3 * em, 0.75 * em
                for dy in (0, 1, -1, 2, -2, 3, -3):
                    y = p[1] + dy * 2 * half_h
                    box = (p[0] - half_w, p[0] + half_w, y - half_h, y + half_h)
                    if not any(box[0] < b[1] and b[0] < box[1] and box[2] < b[3] and b[2] < box[3]
                               for b in placed):
                        break
                else:
                    y = p[1]
                    box = (p[0] - half_w, p[0] + half_w, y - half_h, y + half_h)
                placed.append(box)
                ax.text(p[0], y, pv.name, fontsize=fs * 0.85, ha="center", va="center", color="#111111",
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))
        ax.text(0.02 * w, 0.03 * h, st.title if st.title is not None else f.caption, fontsize=fs * 1.15,
                ha="left", va="top", color="#222222")
        if st.color_by == "state":
            x, px = 0.02 * w, fs * self.fig.dpi / 72  # pixels per em
            for s in view.states:
                c = STATE_COLORS[s]
                ax.text(x, 0.975 * h, "\u25a0", color=c, fontsize=fs * 1.2, ha="left", va="bottom")
                ax.text(x + 1.3 * px, 0.975 * h, s, color="#333333", fontsize=fs, ha="left", va="bottom")
                x += px * (2.4 + 0.6 * len(s))

    def rgb(self) -> np.ndarray:
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()


def still(assembly, plan=None, *, step: int | None = None, at: float = 0.5, size=(900, 700), dpi: int = 100,
          **style):
    """A still picture (matplotlib, works headless): the assembly, or the moment ``at`` of step
    ``step`` of ``plan`` (default: the assembled state). Returns a ``matplotlib.figure.Figure``;
    :func:`save_png` writes it."""
    st = _style(style)
    f = frame_at(assembly, plan, step or 0, at, robot=st.robot)
    p = _Painter(assembly, plan, st, [f], size, dpi)
    p.draw(f)
    return p.fig


def save_png(fig, path) -> Path:
    """Write a matplotlib figure (from :func:`still`) as a PNG."""
    from ..io import atomic_write
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi, facecolor=fig.get_facecolor())
    atomic_write(Path(path), buf.getvalue())
    log.info("wrote %s", path)
    return Path(path)


@dataclass(frozen=True)
class Gif:
    """An animated GIF in memory: ``data`` is the file. A notebook shows it."""

    data: bytes = field(repr=False)
    frames: int = 0
    size: tuple[int, int] = (0, 0)
    durations_ms: tuple[int, ...] = field(repr=False, default=())

    def save(self, path) -> Path:
        from ..io import atomic_write
        atomic_write(Path(path), self.data)
        log.info("wrote %s (%d frames)", path, self.frames)
        return Path(path)

    def _repr_html_(self) -> str:
        return f'<img src="data:image/gif;base64,{base64.b64encode(self.data).decode()}" ' \
               f'width="{self.size[0]}" height="{self.size[1]}"/>'


def animation(assembly, plan, *, frames_per_step: int = 5, size=(480, 360), dpi: int = 80,
              frame_ms: int = 90, hold_ms: int = 700, colors: int = 64, progress=None, **style) -> Gif:
    """The whole plan as an animated GIF: the assembled state, each step in ``frames_per_step``
    frames (a short hold at the start of each step), the end held. ``progress(done, total)`` is
    called after each frame. Returns a :class:`Gif`."""
    if plan is None:
        raise VizError("an animation needs a plan (sp show SCENE --plan PLAN -o OUT.gif)")
    try:
        from PIL import Image
    except ImportError:
        raise VizError("GIF animations need pillow (pip install pillow)") from None
    st = _style(style)
    fr = frames(assembly, plan, frames_per_step, robot=st.robot)
    p = _Painter(assembly, plan, st, fr, size, dpi)
    images, durations = [], []
    for k, f in enumerate(fr):
        p.draw(f)
        images.append(Image.fromarray(p.rgb()))
        first_or_last = k == 0 or k == len(fr) - 1
        durations.append(2 * hold_ms if first_or_last else (hold_ms // 2 if f.key else frame_ms))
        if progress is not None:
            progress(k + 1, len(fr))
    # one palette for every frame (no flicker), from a strip of a few frames
    sample = [images[i] for i in sorted({0, len(images) // 3, 2 * len(images) // 3, len(images) - 1})]
    strip = Image.new("RGB", (images[0].width, images[0].height * len(sample)))
    for i, im in enumerate(sample):
        strip.paste(im, (0, i * im.height))
    pal = strip.quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    entries = np.array(pal.getpalette()[:3 * colors], dtype=np.int64).reshape(-1, 3)
    # the background stays pure white: the entry nearest to white becomes white
    entries[int(np.argmin(np.abs(entries - 255).sum(axis=1)))] = 255
    flat_palette = entries.astype(np.uint8).ravel().tolist()
    q = []
    for im in images:
        # exact nearest-colour mapping (pillow's own maps near-whites together), per distinct colour
        a = np.asarray(im, dtype=np.int64).reshape(-1, 3)
        packed = (a[:, 0] << 16) | (a[:, 1] << 8) | a[:, 2]
        uniq, inv = np.unique(packed, return_inverse=True)
        rgb = np.column_stack([uniq >> 16, (uniq >> 8) & 255, uniq & 255])
        nearest = np.argmin(((rgb[:, None, :] - entries[None, :, :]) ** 2).sum(axis=2), axis=1)
        p_im = Image.fromarray(nearest[inv].astype(np.uint8).reshape(im.height, im.width))  # "L"
        p_im.putpalette(flat_palette)
        q.append(p_im)
    buf = io.BytesIO()
    q[0].save(buf, format="GIF", save_all=True, append_images=q[1:], duration=durations, loop=0,
              optimize=False, disposal=1)
    w, h = images[0].size
    return Gif(buf.getvalue(), len(images), (w, h), tuple(durations))


def save(assembly, plan, path, *, step: int | None = None, at: float = 0.5, progress=None, **options) -> Path:
    """Write ``path`` by its suffix: ``.html`` (:func:`figure`), ``.png`` (:func:`still`) or
    ``.gif`` (:func:`animation`). ``options`` go to that function."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".html":
        return save_html(figure(assembly, plan, step=step, at=at, **options), path)
    if suf == ".png":
        return save_png(still(assembly, plan, step=step, at=at, **options), path)
    if suf == ".gif":
        if step is not None:
            raise VizError("a GIF animates the whole plan; --step is for .html and .png")
        return animation(assembly, plan, progress=progress, **options).save(path)
    raise VizError(f"{path}: cannot write {suf or 'a file without a suffix'!r}; use .html, .png or .gif")


# ------------------------------------------------------------------------------------ the CLI

EXAMPLES = """examples:
  sp plan scenes/blocks_model.sp -o plan.json
  sp show scenes/blocks_model.sp --plan plan.json -o plan.html       # interactive, offline
  sp show scenes/blocks_model.sp --plan plan.json -o plan.gif -o plan.png --step 3 --labels
  sp show scenes/blocks_model.sp -o assembly.png --labels --color-by part
"""


def _vec(text: str) -> tuple[float, float, float]:
    import argparse
    try:
        v = tuple(float(x) for x in text.replace(" ", "").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: three numbers 'x,y,z'") from None
    if len(v) != 3:
        raise argparse.ArgumentTypeError(f"{text!r}: three numbers 'x,y,z'")
    return v  # type: ignore[return-value]


def _size(text: str) -> tuple[int, int]:
    import argparse
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a size 'WIDTHxHEIGHT', e.g. 800x600") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height between 16 and 8192")
    return w, h


def add_arguments(parser) -> None:
    """The options of ``sp show``."""
    import argparse
    parser.epilog = EXAMPLES
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("scene", help="the scene: .sp, .igs, a mesh folder or a scene.toml/json")
    parser.add_argument("--plan", help="a plan JSON (from sp plan) to show step by step")
    parser.add_argument("-o", "--output", action="append", required=True, metavar="OUT",
                        help="file to write: .html (interactive, self-contained), .png (a still) or "
                        ".gif (the whole plan); repeat for several")
    parser.add_argument("--step", type=int, help="the moment to show in .html and .png: 0 assembled, "
                        "K during step K (1-based, as in sp plan's table), N+1 done (.html default: "
                        "the whole animation; .png default: 0); a .gif always shows the whole plan")
    parser.add_argument("--at", type=float, default=0.5, help="how far along the step's path, 0..1 "
                        "(default 0.5)")
    parser.add_argument("--labels", action="store_true", help="write part names")
    parser.add_argument("--boundary", action="store_true", help="draw the plan's boundary box")
    parser.add_argument("--approach", action="store_true", help="draw each step's approach direction")
    parser.add_argument("--paths", action="store_true", help="draw every removal path (dotted), and the "
                        "other paths kept by sp plan --paths K (dashed)")
    parser.add_argument("--no-robot", action="store_true", help="do not draw the robot")
    parser.add_argument("--color-by", choices=("state", "part"), default="state",
                        help="colour by state (present, moving, out, unresolved) or by part")
    parser.add_argument("--removed", choices=("ghost", "hide"), default="ghost",
                        help="parts out of the assembly: faint where they are, or hidden")
    parser.add_argument("--up", type=_vec, help="the direction drawn upward 'x,y,z' (default: the "
                        "first approach direction)")
    parser.add_argument("--eye", type=_vec, help="the direction toward the viewer 'x,y,z'")
    parser.add_argument("--size", type=_size, help="picture size WxH in pixels (.png default 900x700, "
                        ".gif 480x360)")
    parser.add_argument("--frames-per-step", type=int, help="frames along each step's path "
                        "(.html default 8, .gif 5)")
    parser.add_argument("--units", help="the scene's length unit (mm, cm, m, inch) when it has none")
    parser.add_argument("--json", action="store_true",
                        help="print what was written as JSON: {\"written\": [{\"path\", \"kind\", \"bytes\"}]}")


def run(args, ui) -> int:
    """``sp show``: write each ``-o`` file."""
    import json
    from ..formats import load
    from ..plan import Plan
    outs = [Path(o) for o in args.output]
    for o in outs:
        if o.suffix.lower() not in SUFFIXES:
            raise VizError(f"{o}: cannot write {o.suffix or 'a file without a suffix'!r}; use .html, .png or .gif")
    asm = load(args.scene, units=args.units)
    plan = Plan.load(args.plan) if args.plan else None
    if plan is None and any(o.suffix.lower() == ".gif" for o in outs):
        raise VizError("a GIF animates a plan: give --plan PLAN (sp plan SCENE -o PLAN makes one)")
    if args.frames_per_step is not None and args.frames_per_step < 1:
        raise VizError("--frames-per-step must be at least 1")
    style = dict(labels=args.labels, boundary=args.boundary, approach=args.approach, paths=args.paths,
                 robot=not args.no_robot, color_by=args.color_by, removed=args.removed, up=args.up,
                 eye=args.eye)
    written = []
    with ui.progress() as bar:
        for o in outs:
            suf = o.suffix.lower()
            task = bar.add_task(f"writing {o.name}", total=None)
            if suf == ".html":
                fig = figure(asm, plan, step=args.step, at=args.at,
                             frames_per_step=args.frames_per_step or 8, **style)
                save_html(fig, o)
                kind = "html"
            elif suf == ".png":
                save_png(still(asm, plan, step=args.step, at=args.at, size=args.size or (900, 700),
                               **style), o)
                kind = "png"
            else:
                def tick(done, total, task=task):
                    bar.update(task, completed=done, total=total)
                animation(asm, plan, frames_per_step=args.frames_per_step or 5,
                          size=args.size or (480, 360), progress=tick, **style).save(o)
                kind = "gif"
            bar.update(task, completed=1, total=1)
            written.append({"path": str(o), "kind": kind, "bytes": o.stat().st_size})
    if args.json:
        print(json.dumps({"written": written}, indent=2))
    else:
        for w in written:
            ui.info(f"wrote {w['path']} ({w['bytes'] / 1024:.0f} KiB)")
    return 0
