"""A plan as moments: where every part is at each moment of a plan, and in what state
(:class:`Frame`, :class:`PartView`), with a caption for each step; :func:`frame_at` and
:func:`frames` are what the pictures are drawn from."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import geometry as g
from .robot import RobotView, robot_views
from .scene import along, dir_label, display_meshes
from .style import VizError

__all__ = ["PartView", "Frame", "check_plan", "frame_at", "frames"]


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


def check_plan(assembly, plan) -> None:
    if plan is None:
        return
    names = set(assembly.names)
    for k, s in enumerate(plan.steps, 1):
        unknown = [p for p in s.parts if p not in names]
        if unknown:
            raise VizError(f"step {k} of the plan moves {', '.join(unknown)}, which the scene does not "
                           f"have (is the plan for another scene? it names {plan.scene!r})")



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
    moves = [dir_label(g.unit(x)) for x in d if np.linalg.norm(x) > 0]
    if np.allclose(s.path[:, 3:], s.path[0, 3:]) and moves and len(moves) <= 6:
        how = " along " + ", ".join(moves)
    else:
        how = f" ({len(s.path)} poses{'' if np.allclose(s.path[:, 3:], s.path[0, 3:]) else ', turning'})"
    return f"step {step}/{n}: {s.action} {', '.join(s.parts)}{how} [{s.planner}]"


def frame_at(assembly, plan=None, step: int = 0, at: float = 0.5, *, robot: bool = True) -> Frame:
    """The moment ``at`` (0..1) of step ``step`` (see the module's "Steps")."""
    check_plan(assembly, plan)
    n = 0 if plan is None else len(plan.steps)
    if not 0 <= step <= n + 1:
        raise VizError(f"step must be 0..{n + 1} (0: assembled, {n + 1}: done), not {step}")
    tl = _timeline(assembly, plan)
    meshes = display_meshes(assembly)
    if step == 0 or step > n:
        pose, state = tl[0] if step == 0 else tl[-1]
        parts = tuple(PartView(nm, pose[nm], state[nm]) for nm in assembly.names)
        return Frame(step, 0.0 if step == 0 else 1.0, parts, _caption(assembly, plan, step))
    s = plan.steps[step - 1]
    pose, state = tl[step - 1]
    scale = max(meshes[p].radius for p in s.parts)
    p_at, seg, u = along(s.path, at, scale)
    moving = set(s.parts)
    parts = tuple(PartView(nm, p_at if nm in moving else pose[nm], "moving" if nm in moving else state[nm])
                  for nm in assembly.names)
    arm = None
    if robot and s.robot is not None and s.robot.get("joints"):
        arm = robot_views(assembly, plan, s, [(seg, u)])[0]
    return Frame(step, float(at), parts, _caption(assembly, plan, step), s.approach, arm,
                 key=(at == 0.0), moving=s.parts)


def frames(assembly, plan, frames_per_step: int = 8, *, robot: bool = True) -> list[Frame]:
    """Every frame of an animation of ``plan``: the assembled state, then for each step a key frame
    (``at=0``) and ``frames_per_step`` frames along its path, then the end."""
    if frames_per_step < 1:
        raise VizError("frames_per_step must be at least 1")
    check_plan(assembly, plan)
    tl = _timeline(assembly, plan)
    meshes = display_meshes(assembly)
    names = assembly.names
    out = [Frame(0, 0.0, tuple(PartView(nm, tl[0][0][nm], tl[0][1][nm]) for nm in names),
                 _caption(assembly, plan, 0))]
    n = len(plan.steps)
    for k, s in enumerate(plan.steps, 1):
        pose, state = tl[k - 1]
        moving = set(s.parts)
        scale = max(meshes[p].radius for p in s.parts)
        ats = np.linspace(0.0, 1.0, frames_per_step + 1)
        samples = [along(s.path, float(a), scale) for a in ats]
        arms = [None] * len(ats)
        if robot and s.robot is not None and s.robot.get("joints"):
            arms = robot_views(assembly, plan, s, [(seg, u) for _, seg, u in samples])
        caption = _caption(assembly, plan, k)
        for j, (a, (p_at, _, _)) in enumerate(zip(ats, samples)):
            parts = tuple(PartView(nm, p_at if nm in moving else pose[nm],
                                   "moving" if nm in moving else state[nm]) for nm in names)
            out.append(Frame(k, float(a), parts, caption, s.approach, arms[j], key=(j == 0),
                             moving=s.parts))
    out.append(Frame(n + 1, 1.0, tuple(PartView(nm, tl[-1][0][nm], tl[-1][1][nm]) for nm in names),
                     _caption(assembly, plan, n + 1)))
    return out
