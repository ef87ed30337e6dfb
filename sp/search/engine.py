"""The search itself (:class:`Search`): approach directions, visible parts, straight tries,
the costlier planners by iterative deepening, groups, and the plan it makes. What is left when
it stops, and why, is :mod:`.outcomes`; repairs are :mod:`.repair`.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from .. import clock
from .. import geometry as g
from .. import heuristics as h
from ..model import Assembly
from ..plan import Action, Operation, Plan, Reason, Step, Unresolved
from ..query import SAMPLING_COST, RemovalQuery, RemovalResult, Status
from .options import Event, PlanOptions
from .outcomes import Outcomes, sink_components
from .repair import Repair

__all__ = ["Search", "PresentView"]

log = logging.getLogger("sp")


class Search(Outcomes, Repair):
    def __init__(self, asm: Assembly, opts: PlanOptions, planners: list, world, progress, carry=None,
                 started: float | None = None):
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
        # the plan's clock: from ``started`` (the ``clock.now()`` when :func:`sp.search.plan`
        # began, before the collision world was built), or now; a later rung keeps its carry's
        self.t0 = carry.t0 if carry is not None else (clock.now() if started is None else started)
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
        self.present_view = PresentView(world)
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
        return self.deadline is not None and clock.now() > self.deadline

    def plan_left(self) -> float | None:
        return None if self.deadline is None else max(0.0, self.deadline - clock.now())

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
        step = Step(part, Action.REMOVE, np.asarray(r.path, dtype=float), r.planner,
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
        t0 = clock.now()
        try:
            return planner.plan(query)
        except (MemoryError, RecursionError, ArithmeticError, ValueError, TypeError, IndexError,
                KeyError, AttributeError, RuntimeError, AssertionError) as e:
            log.warning("planner %s failed on %s: %s: %s (the try counts as blocked; please report it)",
                        planner.name, query.part, type(e).__name__, e)
            log.debug("planner failure", exc_info=True)
            return RemovalResult(Status.BLOCKED, planner.name, seconds=clock.now() - t0,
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
            if len(present) == 1 and self.time_up() and self.lone_step(present[0], approach):
                continue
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

    def lone_step(self, part: str, approach) -> bool:
        """The last part, alone, leaves straight even when the plan's time is up: nothing is left
        for it to collide with, so the move needs no search (one straight try on an empty world,
        with a second of its own). False where it still fails (a robot that cannot reach it)."""
        if self.straight is None:
            return False
        for d in ([approach] if approach is not None else []) + list(self.dirs[part]):
            r = self.straight.plan(RemovalQuery(part, self.world, (d,), d, 1.0, self.opts.seed))
            self._account(part, r)
            if r.found and self.reach_ok(part, r):
                self.remove(part, r, d)
                return True
        return False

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
        second gets its turn only at the last tolerance of :func:`plan`'s ladder (before that, a
        coarser tolerance is the better use of the time). Its turn has every planner: a sampling
        planner's difficulty is not the same from both sides (the goal is the moving part's box
        outside the boundary, and the two parts differ in size and shape)."""
        order = self.visible_order(approach, present) if approach is not None else list(present)
        if len(order) == 2:
            # the first part's whole budget first, then the second's deterministic planners
            first = [(planner, order[0]) for planner in self.costly]
            second = [(planner, order[1]) for planner in self.costly]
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
                met = {p: len(self.blockers_of(p, frozenset(present))) for p in order}
                # a planner cut short while advancing along a valid motion first (it resumes
                # there: RemovalResult.detail["advancing"]), then the sampling planners (more time
                # helps them most), then the rest by cost
                tries = sorted(tries, key=lambda t: (met[t[1]], not self.advancing(t), t[0].cost < SAMPLING_COST))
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

    def advancing(self, try_) -> bool:
        """Whether the last run of ``try_`` ((planner, part)) timed out while advancing along a
        valid motion (the planner says so in ``detail["advancing"]``)."""
        planner, p = try_
        prev = self.last.get((p, planner.name), (None, 0.0))[0]
        return prev is not None and prev.status is Status.TIMEOUT and bool(prev.detail.get("advancing"))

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
            for comp in sink_components(graph, present):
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

    # ------------------------------------------------------------------ repair

    # ------------------------------------------------------------------ run

    def partial(self) -> Plan:
        """The plan found so far (after an interruption): the remaining parts are unresolved."""
        present = self.present_list()
        unresolved = [self.entry((p,), Reason.TIMEOUT) for p in present]
        steps = list(self.steps)
        op = self.opts.operation
        if op == Operation.REPAIR:
            # only the removals found so far; nothing has been put back yet
            steps = [st for st in steps if st.action is Action.REMOVE]
        return self._finish(op, steps, unresolved, False,
                            self._targets)

    def run(self, targets: tuple[str, ...]) -> Plan:
        self.groups: list[tuple[str, ...]] = []
        self._targets = targets
        op = self.opts.operation
        if op == Operation.REPAIR:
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
            "seconds": round(clock.now() - self.t0, 6),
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
            # the budgets ran on the work clock (sp.clock): the counters are the same in every run,
            # only the seconds are measurements; the work clock's own reading is not
            stats["reproducible"] = True
            work = clock.active()
            if work is not None and not work.overran:
                stats["work_seconds"] = round(clock.now() - self.t0, 6)
            if "reach" in stats:
                stats["reach"]["seconds"] = 0.0
        plan = Plan(op if op != Operation.ASSEMBLY else Operation.DISASSEMBLY, tuple(steps), w.tolerance,
                    w.boundary, complete, tuple(unresolved), self.opts.scene,
                    (targets[0] if len(targets) == 1 else targets) if op == Operation.REPAIR else None,
                    stats, self.asm.units,
                    tuple((a, b, float(d)) for (a, b), d in sorted(w.allowances.items())))
        if op == Operation.ASSEMBLY:
            plan = plan.assembly()
        self.progress(Event("done", done=len(self.steps), total=len(self.names)))
        return plan


class PresentView:
    """``name in view``: whether the part is present in the world (no set is built)."""

    def __init__(self, world):
        self.mask = world.present_mask
        self.index = world.index

    def __contains__(self, name) -> bool:
        i = self.index.get(name)
        return i is not None and bool(self.mask[i])
