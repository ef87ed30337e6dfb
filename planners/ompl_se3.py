"""Curved removals: OMPL (``ompl==2.0.1``) queries in SE(3), and in R^3 for translation only.

One removal query is one or more OMPL problems with sp's set-up:

- **states** are the part's motion about a *pivot*, the centre of the region where it touches the
  present parts (the part's own centre where it touches nothing): a state ``(x, q)`` puts a point
  ``p`` of the assembled part at ``R(q) (p - pivot) + pivot + x``, so that rotations turn the part
  where it is held and the zero state is the assembled pose;
- the **metric** is the one the world uses to discretise motions: translation plus the rotation
  angle times the part's radius about the pivot, so that ``range`` and the validity-checking
  resolution are lengths in model units (the SO(3) weight of OMPL's SE(3) space is twice that
  radius, its SO(3) distance being half the angle);
- **stages** (``stages``): most removals from an assembly need little rotation, or a turn about one
  of the part's own axes (a key, a hinge, a bayonet, a ring on a bent bar), and a part that fits a
  channel closely has almost no rotation to spare, so that uniform sampling of SO(3) wastes nearly
  every sample. The query is tried first in SE(3) with motions checked at four times the world's
  resolution and steps of 5 % of the boundary's diagonal (``"quick"``, a small share: a part with room to spare
  gets out in a fraction of a second, its path re-validated and repaired, or rejected, at the fine
  resolution like every other), then in R^3 (``"r3"``: translation only), in R^4 (``"axes"``:
  translation and a turn about one principal axis through the pivot, one stage per axis), in R^6
  (``"r6:<degrees>"``: translation and any rotation up to that angle, as a rotation vector) and in
  SE(3) proper (``"se3"``), each stage a separately seeded OMPL problem with its share of the
  time (or, with ``slice``, in turns of growing length); a stage asked again for the same problem
  (the search's next round of deepening gives a part that was not found twice the time) **resumes**:
  its planner goes on growing the trees it had (``resume``), so that a part's runs add up to one
  long run instead of starting over (a fresh run with the same seed would repeat the samples of
  the last one before it could go further);
- **bounds**: the boundary box widened by the part's size (so that it can get out) plus a margin;
- the **world** is the state validity checker (:meth:`sp.world.World.is_valid`), checked along
  motions at the world's resolution;
- the **start** is the assembled pose; the **goals** are *states* outside the boundary: the exit
  poses of the straight moves along the query's directions (the part's signed principal axes, the
  approach first) and along the world axes, which bidirectional planners need;
- the **planner** is named (RRTConnect by default, any of :data:`PLANNERS`), with a time limit;
  OMPL's random generator is seeded from the query's seed (see "Determinism");
- the path is **simplified** (OMPL's ``PathSimplifier``: vertex reduction, partial shortcuts,
  collapsing close vertices), turned into sp poses (each motion subdivided so that sp's
  interpolation, linear and spherical about the world origin, follows OMPL's, about the pivot) and
  **re-validated** by the world at a quarter of its resolution, the resolution ``sp check`` uses. A
  simplified path that fails there is dropped for the planner's own path; a motion of that path that
  still fails is split at valid midpoints (the planner sampled it elsewhere and missed a graze) or
  else replaced by a short OMPL query between its ends; a path that cannot be repaired is rejected.
  The path returned is then shortened by sp's own shortcuts, each checked by the world at that
  resolution.

``setup="plain"`` is the baseline of the benchmarks: OMPL's defaults (SE(3) about the world
origin, default range and checking resolution), goal states along the six world axes, no stages; its paths are
still re-validated.

Determinism. OMPL draws every generator's seed from one process-wide seed generator.
``ompl.util.RNG.setSeed`` re-seeds it; called once random numbers have been drawn it logs an error
("will not lead to deterministic sampling"), which holds for the generators that exist already, not
for those made afterwards. Each new problem makes every OMPL object it uses (spaces, planners,
simplifiers, samplers) *after* re-seeding with a seed derived from ``--seed``, the part's name and
the stage and its round (the error is silenced); a resumed problem goes on with the generators it
has. A query's result then depends only on that seed, its inputs, the runs its problems were
given before and the planner's termination (and on which run finds it: a run that finds a path well
within its time finds the same one again): planners that stop at their first solution (RRTConnect, RRT, KPIECE, and
the optimising planners, given a cost threshold that any path meets unless ``optimize`` is set) give
the same path in a fresh process and in one that has planned before. Runs that end on the time
limit depend on the machine's speed, unless the plan runs on the work clock (``--reproducible``,
:mod:`sp.clock`): then a stage's share is so much collision work, and the same on any machine. PRM
and PRMstar are refused (see ``_THREADED``).

Log noise. OMPL's own log is silenced unless the ``sp`` logger is at INFO (``sp -v``: OMPL's
information and warnings) or DEBUG (``-vv``: its debug messages too). nanobind prints "leaked"
warnings at interpreter exit for OMPL objects still alive then; every OMPL object here is local to
one query and freed when it returns, or kept by its planner for resuming until the world or its
present parts change (the validity checker refers only to the world and a record of blockers, so
no cycle holds one); library use prints none, also with a planner and its kept problems alive to
the end; the CLI exits with ``os._exit`` anyway.
"""

