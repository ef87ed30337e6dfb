"""The sequence search: which part next, along what, with which planner.

Disassembly follows the seed's procedure. Choose an approach direction (the one shared by the most
principal axes; later, the one along which the most parts can leave), find the visible parts from
it, frontmost first, and try to remove them toward the robot; a failed try records its blockers
(previous experience) so that the part is not tried again until they have left. When one face is
exhausted, turn to the next best direction. When no straight move frees any part, costlier
planners (axis-path, OMPL) are tried in order of cost; when none frees a single part, groups of
parts that can only leave together are found (sink components of the blocking graph) and moved as
one rigid body or reported. Removal is monotone (a part that can leave now can leave after others
have left), so the search is about the *quality* of the order, in this priority: feasibility, few
changes of approach direction, visible and frontmost parts first, short paths.

An assembly is the disassembly reversed. A repair removes only what must go to free the target(s)
and puts it all back.

This module receives planner objects (found through the ``sp.planners`` entry points) and never
imports the ``planners`` package.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import geometry as g
from . import heuristics as h
from .errors import PlanInterrupted, PlanningError
from .model import Assembly
from .plan import Plan, Step, Unresolved
from .query import (DEFAULT_CHAIN, DEFAULT_PLAN_TIME_LIMIT, DEFAULT_QUERY_TIME_LIMIT, SAMPLING_COST,
                    RemovalQuery, RemovalResult, Status, load_planners)

__all__ = ["plan", "PlanOptions", "Event", "MESH_TOLERANCE_STEPS"]

log = logging.getLogger("sp")

#: For an assembly with mesh parts and no ``tolerance`` given: the contact tolerances tried in
#: turn, as multiples of the default (1e-4 of the model's diagonal), while parts are left "not
#: found". Meshes carry no exact geometry: tessellated contacts and zero-clearance fits (a ring
#: on a rod, a pin in its bore) often pass only with some slack. The largest, 3.2e-3 of the
#: diagonal, stays well below ``sp check``'s cap of 1/100. The plan states the tolerance it is
#: valid at; the steps found at a finer one are valid there too (coarser erosion only shrinks the
#: parts). Each step gets an equal share of the part budget.
MESH_TOLERANCE_STEPS = (1.0, 8.0, 32.0)


@dataclass(frozen=True)
class Event:
    """Progress of the search, for front ends: ``kind`` is ``"start"`` (``total`` parts),
    ``"approach"``, ``"try"``, ``"step"``, ``"unresolved"`` or ``"done"``."""

    kind: str
    part: str | tuple[str, ...] | None = None
    planner: str | None = None
    direction: np.ndarray | None = None
    done: int = 0
    total: int = 0
    query_left: float | None = None
    """For ``"try"``: the seconds this try may take (the part's budget left, or less)."""
    plan_left: float | None = None
    """Seconds left of the plan's budget (None: no limit)."""


@dataclass(frozen=True)
class PlanOptions:
    """Options of :func:`plan` (every field is a keyword argument of :func:`plan`)."""

    operation: str = "disassembly"
    """``"disassembly"``, ``"assembly"`` or ``"repair"``."""
    target: str | tuple[str, ...] | None = None
    """For a repair: the part(s) to replace."""
    planners: tuple[str, ...] = DEFAULT_CHAIN
    """The planner chain, cheapest first (names from the ``sp.planners`` entry points)."""
    planner_settings: dict = field(default_factory=dict)
    time_limit: float | None = DEFAULT_PLAN_TIME_LIMIT
    """Seconds for the whole plan (``sp plan --plan-time-limit``); None: no limit on the plan."""
    query_time_limit: float = DEFAULT_QUERY_TIME_LIMIT
    """Seconds each part query may take, all planners together (``sp plan --time-limit``): the
    budget of one part with the present parts fixed; it starts again when a part leaves."""
    paths: int = 1
    """Removal paths kept per step (``sp plan --paths K``): the one taken and up to ``K - 1``
    alternatives with distinct exits (:meth:`_Search.alternatives`), for a robot that cannot reach
    the first."""
    first_slice: float = 10.0
    """Seconds of a sampling planner's (OMPL's) first run on a part; each later round doubles it,
    within the part's budget (iterative deepening, see :meth:`_Search.costly_step`)."""
    tolerance: float | None = None
    seed: int = 0
    use_experience: bool = True
    """Previous experience (a baseline turns it off: every candidate is retried in every pass)."""
    broadphase: bool = True
    robot: object | None = None
    """A :class:`sp.robot.ReachChecker` to require robot reach for every move, or None."""
    scene: str | None = None
    check: bool = False
    """Re-validate the plan with :func:`sp.plan.check` before returning it; a plan that fails is an
    error (the CLI turns this on)."""
    reproducible: bool = False
    """Leave measurements out of ``stats`` (times written as 0.0 and the collision-check counters
    as 0, with ``"reproducible": true``) so that the same scene, options and seed give the same plan
    file byte for byte. The counters are measurements where a sampling planner's stage ends on its
    share of the time: how much it checked by then depends on the machine."""


def plan(assembly: Assembly, *, progress=None, planner_objects=None, **options) -> Plan:
    """Plan a disassembly, assembly or repair of ``assembly``.

    Keyword options are the fields of :class:`PlanOptions`. ``progress`` is called with an
    :class:`Event` as the search goes. ``planner_objects`` may give planner instances directly
    (otherwise they are loaded by name from the ``sp.planners`` entry points).
    """
    try:
        opts = PlanOptions(**options)
    except TypeError as e:
        raise PlanningError(f"unknown plan option: {e}") from None
    if opts.operation not in ("disassembly", "assembly", "repair"):
        raise PlanningError(f"operation must be disassembly, assembly or repair, not {opts.operation!r}")
    targets: tuple[str, ...] = ()
    if opts.operation == "repair":
        if opts.target is None:
            raise PlanningError("a repair needs a target part (--target PART)")
        targets = (opts.target,) if isinstance(opts.target, str) else tuple(opts.target)
        unknown = [t for t in targets if t not in assembly.names]
        if unknown:
            raise PlanningError(f"unknown target part {', '.join(unknown)}; parts are "
                                f"{', '.join(assembly.names)}")
    elif opts.target is not None:
        raise PlanningError("--target is only for --op repair")
    if opts.time_limit is not None and not opts.time_limit > 0:
        raise PlanningError("time limit must be positive")
    if not (isinstance(opts.paths, int) and not isinstance(opts.paths, bool) and 1 <= opts.paths <= 32):
        raise PlanningError(f"paths must be a whole number from 1 to 32, not {opts.paths!r}")
    for what, v in (("query time limit", opts.query_time_limit), ("first slice", opts.first_slice)):
        if not (isinstance(v, (int, float)) and v > 0):
            raise PlanningError(f"{what} must be positive")
    planners = list(planner_objects) if planner_objects is not None else \
        load_planners(opts.planners, opts.planner_settings)
    if not planners:
        raise PlanningError("no planner in the chain")
    planners.sort(key=lambda p: p.cost)
    from .world import World

    def world_at(tolerance):
        try:
            w = World(assembly, tolerance=tolerance, broadphase=opts.broadphase)
        except ValueError as e:
            raise PlanningError(str(e)) from None
        gross = w.gross_overlap_message()
        if gross:
            where = f"{opts.scene}: " if opts.scene else ""
            raise PlanningError(where + gross)
        return w

    world = world_at(opts.tolerance)
    # meshes carry no exact geometry: with no tolerance given, a part not found at the default is
    # tried again at coarser ones (MESH_TOLERANCE_STEPS), each with its share of the part budget
    ladder = [world.tolerance]
    if opts.tolerance is None and opts.operation != "repair" and any(p.mesh is not None for p in assembly.parts):
        ladder = [world.tolerance * f for f in MESH_TOLERANCE_STEPS]
    from dataclasses import replace as _replace
    rung_opts = _replace(opts, query_time_limit=opts.query_time_limit / len(ladder)) if len(ladder) > 1 else opts
    s = _Search(assembly, rung_opts, planners, world, progress)
    s.last_rung = len(ladder) == 1
    try:
        result = s.run(targets)
        for k, tol in enumerate(ladder[1:], 2):
            if result.complete or s.timed_out or s.time_up() or \
                    not any(u.reason == "not-found" for u in result.unresolved):
                break
            log.warning("%s: %d part%s not found at tolerance %.3g; trying again at %.3g (the plan is "
                        "valid at the tolerance it states)", opts.scene or "the scene", len(result.unresolved),
                        "s" if len(result.unresolved) != 1 else "", s.world.tolerance, tol)
            s = _Search(assembly, rung_opts, planners, world_at(tol), progress, carry=s)
            s.last_rung = k == len(ladder)
            result = s.run(targets)
    except KeyboardInterrupt:
        partial = s.partial()
        if opts.check:
            _self_check(assembly, partial, s.tried)
        raise PlanInterrupted(partial) from None
    if opts.check:
        _self_check(assembly, result, s.tried)
    return result


def _self_check(assembly, result: Plan, tried: dict | None = None) -> None:
    """Check ``result`` independently (:func:`sp.plan.check`); a plan that fails is a
    PlanningError. A Ctrl-C during the check raises PlanInterrupted with the part of the plan that
    the check had verified (:func:`_verified_part`), so that what is written still passes
    ``sp check``."""
    from .plan import check
    verified = [0]

    def on_verified(k: int) -> None:
        verified[0] = k

    try:
        rep = check(assembly, result, on_verified=on_verified)
    except KeyboardInterrupt:
        raise PlanInterrupted(_verified_part(assembly, result, verified[0], tried or {})) from None
    if not rep.ok:
        raise PlanningError("the plan failed its own independent check; it was not written:\n  "
                            + "\n  ".join(rep.problems))


def _verified_part(assembly, result: Plan, k: int, tried: dict) -> Plan:
    """The part of ``result`` whose first ``k`` steps :func:`sp.plan.check` verified, as a plan
    marked incomplete, the parts it no longer handles unresolved (``"timeout"``, as after any
    interruption).

    A disassembly keeps its first ``k`` steps and a repair the removals among them (a partial
    repair puts nothing back, as :meth:`_Search.partial` does). An assembly keeps its steps only
    when all were verified: its check inserts parts from the core outwards, and a partial assembly
    (plan-format.md, ``sp check``) starts from its unresolved parts, all present, so no shorter
    prefix of it can be written. With every step verified, the plan is kept whole (the check was
    interrupted in its last, bookkeeping part)."""
    from dataclasses import replace
    steps = tuple(result.steps)
    if k >= len(steps):
        return replace(result, complete=False)
    if result.operation == "disassembly":
        keep = steps[:k]
    elif result.operation == "repair":
        keep = tuple(st for st in steps[:k] if st.action == "remove")
    else:
        keep = ()
    handled = {p for st in keep for p in st.parts}
    unresolved = [u for u in result.unresolved if not handled & set(u.parts)]
    listed = {p for u in unresolved for p in u.parts}
    unresolved += [Unresolved((p,), "timeout", (), tuple(tried.get(p, ())))
                   for p in assembly.names if p not in handled and p not in listed]
    return replace(result, steps=keep, unresolved=tuple(unresolved), complete=False)


class _Search:
    def __init__(self, asm: Assembly, opts: PlanOptions, planners: list, world, progress, carry=None):
        """``carry``: an earlier search of the same plan, at a finer tolerance, whose steps (valid
        here too: a coarser tolerance erodes the parts further), clock, counters and records this
        one continues from."""
        self.asm = asm
        self.opts = opts
        self.world = world
        self.progress = progress or (lambda e: None)
        self.planners = planners
        self.straight = next((p for p in planners if p.name == "straight"), None)
        self.costly = [p for p in planners if p.name != "straight"]
        self.names = asm.names
        self.t0 = time.monotonic() if carry is None else carry.t0
        self.deadline = None if opts.time_limit is None else self.t0 + opts.time_limit
        self.exp = h.Experience(enabled=opts.use_experience)
        self.axes = {p.name: h.principal_axes(p) for p in asm.parts}
        self.dirs = {n: self._signed(ax) for n, ax in self.axes.items()}
        self._vis: dict[tuple, h.VisibilityIndex] = {}
        self.approaches = self._approach_candidates()
        # part attributes as knowledge: a fastener's parts stay until it has left
        self.held_by: dict[str, list[str]] = {}
        for f, held in h.fastened(asm).items():
            for p in held:
                self.held_by.setdefault(p, []).append(f)
        self.steps: list[Step] = []
        self.per_part: dict[str, dict] = {}
        self.calls: dict[str, int] = {}
        # the planners' work per part over the whole plan (for the unresolved entries), and the
        # seconds spent on each part since the last part left (its query's budget)
        self.work: dict[str, dict] = {n: {"seconds": 0.0, "checks": 0, "planners": []} for n in self.names}
        self.spent: dict[str, float] = {n: 0.0 for n in self.names}
        self.last: dict[tuple, tuple[RemovalResult, float]] = {}  # (answer, seconds it was given)
        self.free: dict[tuple, RemovalResult] = {}
        self.tried: dict[str, list[str]] = {n: [] for n in self.names}
        self.changes = 0
        self.timed_out = False
        self.present_view = _PresentView(world)
        self.tolerances = [world.tolerance]
        self.last_rung = True
        """False while a coarser tolerance is still to be tried (:func:`plan`'s ladder)."""
        if carry is not None:
            self.tolerances = carry.tolerances + [world.tolerance]
            self.steps = list(carry.steps)
            self.calls, self.per_part, self.work, self.tried = carry.calls, carry.per_part, carry.work, carry.tried
            self.changes = carry.changes
            import dataclasses
            world.counters = dataclasses.replace(carry.world.counters)
            for st in self.steps:
                for p in st.parts:
                    world.remove(p)

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _signed(axes) -> list[np.ndarray]:
        out = []
        for a in axes:
            out.extend([np.asarray(a, dtype=float), -np.asarray(a, dtype=float) + 0.0])
        return out

    def _approach_candidates(self) -> list[np.ndarray]:
        """Approach directions, best first: the seed's ranking (at most 16), the world axes (the
        seed's envelope axes), and every part's first principal axis both ways, so that each part is
        tried at least along its own axis."""
        scored = h.approach_directions(self.asm, axes=self.axes, vis=self.vis_index)
        out: list[np.ndarray] = []

        def add(d):
            if all(float(np.dot(d, x)) < 1 - 1e-9 for x in out):
                out.append(np.asarray(d, dtype=float) + 0.0)

        for sc in scored[:16]:
            add(sc.direction)
        for k in range(3):
            for sgn in (1.0, -1.0):
                e = np.zeros(3)
                e[k] = sgn
                add(e)
        for n in self.names:
            if self.axes[n]:
                add(self.axes[n][0])
                add(-self.axes[n][0])
        return out

    # ------------------------------------------------------------------ helpers

    def present_list(self) -> list[str]:
        mask = self.world.present_mask
        return [n for n, on in zip(self.names, mask) if on]

    def vis_index(self, d) -> h.VisibilityIndex:
        key = h.direction_key(d)
        vi = self._vis.get(key)
        if vi is None:
            vi = self._vis[key] = h.VisibilityIndex(self.asm, d)
        return vi

    def time_up(self) -> bool:
        return self.deadline is not None and time.monotonic() > self.deadline

    def plan_left(self) -> float | None:
        return None if self.deadline is None else max(0.0, self.deadline - time.monotonic())

    def query_left(self, part) -> float:
        """Seconds left of ``part``'s query budget (all planners together, since a part last left)."""
        if not isinstance(part, str):
            return self.opts.query_time_limit
        return max(0.0, self.opts.query_time_limit - self.spent[part])

    def query(self, part, directions, approach=None, time_limit: float | None = None) -> RemovalQuery:
        tl = self.query_left(part) if time_limit is None else time_limit
        if self.opts.time_limit is not None:
            tl = min(tl, self.opts.time_limit)
        return RemovalQuery(part, self.world, tuple(directions), approach, tl, self.opts.seed,
                            self.deadline)

    def _account(self, part, r: RemovalResult) -> None:
        self.calls[r.planner] = self.calls.get(r.planner, 0) + 1
        keyp = part if isinstance(part, str) else "+".join(part)
        rec = self.per_part.setdefault(keyp, {"planner": None, "seconds": 0.0, "tries": 0})
        rec["seconds"] += r.seconds
        rec["tries"] += 1
        for p in ((part,) if isinstance(part, str) else part):
            w = self.work[p]
            w["seconds"] += r.seconds
            w["checks"] += int(r.checks)
            if r.planner not in w["planners"]:
                w["planners"].append(r.planner)
            self.spent[p] += r.seconds
        if isinstance(part, str):
            self.tried[part].extend(t for t in r.tried if t not in self.tried[part])

    def holders(self, part: str) -> list[str]:
        """The fasteners still in place that hold ``part``."""
        return [f for f in self.held_by.get(part, ()) if f in self.present_view]

    def try_straight(self, part: str, d: np.ndarray, *, geometry_only: bool = False
                     ) -> RemovalResult | None:
        """A straight try along ``d``, or None when experience says it cannot succeed yet. A part
        held by a fastener is blocked by it (no sweep) unless ``geometry_only``."""
        if self.straight is None:
            return None
        if not geometry_only:
            held = self.holders(part)
            if held:
                # held by a fastener that is still in place (a constraint: threads): no sweep
                # until it has left; the report says so
                label = f"straight: held by {', '.join(held)}"
                if label not in self.tried[part]:
                    self.tried[part].append(label)
                return RemovalResult(Status.BLOCKED, "straight", blockers=frozenset(held),
                                     complete=True, tried=(label,))
        key = (part, "straight", h.direction_key(d))
        hit = self.free.get(key)
        if hit is not None:
            return hit
        if not self.exp.may_succeed(key, self.present_view):
            return None
        self.progress(Event("try", part, "straight", d, query_left=self.query_left(part),
                            plan_left=self.plan_left()))
        r = self.straight.plan(self.query(part, (d,), d))
        self._account(part, r)
        if r.found:
            self.free[key] = r
        elif r.status is Status.BLOCKED or r.status is Status.INVALID_START:
            self.exp.record(key, r.blockers, r.complete)
        return r

    def remove(self, part, r: RemovalResult, approach) -> None:
        parts = (part,) if isinstance(part, str) else tuple(part)
        alternatives = self.alternatives(part, r, approach) if self.opts.paths > 1 else ()
        step = Step(part, "remove", np.asarray(r.path, dtype=float), r.planner,
                    None if approach is None else np.asarray(approach, dtype=float),
                    alternatives=alternatives)
        if self.opts.robot is not None:
            step = self.opts.robot.attach(step, self.world)
        self.steps.append(step)
        keyp = part if isinstance(part, str) else "+".join(part)
        rec = self.per_part.setdefault(keyp, {"planner": None, "seconds": 0.0, "tries": 0})
        rec["planner"] = r.planner
        for p in parts:
            self.world.remove(p)
            self.exp.part_left()
            self.exp.forget(p)
        # the others' queries have changed (fewer parts present): their budgets start again
        for n in self.spent:
            self.spent[n] = 0.0
        self.last.clear()
        self.progress(Event("step", part, r.planner, approach, done=len(self.names) -
                            int(self.world.present_mask.sum()), total=len(self.names),
                            plan_left=self.plan_left()))

    @staticmethod
    def run_planner(planner, query: RemovalQuery) -> RemovalResult:
        """``planner.plan(query)``; a planner that fails with an error (a bug: planners answer,
        they do not raise) costs that try, not the plan: the error is logged and the try counts as
        blocked, with the error in its ``tried`` label."""
        t0 = time.perf_counter()
        try:
            return planner.plan(query)
        except (MemoryError, RecursionError, ArithmeticError, ValueError, TypeError, IndexError,
                KeyError, AttributeError, RuntimeError, AssertionError) as e:
            log.warning("planner %s failed on %s: %s: %s (the try counts as blocked; please report it)",
                        planner.name, query.part, type(e).__name__, e)
            log.debug("planner failure", exc_info=True)
            return RemovalResult(Status.BLOCKED, planner.name, seconds=time.perf_counter() - t0,
                                 tried=(f"{planner.name} (failed: {type(e).__name__})",))

    def alternatives(self, part, r: RemovalResult, approach) -> tuple[tuple[str, np.ndarray], ...]:
        """Up to ``paths - 1`` other removals of ``part`` with the present parts as they are: the
        straight moves free along its axes and the approach directions, and, for a part that only a
        costlier planner freed, what the other costly planners find (each given one first-round
        slice); kept when their exit direction is more
        than 30 degrees from every exit kept before, shortest first (the length any point of the
        part travels, :meth:`World.segment_length` summed)."""
        if not isinstance(part, str):
            return ()
        found: list[RemovalResult] = []
        dirs = list(self.dirs[part])
        for d in self.approaches:
            if all(h.direction_key(d) != h.direction_key(x) for x in dirs):
                dirs.append(d)
        for d in dirs:
            if self.time_up():
                break
            got = self.try_straight(part, d)
            if got is not None and got.found:
                found.append(got)
        slice0 = min(self.opts.first_slice, self.opts.query_time_limit / max(1, len(self.costly)))
        for planner in self.costly if r.planner != "straight" else ():
            if planner.name == r.planner or self.time_up():
                continue
            got = self.run_planner(planner, self.query(part, [approach, *self.dirs[part]] if approach is not None
                                                       else self.dirs[part], approach, time_limit=slice0))
            self._account(part, got)
            if got.found:
                found.append(got)

        def exit_of(res):
            path = np.asarray(res.path, dtype=float)
            return g.unit(path[-1, :3] - path[-2, :3]) if np.linalg.norm(path[-1, :3] - path[-2, :3]) > 0 \
                else np.zeros(3)

        def length(res):
            path = np.asarray(res.path, dtype=float)
            return sum(self.world.segment_length(part, a, b) for a, b in zip(path[:-1], path[1:]))

        kept = [exit_of(r)]
        out = []
        for got in sorted(found, key=length):
            e = exit_of(got)
            if all(float(np.dot(e, k)) < math.cos(math.radians(30)) for k in kept):
                kept.append(e)
                out.append((got.planner, np.asarray(got.path, dtype=float)))
            if len(out) >= self.opts.paths - 1:
                break
        return tuple(out)

    def reach_ok(self, part, r: RemovalResult) -> bool:
        """Whether the robot (when one is asked for) can do this move."""
        if self.opts.robot is None:
            return True
        res = self.opts.robot.reach(part, r.path, r.direction, self.world)
        ok, why = res.ok, res.reason
        if not ok:
            key = (part, "reach", h.direction_key(r.direction if r.direction is not None else (1, 0, 0)))
            # the parts the tool or the arm ran into: worth a new try once one of them has left
            self.exp.record(key, res.blockers, False, reason="unreachable")
            self.unreachable.setdefault(part, []).append(why)
        elif part in getattr(self, "unreachable", {}):
            del self.unreachable[part]
        return ok

    # ------------------------------------------------------------------ disassembly

    def reach_failed(self, part, d) -> bool:
        """Whether the robot could not do this move and nothing has left since it was tried."""
        key = (part, "reach", h.direction_key(d))
        return key in self.exp.failures and not self.exp.may_succeed(key, self.present_view)

    def free_parts(self, d, parts) -> list[str]:
        out = []
        for p in parts:
            r = self.try_straight(p, d)
            if r is not None and r.found and not self.reach_failed(p, d):
                out.append(p)
        return out

    def disassemble(self, stop_when_removed: frozenset[str] = frozenset()) -> list[Unresolved]:
        """Remove parts until none is left (or every part of ``stop_when_removed`` has left)."""
        self.unreachable: dict[str, list[str]] = {}
        approach = None
        exhausted: set[tuple] = set()
        self.progress(Event("start", total=len(self.names)))
        while True:
            present = self.present_list()
            if not present or (stop_when_removed and not (stop_when_removed & set(present))):
                return []
            if self.time_up():
                self.timed_out = True
                break
            if approach is not None and self.phase(approach, present):
                continue
            if self.time_up():
                self.timed_out = True
                break
            if approach is not None:
                exhausted.add(h.direction_key(approach))
            nxt = self.choose_approach(present, approach)
            if self.time_up():
                self.timed_out = True
                break
            if nxt is not None:
                if approach is not None:
                    self.changes += 1
                approach = nxt
                self.progress(Event("approach", direction=approach))
                continue
            # a part may leave straight along one of its own axes that is no approach candidate
            own = self.own_axis_step(present)
            if own is not None:
                if approach is not None:
                    self.changes += 1
                approach = own
                continue
            # no straight move frees any part: costlier planners, then groups
            if self.costly_step(present, approach):
                approach = self.steps[-1].approach if self.steps[-1].approach is not None else approach
                continue
            if self.time_up():
                self.timed_out = True
                break
            if self.group_step(present):
                continue
            if self.time_up():
                self.timed_out = True
            break
        return self.unresolved(self.present_list(), stop_when_removed)

    def visible_order(self, d, present) -> list[str]:
        return [v.part for v in self.vis_index(d).order(self.world.present_mask)]

    def phase(self, d, present) -> bool:
        """Remove the part that comes first in the visibility order from ``d`` (visible parts
        frontmost first, then hidden ones) among those that can leave along ``d``.

        The same choice as scanning the whole visibility list, but only the parts that can leave
        are tested for visibility."""
        vi = self.vis_index(d)
        mask = self.world.present_mask
        order = sorted(present, key=lambda p: -vi.front[p])  # stable: ties keep the assembly order
        hidden = []
        for p in order:
            if self.time_up():
                return False
            r = self.try_straight(p, d)
            if r is None or not r.found or self.reach_failed(p, d):
                continue
            if vi.visible_area(p, mask) > 0:
                if self.reach_ok(p, r):
                    self.remove(p, r, d)
                    return True
            else:
                hidden.append((p, r))
        for p, r in hidden:
            if self.reach_ok(p, r):
                self.remove(p, r, d)
                return True
        return False

    def choose_approach(self, present, current) -> np.ndarray | None:
        """The direction along which the most present parts can leave now (fewest future turns),
        ties broken by the seed's principal-axis ranking; None when no part can leave straight."""
        mask = self.world.present_mask
        for visible_only in (True, False):
            best, best_n = None, 0
            for d in self.approaches:
                if current is not None and h.direction_key(d) == h.direction_key(current):
                    continue
                if self.time_up():
                    return None
                cands = present
                if visible_only:
                    # the seed's candidates: the parts visible from d
                    vi = self.vis_index(d)
                    cands = [p for p in present if vi.visible_area(p, mask) > 0]
                n = len(self.free_parts(d, cands))
                if n > best_n:
                    best, best_n = d, n
            if best is not None:
                return best
        return None

    def own_axis_step(self, present) -> np.ndarray | None:
        """Remove a part along one of its own principal axes (both ways) when no approach
        candidate frees any part; that direction becomes an approach candidate."""
        known = {h.direction_key(d) for d in self.approaches}
        for p in present:
            for d in self.dirs[p]:
                if h.direction_key(d) in known or self.time_up():
                    continue
                r = self.try_straight(p, d)
                if r is not None and r.found and not self.reach_failed(p, d) and self.reach_ok(p, r):
                    self.approaches.append(np.asarray(d, dtype=float) + 0.0)
                    self.remove(p, r, d)
                    return d
        return None

    def costly_step(self, present, approach) -> bool:
        """The costlier planners, until one removes a part: iterative deepening over planners and
        parts.

        Round 0 runs every costlier planner, cheapest first, on every part (visible parts first),
        each as experience allows and with :attr:`PlanOptions.first_slice` seconds at most, and at
        most its share of the part's budget (so that no planner eats a part's whole budget before
        the others have run; each runs at least once, with a quarter of that share where the
        ones before it overran the budget). Each later round
        gives every run that used all the time it was given (a sampling planner that found
        nothing yet, a search cut short) another run with twice as much, on the parts still
        left, the parts with the fewest blockers met first and on each part the sampling planners
        first, until every part's query budget
        (``query_time_limit``) or the plan's is spent. A planner that answered within its time
        answers once per set of present parts: more time would not change its answer.

        With two parts left, removing either is the same relative motion (the other held still):
        the first spends its whole budget, every round, before the second gets its turn, and the
        second gets only the deterministic planners, and only at the last tolerance of
        :func:`plan`'s ladder (the cheap planners' failures on the second would only delay the
        costly one that frees the first, or the coarser tolerance)."""
        order = self.visible_order(approach, present) if approach is not None else list(present)
        if len(order) == 2:
            # the first part's whole budget first, then the second's deterministic planners
            first = [(planner, order[0]) for planner in self.costly]
            second = [(planner, order[1]) for planner in self.costly if planner.cost < SAMPLING_COST]
            if self._deepen(first, order, present, approach):
                return True
            # at a tolerance with a coarser one still to come, the coarser one is the better use of
            # the time than the same relative motion seen from the other part
            return self.last_rung and not self.time_up() and self._deepen(second, order, present, approach)
        return self._deepen([(planner, p) for planner in self.costly for p in order], order, present,
                            approach)

    def _deepen(self, tries, order, present, approach) -> bool:
        """The rounds of :meth:`costly_step` over ``tries`` ((planner, part) pairs, in order)."""
        # the first round's slice: every planner gets its turn even on a small budget
        slice0 = min(self.opts.first_slice, self.opts.query_time_limit / max(1, len(self.costly)))
        rnd = 0
        while True:
            ran = False
            if rnd > 0:
                met = {p: len(self._blockers_of(p, frozenset(present))) for p in order}
                # the sampling planners first (more time helps them most), then the rest by cost
                tries = sorted(tries, key=lambda t: (met[t[1]], t[0].cost < SAMPLING_COST))
            for planner, p in tries:
                if self.time_up():
                    return False
                left = self.query_left(p)
                if left <= 1e-3 and rnd > 0:
                    continue
                key = (p, planner.name)
                if rnd == 0:
                    if not self.exp.may_succeed(key, self.present_view):
                        continue
                else:
                    prev, prev_given = self.last.get(key, (None, math.inf))
                    # only what ran out of the time it was given is given more
                    if prev is None or prev.status is not Status.TIMEOUT or prev.seconds < 0.8 * prev_given:
                        continue
                given = min(left, slice0 * (2 ** rnd))
                if rnd == 0:
                    # every planner runs once, even where the ones before it overran the budget
                    given = max(given, 0.25 * slice0)
                dirs = list(self.dirs[p])
                if approach is not None:
                    dirs.insert(0, approach)
                self.progress(Event("try", p, planner.name, query_left=given, plan_left=self.plan_left()))
                r = self.run_planner(planner, self.query(p, dirs, approach, time_limit=given))
                self._account(p, r)
                ran = True
                if r.found and self.reach_ok(p, r):
                    self.remove(p, r, r.direction if r.direction is not None else approach)
                    return True
                self.last[key] = (r, given)
                self.exp.record(key, r.blockers, r.complete,
                                reason="timeout" if r.status is Status.TIMEOUT else "blocked")
            if not ran:
                return False
            rnd += 1

    def blocking_graph(self, d, present) -> dict[str, frozenset[str]]:
        out = {}
        ps = frozenset(present)
        for p in present:
            r = self.try_straight(p, d)
            key = (p, "straight", h.direction_key(d))
            out[p] = frozenset() if (r is not None and r.found) else (self.exp.blockers(key) & ps)
        return out

    def group_step(self, present) -> bool:
        """Parts that can only leave together: a sink component of the blocking graph along some
        direction leaves as one rigid body (when other parts remain) and is reported inseparable."""
        if self.straight is None or len(present) < 2:
            return False
        for d in self.approaches:
            if self.time_up():
                return False
            graph = self.blocking_graph(d, present)
            for comp in _sink_components(graph, present):
                if len(comp) < 2 or len(comp) == len(present):
                    continue
                group = tuple(p for p in present if p in comp)
                r = self.straight.plan(self.query(group, (d,), d))
                self._account(group, r)
                if r.found and self.reach_ok(group, r):
                    self.remove(group, r, d)
                    self.groups.append(group)
                    return True
        return False

    def entry(self, parts, reason: str, blocked_by=(), cycle=()) -> Unresolved:
        """An unresolved entry with what was tried on its parts: the labels of the tries, the
        planners that ran, their seconds and collision checks."""
        parts = tuple(parts)
        tried = tuple(dict.fromkeys(t for p in parts for t in self.tried[p]))
        planners = tuple(dict.fromkeys(n for p in parts for n in self.work[p]["planners"]))
        seconds = 0.0 if self.opts.reproducible else sum(self.work[p]["seconds"] for p in parts)
        checks = 0 if self.opts.reproducible else sum(self.work[p]["checks"] for p in parts)
        return Unresolved(parts, reason, tuple(blocked_by), tried, planners, round(seconds, 6), checks,
                          tuple(cycle))

    def unresolved(self, present, stop_when_removed) -> list[Unresolved]:
        """What is left, and why (plan-format.md). "inseparable" only where it is shown: every
        part of the set is locked (:meth:`locked`: each small motion of it collides) and the set
        is all that is left or a set no straight move of its own parts leaves. A fastening that
        deadlocks with the geometry is "blocked", with the cycle. Everything else is "not-found":
        not found within the budget by the planners tried, which proves nothing."""
        out: list[Unresolved] = []
        if not present:
            return out
        ps = frozenset(present)
        if self.timed_out:
            return [self.entry((p,), "timeout") for p in present]
        seen: set[str] = set()
        free_somewhere = {k[0] for k in self.free}
        for p in present:
            # free to leave along some direction, but the robot could not do it
            if p in self.unreachable and (p in free_somewhere or not self._blockers_of(p, ps)):
                out.append(self.entry((p,), "unreachable"))
                seen.add(p)
        union_graph = {p: self._blockers_of(p, ps) for p in present}
        cycles = self.fastening_cycles(present)
        rest = [p for p in present if p not in seen]
        locked = {p for p in rest if p not in cycles and self.locked(p)}
        if len(rest) >= 2 and set(rest) <= locked:
            out.append(self.entry(rest, "inseparable"))
            return out
        for comp in _sink_components(union_graph, rest):
            members = tuple(p for p in rest if p in comp)
            if len(members) >= 2 and set(members) <= locked:
                out.append(self.entry(members, "inseparable", sorted(
                    set().union(*(union_graph[p] for p in members)) - set(members))))
                seen |= set(members)
        for p in present:
            if p in seen:
                continue
            if p in cycles:
                out.append(self.entry((p,), "blocked", sorted(union_graph[p] | set(self.holders(p))),
                                      cycles[p]))
            else:
                reason = "unreachable" if p in self.unreachable else "not-found"
                out.append(self.entry((p,), reason, sorted(union_graph[p])))
        return out

    def locked(self, part: str) -> bool:
        """Whether every small motion of ``part`` collides with the present parts: translations
        by twice the tolerance along 26 directions (the cube's faces, edges and corners) and turns
        both ways about the three world axes through its centre by the angle that moves a point at
        half its smallest extent from the centre by four times the tolerance. A part that only
        touches its neighbours is never locked (it can leave the contact); one caged on every side
        is."""
        w = self.world
        step = 2.0 * w.tolerance
        box = w.part_box(part)
        c = box.center
        radius = max(0.25 * float(np.min(box.size)), 1e-300)  # step / radius: the angle
        dirs = [np.array([x, y, z], dtype=float) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)
                if (x, y, z) != (0, 0, 0)]
        for d in dirs:
            if w.is_valid(part, g.pose(step * g.unit(d))):
                return False
        for k in range(3):
            for sgn in (1.0, -1.0):
                q = g.quat_from_axis_angle(np.eye(3)[k], sgn * step / radius)
                t = c - g.quat_matrix(q) @ c
                if w.is_valid(part, g.pose(t, q)):
                    return False
        return True

    def fastening_cycles(self, present) -> dict[str, tuple[str, ...]]:
        """Parts on a deadlock between a fastening and the geometry (a held part blocks its own
        fastener): part -> the links of its cycle, e.g. ``("lid held by bolt1", "bolt1 blocked by
        lid")`` (:func:`sp.heuristics.fastening_cycles`, from each present part's complete
        straight-move blockers, one set per direction tried)."""
        ps = frozenset(present)
        held = {p: self.holders(p) for p in present if self.holders(p)}
        if not held:
            return {}
        moves = {p: [self.exp.failures[k].blockers & ps for k in self.exp.of_part(p)
                     if k[1] == "straight" and self.exp.failures[k].complete] for p in present}
        out: dict[str, tuple[str, ...]] = {}
        for cyc in h.fastening_cycles(held, moves):
            links = tuple(f"{a} {rel} {b}" for a, rel, b in cyc)
            for a, _, _ in cyc:
                out.setdefault(a, links)
        return out

    def _blockers_of(self, p, present) -> frozenset[str]:
        b: set[str] = set()
        for key in self.exp.of_part(p):
            b |= self.exp.failures[key].blockers & present
        return frozenset(b)

    # ------------------------------------------------------------------ repair

    def needed(self, target: str) -> list[tuple[str, np.ndarray]] | None:
        """The parts that must leave before ``target`` (and the direction each leaves along), found
        from the complete blockers of straight moves with everything present; removal order."""
        memo: dict[str, tuple | None] = {}
        budget = [4 * len(self.names) * len(self.approaches) + 64]

        def dirs_for(p):
            out = list(self.dirs[p])
            for d in self.approaches:
                if all(h.direction_key(d) != h.direction_key(x) for x in out):
                    out.append(d)
            return out

        def need(p, stack) -> tuple | None:
            if p in memo:
                return memo[p]
            best = None
            for d in dirs_for(p):
                budget[0] -= 1
                if budget[0] < 0:
                    return None
                r = self.try_straight(p, d, geometry_only=True)
                held = frozenset(self.holders(p))
                if r is None:
                    blockers = self.exp.blockers((p, "straight", h.direction_key(d))) | held
                elif r.found and not held:
                    best = (frozenset(), d, ())
                    break
                else:
                    blockers = (frozenset() if r.found else r.blockers) | held
                if blockers & stack:
                    continue
                acc = set(blockers)
                order: list = []
                ok = True
                for b in sorted(blockers, key=self.names.index):
                    nb = need(b, stack | {p})
                    if nb is None:
                        ok = False
                        break
                    acc |= nb[0]
                    for item in nb[2]:
                        if item[0] not in [o[0] for o in order]:
                            order.append(item)
                    if b not in [o[0] for o in order]:
                        order.append((b, nb[1]))
                if ok and (best is None or len(acc) < len(best[0])):
                    best = (frozenset(acc), d, tuple(order))
            memo[p] = best
            return best

        res = need(target, frozenset())
        if res is None:
            return None
        return list(res[2]) + [(target, res[1])]

    def repair(self, targets: tuple[str, ...]) -> tuple[list[Unresolved], bool]:
        self.unreachable = {}
        self.progress(Event("start", total=len(self.names)))
        seq: list[tuple[str, np.ndarray]] = []
        for t in targets:
            if not self.world.present_mask[self.world.index[t]]:
                continue
            got = self.needed(t)
            if got is None:
                seq = []
                break
            for item in got:
                if item[0] not in [s[0] for s in seq]:
                    seq.append(item)
        ok = bool(seq)
        if ok:
            for p, d in seq:
                r = self.try_straight(p, d)
                if r is None or not r.found or not self.reach_ok(p, r):
                    ok = False
                    break
                self.remove(p, r, d)
        if not ok:
            # reset and fall back to the general search, stopping when the targets are out
            for s in self.steps:
                for p in s.parts:
                    self.world.add(p)
            self.steps.clear()
            self.exp = h.Experience(enabled=self.opts.use_experience)
            unresolved = self.disassemble(stop_when_removed=frozenset(targets))
            if unresolved:
                return unresolved, False
        removed = list(self.steps)
        for s in reversed(removed):
            self.steps.append(s.reversed())
            for p in s.parts:
                self.world.add(p)
        return [], True

    # ------------------------------------------------------------------ run

    def partial(self) -> Plan:
        """The plan found so far (after an interruption): the remaining parts are unresolved."""
        present = self.present_list()
        unresolved = [self.entry((p,), "timeout") for p in present]
        steps = list(self.steps)
        op = self.opts.operation
        if op == "repair":
            # only the removals found so far; nothing has been put back yet
            steps = [st for st in steps if st.action == "remove"]
        return self._finish(op if op != "repair" else "repair", steps, unresolved, False,
                            self._targets)

    def run(self, targets: tuple[str, ...]) -> Plan:
        self.groups: list[tuple[str, ...]] = []
        self._targets = targets
        op = self.opts.operation
        if op == "repair":
            unresolved, complete = self.repair(targets)
            complete = complete and not unresolved
        else:
            # a group that leaves as one rigid body is a step whose part is a list (plan-format.md:
            # reported that way *or* as an inseparable entry, not both)
            unresolved = self.disassemble()
            complete = not unresolved
        for u in unresolved:
            self.progress(Event("unresolved", u.parts))
        return self._finish(op, self.steps, unresolved, complete, targets)

    def _finish(self, op, steps, unresolved, complete, targets) -> Plan:
        w = self.world
        stats = {
            "seconds": round(time.monotonic() - self.t0, 6),
            "collision_checks": int(w.counters.checks),
            "pair_tests": int(w.counters.pairs),
            "motion_checks": int(w.counters.motions),
            "planner_calls": dict(sorted(self.calls.items())),
            "approach_changes": self.changes,
            "per_part": self.per_part,
            "seed": self.opts.seed,
            "planners": [p.name for p in self.planners],
        }
        if len(self.tolerances) > 1:
            stats["tolerances_tried"] = [float(t) for t in self.tolerances]
        for rec in self.per_part.values():
            rec["seconds"] = 0.0 if self.opts.reproducible else round(rec["seconds"], 6)
        if self.opts.robot is not None:
            stats["reach"] = dict(self.opts.robot.stats)
        if self.opts.reproducible:
            stats["seconds"] = 0.0
            stats["reproducible"] = True
            # how much a sampling planner checked before its time (share) ran out depends on the
            # machine's speed and load, so the work counters are measurements too
            for key in ("collision_checks", "pair_tests", "motion_checks"):
                stats[key] = 0
            if "reach" in stats:
                stats["reach"]["seconds"] = 0.0
        plan = Plan(op if op != "assembly" else "disassembly", tuple(steps), w.tolerance,
                    w.boundary, complete, tuple(unresolved), self.opts.scene,
                    (targets[0] if len(targets) == 1 else targets) if op == "repair" else None,
                    stats, self.asm.units,
                    tuple((a, b, float(d)) for (a, b), d in sorted(w.allowances.items())))
        if op == "assembly":
            plan = plan.assembly()
        self.progress(Event("done", done=len(self.steps), total=len(self.names)))
        return plan


class _PresentView:
    """``name in view``: whether the part is present in the world (no set is built)."""

    def __init__(self, world):
        self.mask = world.present_mask
        self.index = world.index

    def __contains__(self, name) -> bool:
        i = self.index.get(name)
        return i is not None and bool(self.mask[i])


def _sink_components(graph: dict[str, frozenset[str]], order: list[str]) -> list[set[str]]:
    """Strongly connected components of ``graph`` (edges p -> its blockers) that no edge leaves
    (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    comps: list[set[str]] = []
    counter = [0]
    for root in order:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()), key=order.index)))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in graph:
                    continue
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ()), key=order.index))))
                    advanced = True
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    x = stack.pop()
                    on.discard(x)
                    comp.add(x)
                    if x == v:
                        break
                comps.append(comp)
    sinks = []
    for c in comps:
        if all(graph.get(p, frozenset()) <= c for p in c):
            sinks.append(c)
    return sinks
