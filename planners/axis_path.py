"""Multi-segment removals made of straight moves along principal axes: the seed's "multi-path".

The part slides along one of the query's directions (its signed principal axes, the approach first,
then the world axes) until it touches something, turns, and slides again, until one slide carries
it out of the boundary. The positions where it may turn are found as it slides:

- the **contact** position, where the slide stops (located by bisection to a small fraction of the
  world's resolution, so that a part that fills a channel lines up with the channel that turns off
  it, as in an L-shaped slot);
- **side openings**: stretches of the slide where a small step sideways is free (a channel that
  branches off), the part turning at the middle of each stretch.

A best-first search over these positions (fewest segments first, then shortest) finds the path;
positions are merged on a grid of half the world's resolution. Slides are marched at the world's
resolution; the path found is re-validated segment by segment at the kit's fine resolution
(:func:`planners.kit.check_path`, what ``sp check`` does) and, should a segment fail there, the
search is run again with slides marched at that finer resolution. Rotations are not tried: that
is what the OMPL planners are for. The search stops after ``max_seconds`` (5 s), however long the query may take: it is the
cheap try that comes before OMPL.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from sp import clock
from sp import geometry as g
from sp.errors import PlanningError
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import begin, check_path, fine_resolution, query_directions

__all__ = ["AxisPathPlanner", "slide", "exit_distance_from"]


def exit_distance_from(world, name: str, position, direction) -> float:
    """How far the part, translated by ``position``, must move along the unit ``direction`` until its
    box is clear of the boundary (with a margin of one tolerance, rounded up to the world's unit)."""
    return world.exit_distance(name, direction, g.pose(position))


@dataclass(frozen=True)
class Slide:
    """One slide from a position along a direction."""

    free: float
    """Distance known free (the whole ``limit`` when nothing was hit)."""
    hit: bool
    blockers: frozenset[str]
    openings: tuple[tuple[float, np.ndarray], ...]
    """``(distance, side direction)`` where a side step is free: a place to turn."""
    checks: int


def slide(world, name: str, position, direction, limit: float, step: float, *, refine: int = 12,
          sides=(), probe: float | None = None, deadline: float | None = None) -> Slide:
    """March part ``name`` from ``position`` along ``direction`` by steps of ``step`` up to ``limit``.

    Stops at the first invalid pose and locates the contact by ``refine`` bisections. With ``sides``
    (unit vectors), each marched pose is also probed by a step of ``probe`` along each side
    direction, and each run of free probes gives one opening at its middle.
    """
    p0 = np.asarray(position, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    probe = 2.0 * step if probe is None else probe
    n = max(1, int(math.ceil(limit / step)))
    checks = 0
    runs: dict[int, list] = {k: [] for k in range(len(sides))}
    open_since: dict[int, float | None] = {k: None for k in range(len(sides))}
    free = limit
    hit = False
    blockers: frozenset[str] = frozenset()
    last = 0.0
    for i in range(1, n + 1):
        s = min(limit, i * step)
        pos = p0 + s * d
        checks += 1
        if not world.is_valid(name, g.pose(pos)):
            hit = True
            blockers = world.collisions(name, g.pose(pos))
            checks += 1
            lo, hi = last, s
            for _ in range(refine):
                mid = 0.5 * (lo + hi)
                checks += 1
                if world.is_valid(name, g.pose(p0 + mid * d)):
                    lo = mid
                else:
                    hi = mid
            free = lo
            break
        last = s
        for k, e in enumerate(sides):
            checks += 1
            ok = world.is_valid(name, g.pose(pos + probe * e))
            if ok and open_since[k] is None:
                open_since[k] = s
            elif not ok and open_since[k] is not None:
                runs[k].append((open_since[k], last - step))
                open_since[k] = None
        if deadline is not None and clock.now() > deadline:
            free = s
            break
    for k in range(len(sides)):
        if open_since[k] is not None:
            runs[k].append((open_since[k], last))
    openings = []
    for k, e in enumerate(sides):
        for a, b in runs[k]:
            openings.append((0.5 * (a + b), np.asarray(e, dtype=np.float64)))
    openings.sort(key=lambda o: o[0])
    return Slide(free, hit, blockers, tuple(openings), checks)


@dataclass
class AxisPathPlanner:
    """Slide until contact, turn, slide: a best-first search over turning positions (settings below)."""

    max_segments: int = 6
    """Most straight segments in a path (the last one leaves the boundary)."""
    max_nodes: int = 600
    """Most turning positions expanded per query."""
    max_directions: int = 12
    """Most directions used: the query's first, then the world axes."""
    world_axes: bool = True
    """Add the six world axis directions to the query's."""
    openings: bool = True
    """Also turn where a side channel opens along a slide, not only at contacts."""
    refine: int = 12
    """Bisection steps that locate a contact."""
    max_seconds: float = 5.0
    """Most seconds per query (within the query's own limit): this is the cheap deterministic try
    before OMPL, and on large meshes its slides and side probes are slow (on the ATA puzzle
    doublealpha its search took 10 to 17 s per part and found nothing)."""

    name = "axis-path"
    cost = 10

    def __post_init__(self) -> None:
        if self.max_segments < 2:
            raise PlanningError("axis-path: max_segments must be at least 2 (one turn)")
        if self.max_nodes < 1 or self.max_directions < 1 or self.refine < 0:
            raise PlanningError("axis-path: max_nodes and max_directions must be positive, refine not negative")
        if not self.max_seconds > 0:
            raise PlanningError("axis-path: max_seconds must be positive")

    # ------------------------------------------------------------------ protocol

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query, self.max_seconds)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        dirs = self._directions(query)
        result = None
        checks = 0  # this planner's own tally: the start pose checked by refusal is not counted
        for step in (world.resolution, fine_resolution(world)):
            found, blockers, n, expanded, timed_out = self._search(world, part, dirs, step,
                                                                   budget.deadline)
            checks += n
            if found is None:
                status = Status.TIMEOUT if timed_out else Status.BLOCKED
                result = RemovalResult(status, self.name, blockers=blockers, complete=False,
                                       seconds=budget.seconds, checks=checks,
                                       tried=(f"{self.name} ({expanded} positions)",),
                                       detail={"positions": expanded})
                break
            path, exit_dir = found
            pc = check_path(world, part, path)
            checks += pc.checks
            if pc.valid:
                return RemovalResult(Status.FOUND, self.name, path=path, direction=exit_dir,
                                     blockers=frozenset(), complete=False,
                                     seconds=budget.seconds, checks=checks,
                                     tried=(f"{self.name} ({len(path) - 1} segments)",),
                                     detail={"positions": expanded, "segments": len(path) - 1,
                                             "step": step})
            result = RemovalResult(Status.BLOCKED, self.name, blockers=blockers, complete=False,
                                   seconds=budget.seconds, checks=checks,
                                   tried=(f"{self.name} (path failed the fine check)",))
        return result

    # ------------------------------------------------------------------ search

    def _directions(self, query: RemovalQuery) -> list[np.ndarray]:
        return query_directions(query, world_axes=self.world_axes, limit=self.max_directions)

    def _search(self, world, part: str, dirs, step: float, deadline: float):
        """Best-first search; returns (path and exit direction or None, blockers, checks,
        positions expanded, timed out)."""
        grid = 0.5 * step
        start = np.zeros(3)
        # heap items: (segments, length, tie, position, parent index, arriving direction index)
        nodes: list[tuple[np.ndarray, int, int]] = [(start, -1, -1)]  # position, parent, dir
        heap = [(0, 0.0, 0, 0)]
        seen = {self._key(start, grid)}
        tie = 1
        checks = 0
        blockers: set[str] = set()
        expanded = 0
        while heap:
            if clock.now() > deadline:
                return None, frozenset(blockers), checks, expanded, True
            segs, length, _, idx = heapq.heappop(heap)
            pos, _, arrived = nodes[idx]
            expanded += 1
            if expanded > self.max_nodes:
                break
            for k, d in enumerate(dirs):
                if arrived >= 0 and abs(float(np.dot(d, dirs[arrived]))) > 1 - 1e-9:
                    continue  # straight on was this slide; straight back leads where we came from
                if clock.now() > deadline:
                    return None, frozenset(blockers), checks, expanded, True
                limit = exit_distance_from(world, part, pos, d)
                last_segment = segs + 1 >= self.max_segments
                sides = () if (last_segment or not self.openings) else \
                    tuple(e for e in dirs if abs(float(np.dot(e, d))) < 1e-6)
                sl = slide(world, part, pos, d, limit, step, refine=self.refine, sides=sides,
                           deadline=deadline)
                checks += sl.checks
                blockers |= sl.blockers
                if not sl.hit and sl.free >= limit - 1e-12:
                    end = pos + limit * d
                    chain = [end, pos]
                    j = idx
                    while nodes[j][1] >= 0:
                        j = nodes[j][1]
                        chain.append(nodes[j][0])
                    path = np.array([g.pose(p) for p in reversed(chain)])
                    path[0] = g.IDENTITY
                    return (path, d), frozenset(blockers), checks, expanded, False
                if last_segment:
                    continue
                stops = [sl.free] if sl.hit and sl.free > 0.5 * step else []
                stops += [s for s, _ in sl.openings if s > 0.5 * step]
                for s in stops:
                    p = pos + s * d
                    key = self._key(p, grid)
                    if key in seen:
                        continue
                    seen.add(key)
                    nodes.append((p, idx, k))
                    heapq.heappush(heap, (segs + 1, length + s, tie, len(nodes) - 1))
                    tie += 1
        return None, frozenset(blockers), checks, expanded, False

    @staticmethod
    def _key(p, grid: float) -> tuple[int, int, int]:
        return tuple(int(x) for x in np.round(p / grid))