from __future__ import annotations

import logging
import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from sp import clock
from sp import geometry as g
from sp.errors import PlanningError
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import (Budget, axis_lines, begin, check_path, exit_direction, fine_resolution, query_directions,
    shortcut, split_motion)
from .ompl_space import Parametrisation, Space, held_box, pivot_of

__all__ = ["OmplPlanner", "PLANNERS", "planner_class", "pivot_of", "held_box", "Parametrisation",
           "query_seed"]

log = logging.getLogger("sp")

#: The OMPL geometric planners sp can run, by their OMPL class names. Those with a ``range`` setting
#: get sp's range; the optimising ones stop at their first solution unless ``optimize`` is set.
PLANNERS = ("RRT", "RRTConnect", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
            "FMT", "BFMT", "PRM", "PRMstar", "KPIECE1", "BKPIECE1", "LBKPIECE1")
_OPTIMIZING = {"RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar", "FMT", "BFMT",
               "PRMstar"}


_THREADED = frozenset({"PRM", "PRMstar"})
"""Planners that sp refuses: their ``solve`` looks for a solution in a second thread, which calls
sp's Python validity checker while the calling thread holds the GIL inside ``solve`` (ompl 2.0.1's
bindings do not release it): a deadlock that no time limit or Ctrl-C ends. OMPL's own timed
termination condition does not avoid it (tried)."""


def _ompl():
    try:
        import ompl.base as ob
        import ompl.geometric as og
        import ompl.util as ou
    except ImportError as e:  # pragma: no cover - ompl is a dependency
        from sp.errors import PlanningError
        raise PlanningError(f"the OMPL planners need the 'ompl' package (pip install ompl==2.0.1): {e}") \
            from None
    return ob, og, ou


def _log_level(ou) -> None:
    """OMPL's log level from the ``sp`` logger's (silent unless sp logs at INFO or DEBUG)."""
    if log.isEnabledFor(logging.DEBUG):
        ou.setLogLevel(ou.LOG_DEBUG)
    elif log.isEnabledFor(logging.INFO):
        ou.setLogLevel(ou.LOG_INFO)
    else:
        ou.setLogLevel(ou.LOG_NONE)


def query_seed(seed: int, part: str, salt: int = 0) -> int:
    """The OMPL seed of one query (stage): from the plan's seed, the part's name and ``salt``,
    stable across runs and machines (CRC-32, not ``hash``). Never 0 (OMPL refuses it)."""
    s = zlib.crc32(f"{int(seed)}:{part}:{int(salt)}".encode()) & 0x7FFFFFFF
    return s or 1


