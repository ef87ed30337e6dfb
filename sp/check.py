"""The independent check of a plan (``sp check``): it re-validates a plan from the scene's geometry
alone, in a fresh collision world at a finer resolution. It reads the plan's data (:mod:`sp.plan`)
and never the planner's state; :mod:`sp.oracle` is the second, exact oracle.
"""

from __future__ import annotations

import math
import os
import sys
import types
from dataclasses import dataclass

import numpy as np

from . import geometry as g
from .plan import Plan

__all__ = ["CheckReport", "check", "MAX_SEGMENT_SAMPLES", "FAR", "NoVerdict", "check_exact_within"]


@dataclass(frozen=True)
class CheckReport:
    """What :func:`check` found: ``ok`` when every step holds; one line per problem."""

    ok: bool
    problems: tuple[str, ...]
    checks: int
    resolution: float
    tolerance: float

    def __bool__(self) -> bool:
        return self.ok


MAX_SEGMENT_SAMPLES = 10 ** 7
"""The most poses :func:`check` samples along one path segment. A segment that needs more (some
thousand diagonals of the model at the check's resolution; a plan of sp's own needs a few
thousand) is reported as a problem and not sampled: checking it would take hours or forever."""

FAR = 1e6
"""How far, in units of the scene's size (its diagonal or its distance from the origin, whichever is
larger), a pose's translation may reach. A removal ends just outside the boundary (about one
diagonal away); a translation a million times farther is no motion of this scene, and nearer the
float64 range it overflows (squared lengths of 1e155 and more are infinite)."""


def _positive(x, what: str) -> float:
    """``x`` as a float when it is a positive finite number; else PlanningError."""
    from .errors import PlanningError
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = math.nan
    if isinstance(x, bool) or not (math.isfinite(v) and v > 0):
        raise PlanningError(f"check: the {what} must be a positive number, not {x!r}")
    return v


