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

The package: :func:`plan` (here: the options, the tolerance ladder and the self-check),
:mod:`.options` (:class:`PlanOptions`, :class:`Event`), :mod:`.engine` (the search itself),
:mod:`.outcomes` (what is left, and why) and :mod:`.repair`. It receives planner objects (found
through the ``sp.planners`` entry points) and never imports the ``planners`` package.
"""

from __future__ import annotations

import logging
import time
from contextlib import ExitStack
from dataclasses import replace

from .. import clock
from ..errors import PlanInterrupted, PlanningError
from ..model import Assembly
from ..plan import Action, Operation, Plan, Reason, Unresolved
from ..query import load_planners
from .engine import Search
from .options import MESH_TOLERANCE_SHARES, MESH_TOLERANCE_STEPS, Event, PlanOptions

__all__ = ["plan", "PlanOptions", "Event", "MESH_TOLERANCE_STEPS", "MESH_TOLERANCE_SHARES", "Search"]

log = logging.getLogger("sp")


def plan(assembly: Assembly, options: PlanOptions | None = None, *, progress=None, planner_objects=None,
         **kwargs) -> Plan:
    """Plan a disassembly, assembly or repair of ``assembly``.

    ``options`` is a :class:`PlanOptions`; or give its fields as keyword arguments
    (``plan(asm, operation="assembly", seed=1)``), not both. ``progress`` is called with an
    :class:`Event` as the search goes. ``planner_objects`` may give planner instances directly
    (otherwise they are loaded by name from the ``sp.planners`` entry points).
    """
    started = time.monotonic()  # the plan's budget covers building the collision world too
    if options is not None:
        if kwargs:
            raise PlanningError("give the plan's options as a PlanOptions or as keywords, not both")
        if not isinstance(options, PlanOptions):
            raise PlanningError(f"options must be a PlanOptions, not {type(options).__name__}")
        opts = options
    else:
        try:
            opts = PlanOptions(**kwargs)
        except TypeError as e:
            raise PlanningError(f"unknown plan option: {e}") from None
    if opts.operation not in tuple(Operation):
        raise PlanningError(f"operation must be disassembly, assembly or repair, not {opts.operation!r}")
    opts = replace(opts, operation=Operation(opts.operation))
    targets: tuple[str, ...] = ()
    if opts.operation == Operation.REPAIR:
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
    searches: list = []  # the searches made so far (the work clock reads the last one's counters)
    with ExitStack() as stack:
        work = None
        if opts.reproducible:
            # budgets in collision work, not seconds: the same plan at any machine speed or load
            limit = opts.time_limit if opts.time_limit is not None else \
                opts.query_time_limit * max(1, len(assembly.names))
            work = stack.enter_context(clock.work_clock(lambda: _work_done(searches), clock.wall_cap(limit)))
            started = clock.now()
        from ..world import World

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
        # (MESH_TOLERANCE_SHARES)
        ladder = [world.tolerance]
        if opts.tolerance is None and opts.operation != Operation.REPAIR and any(p.mesh is not None for p in assembly.parts):
            ladder = [world.tolerance * f for f in MESH_TOLERANCE_STEPS]
        shares = MESH_TOLERANCE_SHARES if len(ladder) > 1 else (1.0,)

        def rung_opts(k: int) -> PlanOptions:
            return opts if len(ladder) == 1 else \
                replace(opts, query_time_limit=opts.query_time_limit * shares[k] / sum(shares))

        s = Search(assembly, rung_opts(0), planners, world, progress, started=started)
        searches.append(s)
        s.last_rung = len(ladder) == 1
        try:
            result = s.run(targets)
            for k, tol in enumerate(ladder[1:], 2):
                if result.complete or s.timed_out or s.time_up() or \
                        not any(u.reason is Reason.NOT_FOUND for u in result.unresolved):
                    break
                log.warning("%s: %d part%s not found at tolerance %.3g; trying again at %.3g (the plan is "
                            "valid at the tolerance it states)", opts.scene or "the scene", len(result.unresolved),
                            "s" if len(result.unresolved) != 1 else "", s.world.tolerance, tol)
                s = Search(assembly, rung_opts(k - 1), planners, world_at(tol), progress, carry=s)
                searches.append(s)
                s.last_rung = k == len(ladder)
                result = s.run(targets)
        except KeyboardInterrupt:
            partial = s.partial()
            if opts.check:
                self_check(assembly, partial, s.tried)
            raise PlanInterrupted(partial) from None
        if opts.check:
            self_check(assembly, result, s.tried)
        if work is not None and work.overran:
            result.stats["reproducible"] = False
            log.warning("%s: the wall clock's cap (%.0f s) ended the plan before its work budget did; this "
                        "plan is not reproducible", opts.scene or "the scene", clock.wall_cap(limit))
        return result


def _work_done(searches) -> float:
    """The collision work of the latest search's world (a later rung's world continues its carry's
    counters), in the work clock's seconds."""
    if not searches:
        return 0.0
    c = searches[-1].world.counters
    return clock.work_seconds(c.checks, c.pairs, c.pair_near)


def self_check(assembly, result: Plan, tried: dict | None = None) -> None:
    """Check ``result`` independently (:func:`sp.check.check`); a plan that fails is a
    PlanningError. A Ctrl-C during the check raises PlanInterrupted with the part of the plan that
    the check had verified (:func:`verified_part`), so that what is written still passes
    ``sp check``."""
    from ..check import check
    verified = [0]

    def on_verified(k: int) -> None:
        verified[0] = k

    try:
        rep = check(assembly, result, on_verified=on_verified)
    except KeyboardInterrupt:
        raise PlanInterrupted(verified_part(assembly, result, verified[0], tried or {})) from None
    if not rep.ok:
        raise PlanningError("the plan failed its own independent check; it was not written:\n  "
                            + "\n  ".join(rep.problems))


def verified_part(assembly, result: Plan, k: int, tried: dict) -> Plan:
    """The part of ``result`` whose first ``k`` steps :func:`sp.check.check` verified, as a plan
    marked incomplete, the parts it no longer handles unresolved (``"timeout"``, as after any
    interruption).

    A disassembly keeps its first ``k`` steps and a repair the removals among them (a partial
    repair puts nothing back, as :meth:`Search.partial` does). An assembly keeps its steps only
    when all were verified: its check inserts parts from the core outwards, and a partial assembly
    (plan-format.md, ``sp check``) starts from its unresolved parts, all present, so no shorter
    prefix of it can be written. With every step verified, the plan is kept whole (the check was
    interrupted in its last, bookkeeping part)."""
    from dataclasses import replace
    steps = tuple(result.steps)
    if k >= len(steps):
        return replace(result, complete=False)
    if result.operation == Operation.DISASSEMBLY:
        keep = steps[:k]
    elif result.operation == Operation.REPAIR:
        keep = tuple(st for st in steps[:k] if st.action is Action.REMOVE)
    else:
        keep = ()
    handled = {p for st in keep for p in st.parts}
    unresolved = [u for u in result.unresolved if not handled & set(u.parts)]
    listed = {p for u in unresolved for p in u.parts}
    unresolved += [Unresolved((p,), Reason.TIMEOUT, (), tuple(tried.get(p, ())))
                   for p in assembly.names if p not in handled and p not in listed]
    return replace(result, steps=keep, unresolved=tuple(unresolved), complete=False)
