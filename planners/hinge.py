"""Removals that slide along a pin and swing about a hinge on it: a grid search in two dimensions.

A part held on a pin (a clevis, a lever on its axle, a door on its hinge pin, a bracket hooked on a
bolt) often cannot leave by straight moves, and the way out that it has is a narrow passage for
sampling in SE(3): it slides along the pin until one end of its bearing is free, swings about the
other end (the hinge), and slides out. Seen from the right point the motion has two degrees of
freedom only, the slide ``s`` along the pin and the turn ``theta`` about an axis through the hinge,
and in that plane the passage is wide: on the ATA assembly ``general/11356`` (a body on a pin with
two collars) OMPL's RRTConnect in R^4 needs tens of seconds and often fails in 120, while this
search finds the way in a few hundred checks once it swings about the right point.

The planner poses one small problem per **candidate** ``(slide axis d, rotation axis a, hinge c)``:

- **pins**: each present part that the moving part touches (their boxes overlap, widened by two
  tolerances) is a pin; its overlap with the moving part's box is where the part bears on it;
- **slide axes** are the query's first three axis lines (the part's principal axes, the approach
  first), the one along which the bearing is longest (the pin's axis) first;
- **rotation axes** are the other two lines (a swing across the pin) and the slide axis itself (a
  turn about the pin while sliding: a screw, a bayonet); the swings come first;
- **hinges** lie on the line along ``d`` through the bearing's centre, spaced by ``pivot_step``
  times the world's resolution from the ends of the bearing inwards, both ends in turn, ``per_end``
  of them at each end: a part held at two places swings about the one it still bears on, near an
  end. The hinge must be found to within about the world's resolution (on 11356 the way out exists
  for hinges 0.053 to 0.068 from one end of the bearing, a window 2.3 % of its length, and for none
  of 12 others tried along it); then the screw, one candidate about the bearing's centre.

Each candidate is a best-first search over the grid ``(i, j)`` -> pose: turn by ``j * dtheta``
about ``a`` through ``c``, then slide by ``i * ds`` along ``d``, with ``ds`` the world's resolution
and ``dtheta`` the resolution over the part's radius about ``c`` (no point of the part moves by more
than the resolution between neighbours, so checking each cell is the world's motion check at its
resolution). Cells closer to the nearer straight exit along ``d`` are expanded first; the search
ends when the part's box is clear of the boundary, when the cells reachable from the start are
exhausted (this candidate has no way out: typically in a hundred checks or so), or after
``max_cells`` checks. The path found is checked by the world at a quarter of its resolution (what
``sp check`` does); where a motion fails there, the candidate is searched again on a grid twice as
fine; then the path is shortened by shortcuts checked at that resolution. The whole query stops
after ``max_seconds``.

The search is deterministic (no sampling): the same inputs give the same path. It answers "no"
for parts that are not held on a pin or whose way out needs more than a slide and a swing; its
cost (20) puts it after ``axis-path`` and before OMPL.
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

from .kit import (axis_lines, bearings, begin, check_path, corners, exit_direction, fine_resolution,
    radius_about, shortcut)

__all__ = ["HingePlanner", "Candidate", "candidates"]


@dataclass(frozen=True)
class Candidate:
    """One slide-and-swing problem."""

    slide: np.ndarray
    """Unit slide axis ``d`` (the part moves along ``+d`` and ``-d``)."""
    axis: np.ndarray
    """Unit rotation axis ``a`` (equal to ``slide`` for a screw)."""
    hinge: np.ndarray
    """The point ``c`` the rotation axis passes through (assembled coordinates)."""
    pin: str
    """The part it is held on."""

    @property
    def screw(self) -> bool:
        return abs(float(np.dot(self.slide, self.axis))) > 1 - 1e-9


def _bearings(world, name: str) -> list[tuple[str, g.Box]]:
    """The kit's :func:`planners.kit.bearings`, the largest overlap first."""
    out = bearings(world, name)
    out.sort(key=lambda t: (-float(np.prod(t[1].hi - t[1].lo + world.tolerance)), t[0]))
    return out