def check(assembly, plan: Plan, *, resolution: float | None = None, tolerance: float | None = None,
          robot_checker=None, on_verified=None) -> CheckReport:
    """Re-validate ``plan`` against ``assembly`` from the geometry alone.

    A fresh collision world is built (nothing of the planner's state is reused), at a resolution
    four times finer than the planner's default unless given. Checked: every step names known
    parts; each part is handled as the operation requires (a disassembly removes every part once, an
    assembly inserts every part once, a repair removes parts up to the target and puts them back in
    reverse order); removal paths start at the assembled pose and end with the part's box outside
    the boundary (insertions the reverse); the boundary encloses the model; along every path the
    moving part overlaps no present part by more than the tolerance; robot joint values, where
    present, reproduce the grasp (``robot_checker``, see :mod:`sp.robot`).

    ``tolerance`` and ``resolution``, when given, must be positive (PlanningError otherwise). A pose
    farther from the scene than :data:`FAR` times its size, or a segment that needs more than
    :data:`MAX_SEGMENT_SAMPLES` samples, is a problem of its step (which is then not swept).
    ``on_verified``, when given, is called with ``k`` each time steps ``1..k`` are found to hold
    with no problem so far (a caller interrupted during the check knows how far it got).
    """
    from .world import World

    from .mesh import Tessellation
    problems: list[str] = []
    if resolution is not None:
        resolution = _positive(resolution, "resolution")
    tol = _positive(tolerance, "tolerance") if tolerance is not None else \
        _positive(plan.tolerance, "plan's tolerance")
    diag = _model_diagonal(assembly)
    capped = tolerance is None and tol > 1e-2 * diag
    if capped:
        # a plan may not make its parts vanish by claiming a huge tolerance: check with the cap
        problems.append(f"the plan's tolerance {tol:.4g} is more than 1/100 of the model's size "
                        f"({diag:.4g}); checked with {1e-2 * diag:.4g} (give --tolerance to check "
                        "with another)")
        tol = 1e-2 * diag
    # a fresh world: its own meshes (chords twice as fine as the planner's) and 4x finer motions
    world = World(assembly, tolerance=tol, tessellation=Tessellation(chord_rel=math.inf,
                                                                     chord_abs=tol / 16),
                  resolution=resolution, resolution_scale=0.25)
    res = world.resolution
    names = set(assembly.names)
    far = FAR * max(world.bounds.diagonal, float(np.max(np.abs(np.concatenate(
        [world.bounds.lo, world.bounds.hi])))))

    def prob(msg):
        problems.append(msg)


    # the boundary must enclose the model
    if np.any(plan.boundary.lo > world.bounds.lo + 1e-9 * world.bounds.diagonal) or \
            np.any(plan.boundary.hi < world.bounds.hi - 1e-9 * world.bounds.diagonal):
        prob("boundary does not enclose the assembled model")
    boundary = plan.boundary
    world.boundary = boundary

    # who is where: for a removal the part must be present; for an insertion it must be out
    ops = plan.operation
    if ops == "assembly":
        # an assembly starts from what could not be taken apart (nothing, for a complete plan)
        present = {p for u in plan.unresolved for p in u.parts if p in names}
        world.set_present(present)
    else:
        present = set(names)
    removed_once: dict[str, int] = {}
    inserted_once: dict[str, int] = {}
    removal_order: list[str] = []
    for k, s in enumerate(plan.steps, 1):
        where = f"step {k} ({', '.join(s.parts)} {s.action})"
        unknown = [p for p in s.parts if p not in names]
        if unknown:
            prob(f"{where}: unknown part {', '.join(unknown)}")
            continue
        if ops == "disassembly" and s.action != "remove":
            prob(f"{where}: a disassembly only removes parts")
        if ops == "assembly" and s.action != "insert":
            prob(f"{where}: an assembly only inserts parts")
        path = np.asarray(s.path, dtype=float)
        # poses far outside the scene (1e300 overflows the lengths) are not swept
        reach = float(np.max(np.abs(path[:, :3]))) if np.all(np.isfinite(path)) else math.inf
        sane = reach <= far
        if not sane:
            prob(f"{where}: a pose of its path is {reach:.4g} from the origin, more than {far:.4g} "
                 f"({FAR:.0e} times the scene's size); not checked")
        ident_ok = lambda p: np.allclose(p[:3], 0, atol=1e-9 * world.bounds.diagonal) and \
            g.quat_angle(p[3:7]) < 1e-9
        if s.action == "remove":
            gone = [p for p in s.parts if p not in present]
            if gone:
                prob(f"{where}: {', '.join(gone)} is not in the assembly at this point "
                     f"({'removed twice' if any(p in removed_once for p in gone) else 'not present'})")
                continue
            if not ident_ok(path[0]):
                prob(f"{where}: the path does not start at the assembled pose")
            for p in s.parts:
                removed_once[p] = removed_once.get(p, 0) + 1
                removal_order.append(p)
        else:
            already = [p for p in s.parts if p in present]
            if already:
                prob(f"{where}: {', '.join(already)} is already in the assembly (inserted twice?)")
                continue
            if not ident_ok(path[-1]):
                prob(f"{where}: the path does not end at the assembled pose")
            for p in s.parts:
                inserted_once[p] = inserted_once.get(p, 0) + 1
        # collision along the path against the parts present during the step
        others = present - set(s.parts)
        world.set_present(others)

        def sweep_path(path, where):
            """Problems of one removal (or insertion) path of this step."""
            end = path[-1] if s.action == "remove" else path[0]
            for p in s.parts:
                if not world.outside_boundary(p, end):
                    prob(f"{where}: the path's far end leaves {p} inside the boundary")
            for p in s.parts:
                blockers = set()
                for j, (a, b) in enumerate(zip(path[:-1], path[1:]), 1):
                    if np.allclose(a[3:7], b[3:7], atol=1e-12) and g.quat_angle(a[3:7]) < 1e-12:
                        dvec = b[:3] - a[:3]
                        dist = float(np.linalg.norm(dvec))
                        if dist == 0:
                            continue
                        if np.allclose(a[:3], 0):
                            sw = world.sweep(p, dvec / dist, dist, resolution=resolution)
                            blockers |= sw.blockers
                            continue
                    # the finest resolution check_motion may use: an upper bound of its samples
                    n = world.segment_length(p, a, b) / res
                    if not n <= MAX_SEGMENT_SAMPLES:
                        prob(f"{where}: segment {j} of the path needs {n:.3g} samples at resolution "
                             f"{res:.4g} (more than {MAX_SEGMENT_SAMPLES:.0e}); not checked")
                        continue
                    mc = world.check_motion(p, a, b, collect=True, resolution=resolution)
                    blockers |= mc.blockers
                # the assembled pose itself
                if s.action == "remove":
                    blockers |= world.collisions(p, g.IDENTITY) - set()
                if blockers:
                    prob(f"{where}: {p} passes through {', '.join(sorted(blockers))}")

        if sane:
            sweep_path(path, where)
        for j, (_, alt) in enumerate(s.alternatives, 1):
            aw = f"{where}, alternative {j}"
            alt = np.asarray(alt, dtype=float)
            a_reach = float(np.max(np.abs(alt[:, :3]))) if np.all(np.isfinite(alt)) else math.inf
            if not a_reach <= far:
                prob(f"{aw}: a pose of its path is {a_reach:.4g} from the origin; not checked")
                continue
            if not ident_ok(alt[0] if s.action == "remove" else alt[-1]):
                prob(f"{aw}: the path does not {'start' if s.action == 'remove' else 'end'} at the "
                     "assembled pose")
            sweep_path(alt, aw)
        if s.action == "remove":
            present -= set(s.parts)
        else:
            present |= set(s.parts)
        if sane and s.robot is not None and robot_checker is not None:
            for msg in robot_checker(assembly, plan, s, world):
                prob(f"{where}: {msg}")
        elif sane and s.robot is not None and s.robot.get("joints") is not None:
            from .robot import check_step_robot  # noqa: F401  (imports torch only when needed)
            for msg in check_step_robot(assembly, plan, s, world):
                prob(f"{where}: {msg}")
        if on_verified is not None and not problems:
            on_verified(k)

    twice = [p for p, c in removed_once.items() if c > 1]
    if twice:
        prob(f"removed twice: {', '.join(sorted(twice))}")
    twice = [p for p, c in inserted_once.items() if c > 1]
    if twice:
        prob(f"inserted twice: {', '.join(sorted(twice))}")
    unresolved = {p for u in plan.unresolved for p in u.parts}
    if ops == "disassembly":
        missing = sorted(names - set(removed_once) - unresolved)
        if missing:
            prob(f"not removed and not reported unresolved: {', '.join(missing)}")
        if plan.complete and (unresolved or len(set(removed_once)) < len(names)):
            prob("plan says complete but not every part was removed")
    elif ops == "assembly":
        missing = sorted(names - set(inserted_once) - unresolved)
        if missing:
            prob(f"not inserted and not reported unresolved: {', '.join(missing)}")
        if plan.complete and (unresolved or len(set(inserted_once)) < len(names)):
            prob("plan says complete but not every part was inserted")
    else:
        targets = plan.target if isinstance(plan.target, tuple) else (plan.target,)
        targets = tuple(t for t in targets if t is not None)
        if not targets:
            prob("a repair plan needs a target")
        for t in targets:
            if t not in names:
                prob(f"repair target {t} is not a part")
            elif plan.complete and t not in removed_once:
                prob(f"repair target {t} is never removed")
        if plan.complete:
            out_now = sorted(names - present)
            if out_now:
                prob(f"repair leaves parts out of the assembly: {', '.join(out_now)}")
            ins = [s for s in plan.steps if s.action == "insert"]
            rem = [s for s in plan.steps if s.action == "remove"]
            if [s.parts for s in ins] != [s.parts for s in reversed(rem)]:
                prob("repair does not put the parts back in the reverse order of removal")
            first_insert = next((k for k, s in enumerate(plan.steps) if s.action == "insert"),
                                len(plan.steps))
            if any(s.action == "remove" for s in plan.steps[first_insert:]):
                prob("repair removes a part after it started putting parts back")
    return CheckReport(not problems, tuple(problems), world.counters.checks, res, tol)


