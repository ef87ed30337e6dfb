"""Narrow passages by relaxation: a way out found where the parts are eroded further, then bent back
into the world as it is, one level at a time.

A part that leaves through a passage barely wider than itself (the ATA wire puzzles: a tube that
must pass a gap in another with a few hundredths of its radius to spare) is a needle in a haystack
for sampling in SE(3): on ``puzzle/alpha`` at 32 times sp's default tolerance RRTConnect finds
nothing in 100 s, while at 128 times (each tube eroded by a fifth of its radius more) it finds a
way in half a second. The way through the wider passage is most of the way through the narrow one
(the passage is the same, only its walls have moved back), so this planner

1. **relaxes**: builds collision worlds of the same assembly and present parts at tolerances
   ``tolerance * factor**k``, ``k = 1 .. K``, the largest at most ``max_relax`` of the boundary's
   diagonal (each world's meshes eroded by half its tolerance, :mod:`sp.world`; built once per
   tolerance and kept, a few tenths of a second each);
2. **seeks** a way out in the most relaxed world with OMPL (:class:`planners.ompl_se3.OmplPlanner`,
   the quick SE(3) stage and then SE(3); a quarter of the run's time at most);
3. **grows** the walls back: the path found at level ``k + 1`` is cut into steps of the world's
   resolution and carried into the world at level ``k``: each pose that now collides is *retracted*
   to a valid pose nearby (first by the correction its predecessor needed, then by random
   perturbations of growing size, the smallest that is valid kept), and each motion that now
   collides between two valid poses is split at valid midpoints or reconnected by a short OMPL
   query between its ends (:meth:`planners.ompl_se3.OmplPlanner.reconnect`). Level 0 is the query's
   own world, with motions checked at a quarter of its resolution (what ``sp check`` does), so the
   path returned is valid by the same checks as every other planner's. It is then shortened by
   shortcuts checked at that resolution.

What a level reached is kept (per assembly, present parts and part): a run cut short resumes at
the finest level it reached, as the search's deepening gives the part more time, and a failed
retraction is tried again with other random perturbations. The relaxed worlds share the query
world's counters, so their checks count in the plan's collision checks and on the work clock
(``--reproducible``). The random perturbations are drawn from a generator seeded by the query's
seed, the part and the level: the search is deterministic on the work clock.

It answers "not found" (a time-out) where no way out exists even in the most relaxed world within
its share of the time, or where the walls could not be grown back within the query's time; it
never answers "blocked" for a part (a relaxed world proves nothing about the real one).

Not in the default chain (``sp plan --planner straight,...,ompl-se3,relax`` runs it). Measured on
the ATA puzzles at 32 times the default tolerance (the tolerance ladder's last rung), 100 s a
query: alone it took ``abc_light`` out in 4 of 4 seeds (10 to 34 s; RRTConnect in SE(3) alone, 3
of 5) and ``key_light_1`` in none of 3 (RRTConnect: 2 of 5), its paths being carried down from 64
times the tolerance but not to 32; in the default chain after ``ompl-se3`` it took time from OMPL
and lost ``alpha`` at seed 0 (puzzles 3/7 against 4/7).
"""

from __future__ import annotations

import logging
import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from sp import clock
from sp import geometry as g
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import Budget, begin, check_path, exit_direction, fine_resolution, shortcut, straight_exit
from .ompl_se3 import OmplPlanner

__all__ = ["RelaxPlanner"]

log = logging.getLogger("sp")