def candidates(world, name: str, directions, pivot_step: float = 0.5, screws: bool = True,
               per_end: int = 8) -> list[Candidate]:
    """The candidates of one query, in the order they are tried (see the module docstring)."""
    lines = axis_lines(directions, 3)
    step = max(pivot_step * world.resolution, 1e-12)
    out: list[Candidate] = []
    for pin, bear in _bearings(world, name):
        cs = corners(bear)
        centre = 0.5 * (bear.lo + bear.hi)
        extent = [float(np.ptp(cs @ d)) for d in lines]
        for k in sorted(range(len(lines)), key=lambda k: (-extent[k], k)):
            d = lines[k]
            proj = cs @ d
            lo, hi = float(proj.min()), float(proj.max())
            mid = float(centre @ d)
            us: list[float] = []
            n = min(int(math.floor((hi - lo) / step + 1e-9)) // 2 + 1, int(per_end))
            for i in range(n):
                for u in (lo + i * step, hi - i * step):
                    if all(abs(u - v) > 0.5 * step for v in us):
                        us.append(u)
            others = [a for j, a in enumerate(lines) if j != k]
            for u in us:
                for a in others:
                    out.append(Candidate(d, a, centre + (u - mid) * d, pin))
            if screws:
                out.append(Candidate(d, d, centre, pin))
    return out


@dataclass
class HingePlanner:
    """Slide along a pin and swing about a hinge on it (settings below; see the module docstring)."""

    max_seconds: float = 10.0
    """Most seconds per query (within the query's own limit)."""
    max_cells: int = 3000
    """Most cells checked per candidate (a candidate whose reachable cells are not exhausted by then
    is given up)."""
    pivot_step: float = 0.5
    """Spacing of the hinges along a pin, in world resolutions."""
    per_end: int = 8
    """Hinges tried from each end of a bearing inwards (8 at half a resolution: the outer four
    resolutions of each end)."""
    screws: bool = True
    """Also turn about the slide axis itself (screws, bayonets)."""
    max_rotation_deg: float = 180.0
    """Largest swing tried, each way."""

    name = "hinge"
    cost = 20

    def __post_init__(self) -> None:
        if not self.max_seconds > 0:
            raise PlanningError("hinge: max_seconds must be positive")
        if int(self.max_cells) < 1:
            raise PlanningError("hinge: max_cells must be at least 1")
        if int(self.per_end) < 1:
            raise PlanningError("hinge: per_end must be at least 1")
        self.per_end = int(self.per_end)
        if not self.pivot_step > 0:
            raise PlanningError("hinge: pivot_step must be positive (world resolutions)")
        if not 0 < self.max_rotation_deg <= 180:
            raise PlanningError("hinge: max_rotation_deg must be in (0, 180]")
        self.max_cells = int(self.max_cells)

    # ------------------------------------------------------------------ protocol

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query, self.max_seconds)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        deadline = budget.deadline
        cands = candidates(world, part, query.directions, self.pivot_step, self.screws, self.per_end)
        blockers: set[str] = set()
        tried = 0
        timed_out = False
        for cand in cands:
            if budget.expired():
                timed_out = True
                break
            tried += 1
            path, timed_out = self._candidate(world, part, cand, deadline, blockers)
            if path is not None:
                path = shortcut(world, part, path, fine_resolution(world), deadline)
                swing = 2.0 * math.degrees(max(math.acos(min(1.0, abs(float(p[3])))) for p in path))
                return RemovalResult(
                    Status.FOUND, self.name, path=path,
                    direction=exit_direction(path, cand.slide),
                    blockers=frozenset(blockers), complete=False, seconds=budget.seconds,
                    checks=budget.checks,
                    tried=(f"{self.name} ({tried} of {len(cands)} hinges)",),
                    detail={"candidates": len(cands), "tried": tried, "pin": cand.pin,
                            "slide": [float(v) for v in cand.slide],
                            "axis": [float(v) for v in cand.axis],
                            "hinge": [float(v) for v in cand.hinge], "screw": cand.screw,
                            "max_rotation_deg": round(swing, 3)})
            if timed_out:
                break
        status = Status.TIMEOUT if timed_out else Status.BLOCKED
        return RemovalResult(status, self.name, blockers=frozenset(blockers), complete=False,
                             seconds=budget.seconds, checks=budget.checks,
                             tried=(f"{self.name} ({tried} of {len(cands)} hinges)",),
                             detail={"candidates": len(cands), "tried": tried})

    # ------------------------------------------------------------------ one candidate

    def _candidate(self, world, part: str, cand: Candidate, deadline: float, blockers: set):
        """A path for one candidate, valid at the fine resolution, or None; and whether time ran out."""
        for refine in (1, 2):
            path, timed_out = self._search(world, part, cand, refine, deadline, blockers)
            if path is None:
                return None, timed_out
            if check_path(world, part, path, first_only=False).valid:  # every motion, as ever
                return path, False
        return None, False

    def _search(self, world, part: str, cand: Candidate, refine: int, deadline: float, blockers: set):
        """Best-first search over the candidate's grid (``refine`` times finer than the world's
        resolution); the path of cell poses or None, and whether time ran out."""
        d = np.asarray(cand.slide, dtype=np.float64)
        a = np.asarray(cand.axis, dtype=np.float64)
        c = np.asarray(cand.hinge, dtype=np.float64)
        r = radius_about(world, part, c)
        ds = world.resolution / refine
        dth = ds / r
        jmax = int(math.floor(math.radians(self.max_rotation_deg) / dth + 1e-9))
        ex_p = world.exit_distance(part, d)
        ex_m = world.exit_distance(part, -d)
        imax = int(math.ceil((max(ex_p, ex_m) + 2 * r) / ds))
        rots: dict[int, np.ndarray] = {}

        def pose(i: int, j: int) -> np.ndarray:
            q = rots.get(j)
            if q is None:
                q = rots[j] = g.quat_from_axis_angle(a, j * dth)
            rc = g.quat_matrix(q) @ c
            return np.concatenate([c - rc + (i * ds) * d, q])

        def h(i: int) -> float:
            s = i * ds
            return max(0.0, min(ex_p - s, ex_m + s))

        parent: dict[tuple[int, int], tuple[int, int] | None] = {(0, 0): None}
        heap = [(h(0), 0, 0, 0, 0)]
        tie = 1
        checks = 0
        budget = self.max_cells * refine * refine
        invalid = 0
        while heap:
            _, _, _, i, j = heapq.heappop(heap)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                cell = (i + di, j + dj)
                if cell in parent or abs(cell[1]) > jmax or abs(cell[0]) > imax:
                    continue
                if checks >= budget:
                    return None, False
                if checks % 32 == 0 and clock.now() > deadline:
                    return None, True
                p = pose(*cell)
                checks += 1
                if not world.is_valid(part, p):
                    parent[cell] = None
                    if invalid < 8:  # who is in the way (a sample)
                        invalid += 1
                        blockers.update(world.collisions(part, p))
                    continue
                parent[cell] = (i, j)
                if world.outside_boundary(part, p):
                    chain = [cell]
                    while parent[chain[-1]] is not None:
                        chain.append(parent[chain[-1]])
                    path = np.array([pose(*x) for x in reversed(chain)])
                    path[0] = g.IDENTITY
                    return path, False
                heapq.heappush(heap, (h(cell[0]), abs(cell[1]), tie, cell[0], cell[1]))
                tie += 1
        return None, False