def _model_diagonal(assembly) -> float:
    boxes = [g.part_envelope(p) for p in assembly.parts]
    b = boxes[0]
    for o in boxes[1:]:
        b = b.union(o)
    return b.diagonal


@dataclass(frozen=True)
class NoVerdict:
    """The exact oracle ran out of its seconds: how far it got (no overlap beyond the rule was
    found before that; it proves nothing about the rest)."""

    seconds: float
    step: int | None
    """1-based step it was in (None: before the first report of progress)."""
    segment: int | None
    poses: int

    def line(self) -> str:
        where = (f"stopped in step {self.step}, segment {self.segment}, after {self.poses} poses sampled"
                 if self.step is not None else "stopped before it finished its first segment")
        return (f"exact: no verdict within {self.seconds:g} s: {where}, with no overlap beyond the rule "
                "found before it")


def _exact_child(wr, assembly, plan, options) -> None:  # pragma: no cover - runs in the child
    from .errors import PlanningError
    from .oracle import check_exact
    try:
        wr.send(("ok", check_exact(assembly, plan, progress=lambda k, j, n: wr.send(("at", (k, j, n))), **options)))
    except BaseException as e:  # noqa: BLE001 - sent to the parent, which raises it
        wr.send(("error", f"{e}" if isinstance(e, PlanningError) else f"{type(e).__name__}: {e}"))
    finally:
        # what was sent is in the pipe; no interpreter shutdown (nanobind's "leaked" lines)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)