def _reseed(ou, seed: int) -> None:
    """Re-seed OMPL's seed generator, silencing the error it logs once random numbers were drawn
    (every OMPL object of the query is made after this call, so the query is deterministic)."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    _log_level(ou)


# ------------------------------------------------------------------------------------ planner


@dataclass
class OmplPlanner:
    """An OMPL query in SE(3) (or R^3) with sp's set-up (settings below; see the module docstring)."""

    planner: str = "RRTConnect"
    """The OMPL planner (one of :data:`PLANNERS`)."""
    space: str = "se3"
    """``"se3"`` (rotations allowed) or ``"r3"`` (translation only)."""
    stages: tuple = ("quick", "r3", "axes", "se3")
    """What the query tries, in order, each with its share of the time: ``"quick"`` all of SE(3),
    motions checked coarsely (``quick_resolution_factor``) with long steps (``quick_range_fraction``)
    while planning, then re-validated and repaired at the fine resolution like every path (a
    part that leaves with room to spare gets out in a fraction of a second); ``"r3"`` translation only;
    ``"axes"`` translation and a turn about one of the part's principal axes (one stage per axis,
    the query's first three axis lines: hinges, keys, bayonets, screws); ``"r6:<degrees>"``
    translation and any rotation up to that angle; ``"se3"`` all of SE(3)."""
    shares: tuple = (0.5, 1.0, 3.0, 4.0)
    """Relative time of each stage (``"axes"`` shares its time among its axes)."""
    slice: float = 0.0
    """0: each stage once, in order, with its share of the time (a stage that ends early leaves its
    time to the next). Else the stages take turns: in round ``k`` each runs for ``slice * 2**k``
    seconds times its share over the mean share, until one finds a path or the time is up (a quick
    stage is not kept waiting behind a slow one; with ``resume`` a stage's turns add up to one
    run, without it each turn starts afresh with a seed of its own, a restart; on the ATA
    assemblies turns did not pay, the solving stage needing a few seconds in one run)."""
    setup: str = "sp"
    """``"sp"``: the set-up above; ``"plain"``: OMPL's defaults, the benchmarks' baseline."""
    range: float | None = None
    """Longest motion the planner adds at once (model units, in the metric above); None:
    ``range_fraction`` of the boundary's diagonal."""
    range_fraction: float = 0.02
    """The default range as a fraction of the boundary's diagonal."""
    resolution_factor: float = 1.0
    """Motions are checked while planning at this times the world's resolution."""
    quick_resolution_factor: float = 4.0
    """The ``"quick"`` stage checks motions at this times the world's resolution while planning."""
    quick_range_fraction: float = 0.05
    """The ``"quick"`` stage's range as a fraction of the boundary's diagonal."""
    margin: float = 0.1
    """Extra room beyond the bounds, as a fraction of the part's radius."""
    world_axes: bool = True
    """Exits along the six world axes are goal states too, after the query's directions."""
    max_goals: int = 24
    """Most goal states."""
    simplify: bool = True
    """Simplify the path with OMPL's PathSimplifier (then re-validate it)."""
    simplify_steps: int = 200
    """Attempts of each simplification pass (a fixed number: deterministic)."""
    optimize: bool = False
    """For the optimising planners: improve until the time limit (not reproducible) instead of
    stopping at the first solution."""
    options: dict = field(default_factory=dict)
    """Further planner settings by OMPL setter: ``{"goal_bias": 0.1}`` calls ``setGoalBias(0.1)``."""
    salt: int = 0
    """Mixed into the query seeds (other random streams for the same ``--seed``)."""
    resume: bool = True
    """A stage asked again to solve the same problem (the same world, present parts, part, stage
    and goals: a later round of the search's deepening, or of ``slice``) goes on growing the
    planner's trees from where its last run stopped, instead of starting afresh: the time of all
    its runs adds up to one run's. A problem whose path was found is not kept."""
    keep_problems: int = 32
    """Most problems kept for resuming (the oldest dropped first)."""
    _kept: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _kept_sig: tuple | None = field(default=None, init=False, repr=False, compare=False)
    _kept_world: object = field(default=None, init=False, repr=False, compare=False)

    name = "ompl-se3"
    cost = 100

    def __post_init__(self) -> None:
        """Every setting is checked here: a bad one is a PlanningError naming it."""
        if self.planner not in PLANNERS:
            raise PlanningError(f"unknown OMPL planner {self.planner!r}; sp runs {', '.join(PLANNERS)}")
        if self.planner in _THREADED:
            raise PlanningError(f"OMPL's {self.planner} cannot run under sp: it searches for a solution in a "
                                "second thread that calls sp's Python collision checks while solve() holds "
                                "Python's lock (a deadlock with ompl 2.0.1's bindings); use rrtconnect, "
                                "bitstar, kpiece1 or another planner of --list-planners")
        if self.space not in ("se3", "r3"):
            raise PlanningError(f"space must be 'se3' or 'r3', not {self.space!r}")
        if self.setup not in ("sp", "plain"):
            raise PlanningError(f"setup must be 'sp' or 'plain', not {self.setup!r}")
        self.stages = tuple(str(x) for x in self.stages)
        self.shares = tuple(float(x) for x in self.shares)
        for st in self.stages:
            if st in ("quick", "r3", "axes", "se3"):
                continue
            ok = st.startswith("r6:")
            if ok:
                try:
                    ok = 0 < float(st[3:]) <= 180
                except ValueError:
                    ok = False
            if not ok:
                raise PlanningError(f"unknown stage {st!r}: use 'quick', 'r3', 'axes', 'r6:<degrees>' "
                                    "or 'se3'")
        if not self.stages:
            raise PlanningError("stages must name at least one stage")
        if len(self.shares) != len(self.stages) or any(not x > 0 for x in self.shares):
            raise PlanningError("shares: one positive number per stage")
        if self.range is not None and not self.range > 0:
            raise PlanningError("range must be positive")
        if not self.slice >= 0:
            raise PlanningError("slice must be a number of seconds (0: no rounds)")
        if not (self.resolution_factor > 0 and self.range_fraction > 0 and self.quick_resolution_factor > 0
                and self.quick_range_fraction > 0):
            raise PlanningError("resolution_factor, range_fraction and their quick_ forms must be positive")
        if not isinstance(self.options, dict):
            raise PlanningError("options must be a table of planner settings")
        kp = self.keep_problems
        if isinstance(kp, bool) or not isinstance(kp, int) or kp < 0:
            raise PlanningError("keep_problems must be a whole number (0: none kept)")
        _, og, _ = _ompl()
        cls = getattr(og, self.planner)
        for key in self.options:
            if not hasattr(cls, _setter(key)):
                have = sorted(m[3:] for m in dir(cls) if m.startswith("set") and m[3:4].isupper())
                raise PlanningError(f"{self.planner} has no setting {key!r} (its setters: {', '.join(have)})")

    # ------------------------------------------------------------------ protocol

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        deadline = budget.deadline
        ob, og, ou = _ompl()
        blockers: set[str] = set()
        stages = self._stages(query)
        detail: dict = {"planner": self.planner, "setup": self.setup, "stages": []}
        found = None
        try:
            for k, r, (kind, angle, axis, coarse, _), stage_deadline in self._schedule(stages, budget):
                _reseed(ou, query_seed(query.seed, part, 1000 * (1000 * self.salt + r) + k))
                got = self._stage(query, kind, angle, axis, stage_deadline, deadline, blockers, ob, og,
                                  coarse=coarse)
                got[1]["round"] = r
                detail["stages"].append(got[1])
                if got[0] is not None:
                    found = got[0]
                    break
        finally:
            _log_level(ou)
        label = f"{self.name} ({self.planner}" + ("" if self.setup == "sp" else ", plain") + ")"
        seconds, checks = budget.seconds, budget.checks
        if found is None:
            status = Status.TIMEOUT if budget.left() <= 0 else Status.BLOCKED
            return RemovalResult(status, self.name, blockers=frozenset(blockers), complete=False,
                                 seconds=seconds, checks=checks, tried=(label,), detail=detail)
        path, direction = found
        return RemovalResult(Status.FOUND, self.name, path=path, direction=direction,
                             blockers=frozenset(blockers), complete=False, seconds=seconds,
                             checks=checks, tried=(label,), detail=detail)

    def _schedule(self, stages, budget: Budget):
        """``(stage index, round, stage, deadline of this run)`` in the order the stages run (a
        generator: each run's budget is cut from ``budget`` when the run starts)."""
        weights = [s for *_, s in stages]
        if self.setup == "plain" or self.slice == 0:
            for k, st in enumerate(stages):
                if budget.left() <= 0:
                    return
                share = weights[k] / sum(weights[k:])
                yield k, 0, st, budget.sub(share * budget.left()).deadline
            return
        mean = sum(weights) / len(weights)
        r = 0
        while True:
            for k, st in enumerate(stages):
                if budget.left() <= 0:
                    return
                yield k, r, st, budget.sub(self.slice * (2 ** r) * weights[k] / mean).deadline
            r += 1

    def _stages(self, query: RemovalQuery) -> list[tuple[str, float, np.ndarray | None, bool, float]]:
        """``(space kind, rotation bound in radians, axis, coarse, time share)`` per stage."""
        if self.setup == "plain":
            return ([("se3", math.pi, None, False, 1.0)] if self.space == "se3"
                    else [("r3", 0.0, None, False, 1.0)])
        if self.space == "r3":
            return [("r3", 0.0, None, False, 1.0)]
        out = []
        for st, share in zip(self.stages, self.shares):
            if st == "r3":
                out.append(("r3", 0.0, None, False, share))
            elif st == "se3":
                out.append(("se3", math.pi, None, False, share))
            elif st == "quick":
                out.append(("se3", math.pi, None, True, share))
            elif st == "axes":
                axes = axis_lines(query.directions, 3)
                for ax in axes:
                    out.append(("r4", math.pi, ax, False, share / len(axes)))
            else:
                out.append(("r6", math.radians(float(st[3:])), None, False, share))
        return out

    # ------------------------------------------------------------------ one stage

    def _directions(self, query: RemovalQuery) -> list[np.ndarray]:
        return query_directions(query, world_axes=self.world_axes, limit=self.max_goals)

    def _make_planner(self, og, si, rng: float | None):
        pl = getattr(og, self.planner)(si)
        if rng is not None and hasattr(pl, "setRange"):
            pl.setRange(float(rng))
        for key, value in self.options.items():
            getattr(pl, _setter(key))(value)
        return pl

    def _stage(self, query, kind: str, angle: float, axis, stage_deadline: float, deadline: float,
               blockers: set, ob, og, coarse: bool = False):
        """One OMPL problem, run until ``stage_deadline`` (resumed where the same problem ran
        before, see :attr:`resume`); returns ((path, direction) or None, a summary dict)."""
        world = query.world
        part = query.part
        plain = self.setup == "plain"
        exits = self._directions(query) if not plain else [s * e for e in np.eye(3) for s in (1.0, -1.0)]
        key = (part, kind, round(float(angle), 12), None if axis is None else tuple(float(v) for v in axis),
               bool(coarse), tuple(tuple(float(v) for v in d) for d in exits))
        kept = self._kept_for(world)
        run = kept.pop(key, None) if self.resume and not plain else None
        resumed = run is not None
        if run is None:
            run = self._problem(world, part, kind, angle, axis, coarse, exits, ob, og)
        ss, si, sp_, par, res, rng, seen = run
        seen["blockers"], seen["n"] = blockers, 0
        t = clock.now()
        ptc = ob.PlannerTerminationCondition(lambda: clock.now() > stage_deadline)
        status = ss.solve(ptc)
        summary = {"space": kind + (" (quick)" if coarse else ""),
                   "max_rotation_deg": round(math.degrees(angle), 3),
                   "axis": None if axis is None else [float(v) for v in axis],
                   "range": rng, "check_resolution": None if plain else res,
                   "seconds": round(clock.now() - t, 3), "resumed": resumed,
                   "ompl_status": status.asString() if hasattr(status, "asString") else str(status),
                   "pivot": [float(v) for v in par.pivot]}
        if not ss.haveExactSolutionPath():
            if self.resume and not plain:
                kept[key] = run  # the next run of this problem goes on from here
                while len(kept) > self.keep_problems:
                    kept.pop(next(iter(kept)))
            return None, summary
        opath = ss.getSolutionPath()
        raw = np.array([sp_.coords(opath.getState(k)) for k in range(opath.getStateCount())])
        simplified = None
        if self.simplify and len(raw) > 2:
            simplified = self._simplify(og, si, opath, sp_)
        path, how = self._finish(world, part, sp_, raw, simplified, deadline, ob, og)
        summary["raw_states"] = int(len(raw))
        summary["path"] = how
        if path is None:
            return None, summary
        return (path, exit_direction(path, (0.0, 0.0, 1.0))), summary

    def _kept_for(self, world) -> dict:
        """The problems kept for resuming on this world as it is now (the same object, the same
        parts present); those of another world or another set of present parts can never run
        again (removal is monotone) and are dropped."""
        sig = (id(world), float(world.tolerance), tuple(bool(v) for v in world.present_mask))
        if self._kept_sig != sig or self._kept_world is not world:
            self._kept.clear()
            self._kept_sig, self._kept_world = sig, world
        return self._kept

    def _problem(self, world, part, kind, angle, axis, coarse, exits, ob, og):
        """A fresh OMPL problem: ``(setup, space information, space, parametrisation, checking
        resolution, range, the checker's record of blockers)``."""
        plain = self.setup == "plain"
        par = Parametrisation.make(world, part, margin=self.margin,
                                   pivot=np.zeros(3) if plain else None)
        sp_ = Space(ob, par, kind, angle, axis)
        ss = og.SimpleSetup(sp_.space)
        si = ss.getSpaceInformation()
        seen = {"blockers": set(), "n": 0}
        to_pose = sp_.pose

        def valid(s) -> bool:
            p = to_pose(s)
            if world.is_valid(part, p):
                return True
            if seen["n"] < 16:  # who is in the way (a sample of the invalid states of each run)
                seen["n"] += 1
                seen["blockers"].update(world.collisions(part, p))
            return False

        ss.setStateValidityChecker(valid)
        res = None
        if not plain:
            res = (self.quick_resolution_factor if coarse else self.resolution_factor) * world.resolution
            si.setStateValidityCheckingResolution(min(0.5, res / sp_.space.getMaximumExtent()))
        if plain:
            rng = None
        elif coarse:
            rng = self.quick_range_fraction * world.boundary.diagonal
        else:
            rng = self.range if self.range is not None else self.range_fraction * world.boundary.diagonal
        goals = ob.GoalStates(si)
        # the goal: the part clear of the boundary; the baseline's goal states lie along the six
        # world axes (every direction of the boundary's faces), sp's along the query's directions too
        for d in exits:
            goals.addState(sp_.alloc(d * world.exit_distance(part, d)))
        ss.setStartState(sp_.alloc(np.zeros(3)))
        ss.setGoal(goals)
        ss.setPlanner(self._make_planner(og, si, rng))
        if self.planner in _OPTIMIZING and not self.optimize:
            obj = ob.PathLengthOptimizationObjective(si)
            obj.setCostThreshold(ob.Cost(math.inf))
            ss.setOptimizationObjective(obj)
        ss.setup()
        return ss, si, sp_, par, res, rng, seen

    def _simplify(self, og, si, opath, sp_: Space) -> np.ndarray:
        """OMPL's simplifier on the planner's path (a fixed number of attempts: deterministic);
        returns the states' coordinates."""
        ps = og.PathSimplifier(si)
        n = int(self.simplify_steps)
        ps.reduceVertices(opath, n, n // 2)
        ps.partialShortcutPath(opath, n, n // 2)
        ps.reduceVertices(opath, n, n // 2)
        ps.collapseCloseVertices(opath, n, n // 2)
        return np.array([sp_.coords(opath.getState(k)) for k in range(opath.getStateCount())])

    # ------------------------------------------------------------------ re-validation and repair

    def _finish(self, world, part, sp_: Space, raw, simplified, deadline, ob, og):
        """The path to return (sp poses), re-validated at a quarter of the world's resolution, and
        how it was obtained (``"simplified"``, ``"planner"``, ``"repaired"``), or ``(None,
        "rejected")``."""
        fine = fine_resolution(world)
        if simplified is not None:
            path = self._tidy(world, part, self._poses(world, part, sp_, simplified, fine))
            if check_path(world, part, path, fine, first_only=False).valid:
                return shortcut(world, part, path, fine, deadline), "simplified"
            log.info("%s: the simplified path of %s fails the fine check; trying the planner's own path",
                     self.name, part)
        path = self._tidy(world, part, self._poses(world, part, sp_, raw, fine))
        bad = check_path(world, part, path, fine, first_only=False).bad
        how = "planner"
        if bad:
            path = self._repair(world, part, sp_.par, path, bad, deadline, ob, og)
            if path is None:
                log.info("%s: the path of %s fails the fine check and could not be repaired; rejected",
                         self.name, part)
                return None, "rejected"
            how = "repaired"
        return shortcut(world, part, path, fine, deadline), how

    @staticmethod
    def _poses(world, part, sp_: Space, coords, fine: float) -> np.ndarray:
        """sp poses along OMPL's motions between the states ``coords``: each motion subdivided so
        that sp's interpolation between neighbours stays within a small fraction of ``fine`` of
        OMPL's."""
        out = [sp_.pose_of_coords(coords[0])]
        for a, b in zip(coords[:-1], coords[1:]):
            pa, pb = sp_.pose_of_coords(a), sp_.pose_of_coords(b)
            rot = g.quat_angle(g.compose(pb, g.inverse(pa))[3:7])
            n = 1
            if rot > 1e-12:
                # deviation of the chord from the arc ~ length * angle / 8 per piece
                n = max(1, int(math.ceil(math.sqrt(world.segment_length(part, pa, pb) * rot / fine))))
            for k in range(1, n + 1):
                out.append(sp_.pose_of_coords(sp_.interpolate(a, b, k / n)) if n > 1 else pb)
        return np.array(out)

    @staticmethod
    def _tidy(world, part, path) -> np.ndarray:
        """Starts exactly at the identity, ends outside the boundary (a straight exit added if the
        last pose is not out yet), no repeated poses."""
        path = np.array(path, dtype=np.float64)
        path[0] = g.IDENTITY
        keep = [path[0]]
        for p in path[1:]:
            if not np.allclose(p, keep[-1], atol=1e-12):
                keep.append(p)
        path = np.array(keep)
        if len(path) < 2 or not world.outside_boundary(part, path[-1]):
            d = path[-1][:3] - path[-2][:3] if len(path) > 1 else np.array([0.0, 0.0, 1.0])
            d = g.unit(d) if np.linalg.norm(d) > 0 else np.array([0.0, 0.0, 1.0])
            box = world.part_box(part, path[-1])
            b = world.boundary
            best = math.inf
            for k in range(3):
                if d[k] > 1e-12:
                    best = min(best, (b.hi[k] - box.lo[k]) / d[k])
                elif d[k] < -1e-12:
                    best = min(best, (b.lo[k] - box.hi[k]) / d[k])
            end = path[-1].copy()
            end[:3] += d * (max(best, 0.0) + 2 * world.tolerance + world.unit)
            path = np.vstack([path, end])
        return path

    def _repair(self, world, part, par, path, bad, deadline, ob, og):
        """Each failing motion split at valid midpoints (a graze between the planner's samples), or
        else replaced by a short OMPL query between its ends; every piece checked by the world at
        the fine resolution. None when a motion cannot be repaired."""
        fine = fine_resolution(world)
        out = [path[0]]
        bad = set(bad)
        for k in range(1, len(path)):
            a, b = path[k - 1], path[k]
            if (k - 1) not in bad:
                out.append(b)
                continue
            piece = split_motion(world, part, out[-1], b, fine)
            if piece is None:
                piece = self._reconnect(world, part, par, out[-1], b, deadline, ob, og)
            if piece is None:
                return None
            out.extend(piece[1:])
        path = np.array(out)
        return path if check_path(world, part, path, fine, first_only=False).valid else None

    def reconnect(self, world, part: str, a, b, deadline: float, seed: int = 0):
        """A path from pose ``a`` to pose ``b`` valid at the world's fine resolution (a short OMPL
        query between the two, seeded by ``seed``; see :meth:`_reconnect`), or None; stops at
        ``deadline`` (:func:`sp.clock.now`)."""
        ob, og, ou = _ompl()
        _reseed(ou, query_seed(seed, part, 999_999))
        try:
            return self._reconnect(world, part, Parametrisation.make(world, part, margin=self.margin),
                                   np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64),
                                   deadline, ob, og)
        finally:
            _log_level(ou)

    def _reconnect(self, world, part, par, a, b, deadline, ob, og):
        """A path from pose ``a`` to pose ``b`` valid at the fine resolution, or None: RRTConnect in a
        box around the two, about the world origin (so that OMPL interpolates as sp does), in R^3
        with the rotation of ``a`` when the two poses have the same rotation, else in SE(3)."""
        fine = fine_resolution(world)
        if clock.now() >= deadline or not world.is_valid(part, b):
            return None
        reach = par.radius + float(np.linalg.norm(par.pivot))  # farthest point from the origin
        lo = np.minimum(a[:3], b[:3]) - 2 * par.radius
        hi = np.maximum(a[:3], b[:3]) + 2 * par.radius
        origin = Parametrisation(np.zeros(3), reach, lo, hi)
        same_rotation = g.quat_angle(g.compose(b, g.inverse(a))[3:7]) < 1e-9
        kinds = ("r3", "se3") if same_rotation else ("se3",)
        rng = min(self.range if self.range is not None else self.range_fraction * world.boundary.diagonal,
                  max(fine, world.segment_length(part, a, b) / 4))
        for kind in kinds:
            limit = Budget(deadline).sub(5.0 / len(kinds)).deadline
            piece = self._reconnect_in(world, part, origin, kind, a, b, limit, ob, og, rng)
            if piece is not None:
                return piece
        return None

    @staticmethod
    def _reconnect_in(world, part, origin, kind, a, b, limit, ob, og, rng: float | None = None):
        fine = fine_resolution(world)
        sp_ = Space(ob, origin, kind)
        ss = og.SimpleSetup(sp_.space)
        si = ss.getSpaceInformation()
        if kind == "r3":
            qa = tuple(float(v) for v in a[3:7])

            def to_pose(s):
                return np.array([s[0], s[1], s[2], qa[0], qa[1], qa[2], qa[3]])
        else:
            to_pose = sp_.pose
        ss.setStateValidityChecker(lambda s: world.is_valid(part, to_pose(s)))
        si.setStateValidityCheckingResolution(min(0.5, 0.5 * fine / sp_.space.getMaximumExtent()))
        ss.setStartAndGoalStates(sp_.alloc(a[:3], a[3:7]), sp_.alloc(b[:3], b[3:7]))
        pl = og.RRTConnect(si)
        pl.setRange(float(rng) if rng else max(fine, world.segment_length(part, a, b) / 4))
        ss.setPlanner(pl)
        ss.solve(ob.PlannerTerminationCondition(lambda: clock.now() > limit))
        if not ss.haveExactSolutionPath():
            return None
        op = ss.getSolutionPath()
        piece = np.array([to_pose(op.getState(k)) for k in range(op.getStateCount())])
        piece[0], piece[-1] = a, b
        out = [piece[0]]
        for p, q in zip(piece[:-1], piece[1:]):
            sub = split_motion(world, part, p, q, fine)  # OMPL and the world sample motions differently
            if sub is None:
                return None
            out.extend(sub[1:])
        return np.array(out)


def _setter(key: str) -> str:
    """The OMPL setter of a setting: ``goal_bias`` -> ``setGoalBias``."""
    return "set" + "".join(w[:1].upper() + w[1:] for w in str(key).split("_"))


# ------------------------------------------------------------------------------------ registry


def planner_class(planner: str, space: str = "se3", name: str | None = None) -> type:
    """An :class:`OmplPlanner` subclass whose defaults are one OMPL planner and space, named
    ``name`` (default: the planner's name in lower case)."""
    from dataclasses import make_dataclass
    label = name or planner.lower()
    cls_name = "".join(w[:1].upper() + w[1:] for w in label.replace("-", " ").split()) + "Planner"
    cls = make_dataclass(cls_name, [("planner", str, field(default=planner)),
                                    ("space", str, field(default=space))],
                         bases=(OmplPlanner,), namespace={"name": label, "__module__": __name__})
    cls.__doc__ = f"OMPL {planner} in {'SE(3)' if space == 'se3' else 'R^3'} with sp's set-up " \
                  f"(registered as ``{label}``; settings: those of :class:`OmplPlanner`)."
    return cls


#: ``ompl-r3``: RRTConnect, translation only.
OmplR3Planner = planner_class("RRTConnect", "r3", "ompl-r3")
RRTPlanner = planner_class("RRT")
RRTConnectPlanner = planner_class("RRTConnect")
RRTstarPlanner = planner_class("RRTstar")
InformedRRTstarPlanner = planner_class("InformedRRTstar")
SORRTstarPlanner = planner_class("SORRTstar")
AORRTCPlanner = planner_class("AORRTC")
BITstarPlanner = planner_class("BITstar")
FMTPlanner = planner_class("FMT")
BFMTPlanner = planner_class("BFMT")
PRMPlanner = planner_class("PRM")
PRMstarPlanner = planner_class("PRMstar")
KPIECE1Planner = planner_class("KPIECE1")
BKPIECE1Planner = planner_class("BKPIECE1")
LBKPIECE1Planner = planner_class("LBKPIECE1")