@dataclass
class RelaxPlanner:
    """A way out found in relaxed (further eroded) worlds and grown back into the query's world
    (see the module docstring)."""

    factor: float = 2.0
    """Ratio of the tolerances of neighbouring levels."""
    max_relax: float = 0.02
    """The most relaxed tolerance, as a fraction of the boundary's diagonal."""
    seek_share: float = 0.25
    """Most of a run's time given to seeking a way out in the most relaxed world."""
    samples: int = 24
    """Random perturbations tried per size when a pose is retracted."""
    sizes: int = 7
    """Sizes of perturbation tried (each twice the last), from the difference of the two levels'
    erosions."""
    retries: int = 3
    """Tries of one level (other random perturbations) before seeking another way out."""
    lookahead: tuple = (4, 16, 64)
    """Steps ahead on the guide that a pose held back behind a wall is joined to (by OMPL), in turn."""
    max_joins: int = 6
    """Most OMPL joins tried in carrying a path one level."""
    reconnect_seconds: float = 0.5
    """Most seconds of one OMPL reconnection of a motion."""
    max_poses: int = 20000
    """Most poses of a path carried from one level to the next."""
    _kept: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _worlds: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    name = "relax"
    cost = 110

    def __post_init__(self) -> None:
        from sp.errors import PlanningError
        if not self.factor > 1:
            raise PlanningError("factor must be more than 1")
        if not 0 < self.max_relax < 1:
            raise PlanningError("max_relax must be a fraction of the boundary's diagonal, in (0, 1)")
        if not 0 < self.seek_share <= 1:
            raise PlanningError("seek_share must be in (0, 1]")
        if int(self.samples) < 1 or int(self.sizes) < 1 or int(self.max_poses) < 2:
            raise PlanningError("samples, sizes and max_poses must be positive")
        self._seeker = OmplPlanner(stages=("quick", "se3"), shares=(1.0, 3.0))
        self._joiner = OmplPlanner()

    # ------------------------------------------------------------------ protocol

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        tols = self._levels(world)
        detail: dict = {"levels": [float(t) for t in tols], "reached": None}
        label = f"{self.name} ({len(tols) - 1} levels to {tols[-1]:.3g})"
        if len(tols) < 2:
            return RemovalResult(Status.TIMEOUT, self.name, complete=False, seconds=budget.seconds,
                                 checks=budget.checks, tried=(label,), detail=detail)
        key = (id(world.assembly), world.present, part)
        self._kept = {k: v for k, v in self._kept.items() if k[:2] == key[:2]}  # other present sets: done
        # the state holds the assembly, so that its id is not reused while the state is kept
        state = self._kept.setdefault(key, {"paths": {}, "tries": 0, "fails": 0, "seeks": 0,
                                            "assembly": world.assembly})
        blockers: set[str] = set()
        try:
            path = self._run(query, world, part, tols, state, budget, blockers)
        finally:
            reached = [t for t in tols if round(t, 15) in state["paths"]]
            detail["reached"] = min(reached) if reached else None
            detail["tries"] = state["tries"]
        if path is None:
            return RemovalResult(Status.TIMEOUT, self.name, blockers=frozenset(blockers), complete=False,
                                 seconds=budget.seconds, checks=budget.checks, tried=(label,), detail=detail)
        self._kept.pop(key, None)
        return RemovalResult(Status.FOUND, self.name, path=path, direction=exit_direction(path, (0.0, 0.0, 1.0)),
                             blockers=frozenset(blockers), complete=False, seconds=budget.seconds,
                             checks=budget.checks, tried=(label,), detail=detail)

    # ------------------------------------------------------------------ levels

    def _levels(self, world) -> list[float]:
        """The tolerances, the query world's first, then each ``factor`` times the last, up to
        ``max_relax`` of the boundary's diagonal."""
        top = self.max_relax * world.boundary.diagonal
        out = [float(world.tolerance)]
        while out[-1] * self.factor <= top * (1 + 1e-9):
            out.append(out[-1] * self.factor)
        return out

    def _world(self, world, tol: float):
        """The world of ``world``'s assembly at tolerance ``tol``, with its present parts and
        counters (built once per tolerance)."""
        if tol == world.tolerance:
            return world
        from sp.world import World
        key = (id(world.assembly), round(tol, 15))
        w = self._worlds.get(key)
        if w is None or w.assembly is not world.assembly:
            self._worlds = {k: v for k, v in self._worlds.items() if k[0] == key[0]}
            w = World(world.assembly, tolerance=tol, broadphase=world.broadphase,
                      max_allowance=world.max_allowance)
            self._worlds[key] = w
        w.present_mask[:] = world.present_mask
        w.counters = world.counters  # their checks are the query's work
        return w

    # ------------------------------------------------------------------ the run

    def _run(self, query, world, part, tols, state, budget: Budget, blockers: set):
        """The levels from the finest one reached (in this or an earlier run, at this or another
        rung of the tolerance ladder: the levels are the same tolerances) down to the query's,
        until the time is up. A level that fails ``retries`` times in a row sends the run back to
        seek another way out (another seed)."""
        paths = state["paths"]
        fine = fine_resolution(world)
        while budget.left() > 0:
            have = [k for k, t in enumerate(tols) if round(t, 15) in paths]
            if not have:
                # seek a way out where the passage is widest
                top = len(tols) - 1
                wk = self._world(world, tols[top])
                seek = budget.sub(self.seek_share * budget.left())
                q = RemovalQuery(part, wk, query.directions, query.approach, max(seek.left(), 1e-3),
                                 query.seed + 7919 * state["seeks"], seek.deadline)
                state["seeks"] += 1
                r = self._seeker.plan(q)
                blockers.update(r.blockers)
                if r.status is Status.INVALID_START:
                    return None  # not even the assembled pose is free there: nothing to carry
                if not r.found:
                    continue
                paths[round(tols[top], 15)] = np.asarray(r.path, dtype=np.float64)
                have = [top]
            level = min(have)
            path = paths[round(tols[level], 15)]
            if level == 0 and check_path(world, part, path, fine).valid:
                return shortcut(world, part, path, fine, budget.deadline)
            k = max(level - 1, 0)  # level 0 reached at a coarser resolution: once more, finely
            state["tries"] += 1
            rng = np.random.default_rng(zlib.crc32(f"{query.seed}:{part}:{k}:{state['tries']}".encode()))
            grown = self._grow(world, part, path, tols[level], tols[k], budget, rng)
            if grown is None:
                state["fails"] += 1
                if state["fails"] >= self.retries:
                    log.info("relax: %s not carried to tolerance %.3g in %d tries; seeking another way",
                             part, tols[k], state["fails"])
                    paths.clear()
                    state["fails"] = 0
                continue
            state["fails"] = 0
            paths[round(tols[k], 15)] = grown
            log.info("relax: %s carried to tolerance %.3g", part, tols[k])
        return None

    def _grow(self, world, part, path, wide: float, tol: float, budget: Budget, rng):
        """``path`` (valid at tolerance ``wide``) carried into the world at ``tol``, or None."""
        wk = self._world(world, tol)
        last = tol == world.tolerance
        res = fine_resolution(world) if last else wk.resolution
        poses = self._steps(wk, part, path, fine_resolution(wk))
        if poses is None:
            log.debug("relax: %s: a path of more than %d steps at tolerance %.3g", part, self.max_poses, tol)
            return None
        centre = wk.part_box(part).center
        radius = max(float(np.max(np.linalg.norm(wk.vertices(part) - centre, axis=1))), wk.unit)
        sigma0 = max(0.5 * (wide - tol), wk.unit)
        out = [np.array(g.IDENTITY, dtype=np.float64)]
        corr = np.array(g.IDENTITY, dtype=np.float64)  # the last correction, applied before the pose
        lag_max = 4.0 * sigma0 + fine_resolution(wk)
        joins = 0
        i = 1
        while i < len(poses):
            if budget.left() <= 0:
                log.debug("relax: %s: out of time at %d of %d poses", part, i, len(poses))
                return None
            p = poses[i]
            q = self._retract(wk, part, p, corr, out[-1], centre, radius, sigma0, rng, res)
            if q is not None and wk.segment_length(part, p, q) <= lag_max:
                out.append(q)
                corr = g.compose(q, g.inverse(p))
                i += 1
                continue
            # held back behind a wall that the guide passes: an OMPL query from here to a valid
            # pose near the guide further on (a few steps, then more)
            joined = False
            for ahead in (self.lookahead if joins < self.max_joins else ()):
                joins += 1
                j = min(i + ahead, len(poses) - 1)
                target = self._nearest_valid(wk, part, poses[j], centre, radius, sigma0, rng)
                if target is None:
                    continue
                piece = self._joiner.reconnect(wk, part, out[-1], target,
                                               min(budget.deadline, clock.now() + self.reconnect_seconds),
                                               seed=int(rng.integers(1, 2**31 - 1)))
                if piece is not None:
                    out.extend(np.asarray(piece[1:], dtype=np.float64))
                    corr = g.compose(target, g.inverse(poses[j]))
                    i = j + 1
                    joined = True
                    break
            if not joined:
                if q is None:
                    log.debug("relax: %s: stuck at %d of %d poses at tolerance %.3g", part, i, len(poses), tol)
                    return None
                out.append(q)  # follow the wall, lagging
                corr = g.compose(q, g.inverse(p))
                i += 1
        if not wk.outside_boundary(part, out[-1]):
            # the corrections moved the end back inside: on along the last motion, else any axis
            d = out[-1][:3] - out[-2][:3]
            dirs = ([g.unit(d)] if np.linalg.norm(d) > 1e-12 else []) + [s * e for e in np.eye(3) for s in (1, -1)]
            end = next((e for e in (straight_exit(wk, part, out[-1], u, res, must_leave=True) for u in dirs)
                        if e is not None), None)
            if end is None:
                log.debug("relax: %s: the path's end was moved back inside the boundary", part)
                return None
            out.append(end)
        return np.array(out)

    def _steps(self, wk, part, path, step: float):
        """``path`` with each motion cut so that no point of the part moves more than ``step``."""
        out = [np.asarray(path[0], dtype=np.float64)]
        for a, b in zip(path[:-1], path[1:]):
            n = max(1, int(math.ceil(wk.segment_length(part, a, b) / step)))
            for j in range(1, n + 1):
                out.append(g.interpolate(a, b, j / n) if n > 1 else np.asarray(b, dtype=np.float64))
            if len(out) > self.max_poses:
                return None
        return out

    def _candidates(self, base, centre, radius, sigma, rng):
        """Random perturbations of pose ``base`` of size ``sigma`` (turns about the part's centre
        and shifts), nearest first, as ``(size, pose)``."""
        c = g.transform_points(base, centre[None, :])[0]  # the part's centre at that pose
        out = []
        for _ in range(int(self.samples)):
            dt = rng.normal(0.0, sigma, 3)
            wv = rng.normal(0.0, sigma / radius, 3)
            ang = float(np.linalg.norm(wv))
            dq = g.quat_from_axis_angle(wv / ang, ang) if ang > 1e-15 else np.array([1.0, 0.0, 0.0, 0.0])
            turn = g.pose(c - g.quat_matrix(dq) @ c + dt, dq)  # x -> dR (x - c) + c + dt
            out.append((float(np.linalg.norm(dt)) + ang * radius, g.compose(turn, base)))
        out.sort(key=lambda x: x[0])
        return out

    def _retract(self, wk, part, p, corr, prev, centre, radius, sigma0, rng, res):
        """A pose near the guide pose ``p`` that is valid and that ``prev`` reaches by a valid
        motion (at ``res``): ``p`` itself, else ``p`` corrected as its predecessor was, else the
        one nearest ``p`` of random perturbations of the two, of sizes ``sigma0`` doubling (the
        correction is drawn back to the guide wherever the walls allow); None."""
        base = g.compose(corr, p)

        def ok(q) -> bool:
            return wk.is_valid(part, q) and wk.check_motion(part, prev, q, resolution=res).valid

        if ok(p):
            return p
        if ok(base):
            return base
        sigma = sigma0
        for _ in range(int(self.sizes)):
            cands = [c for _, c in self._candidates(base, centre, radius, sigma, rng)]
            cands += [c for _, c in self._candidates(p, centre, radius, sigma, rng)]
            cands.sort(key=lambda c: wk.segment_length(part, p, c))
            for cand in cands:
                if ok(cand):
                    return cand
            sigma *= 2.0
        return None

    def _nearest_valid(self, wk, part, base, centre, radius, sigma0, rng):
        """The nearest valid of random perturbations of ``base`` (``base`` itself if valid)."""
        if wk.is_valid(part, base):
            return base
        sigma = sigma0
        for _ in range(int(self.sizes)):
            for _, cand in self._candidates(base, centre, radius, sigma, rng):
                if wk.is_valid(part, cand):
                    return cand
            sigma *= 2.0
        return None