def check_exact_within(assembly, plan: Plan, seconds: float, **options):
    """:func:`sp.oracle.check_exact` in a child process given ``seconds``: its
    :class:`~sp.oracle.OracleReport`, or a :class:`NoVerdict` that says where it was when the time
    was up (one exact intersection can take seconds, so the child is stopped, not asked to stop).
    An error in the child is raised here as a :class:`~sp.errors.PlanningError`. The child is
    spawned, not forked: manifold3d's thread pool does not survive a fork (a child forked from a
    process that had used it intersected on one core, the interfering thread's check taking more
    than 900 s against 647 s), and the assembly and plan are sent to it pickled."""
    import multiprocessing as mp
    import time

    from .errors import PlanningError
    seconds = _positive(seconds, "exact oracle's time limit")
    ctx = mp.get_context("spawn")
    rd, wr = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_exact_child, args=(wr, assembly, plan, options), daemon=True)
    proc.start()
    wr.close()
    deadline = time.monotonic() + seconds
    at, out = (None, None, 0), None
    try:
        while out is None:
            left = deadline - time.monotonic()
            if left <= 0 or not rd.poll(left):
                break
            kind, val = rd.recv()
            if kind == "at":
                at = val
            else:
                out = (kind, val)
    except EOFError:
        out = ("error", f"the exact check's process ended with code {proc.exitcode}")
    finally:
        if proc.is_alive() and out is None:
            proc.kill()
        proc.join()
        rd.close()
    if out is None:
        return NoVerdict(seconds, *at)
    if out[0] == "error":
        raise PlanningError(f"exact check: {out[1]}")
    return out[1]


class _CallableModule(types.ModuleType):
    """``sp.check`` is this module and, called, its :func:`check` (``sp.check(asm, plan)``)."""

    def __call__(self, assembly, plan, **options):
        return check(assembly, plan, **options)


sys.modules[__name__].__class__ = _CallableModule
