"""The planner kit: what every removal planner needs, so that a planner holds only its own idea.

A removal planner (see :mod:`sp.query` for the protocol) answers one :class:`sp.query.RemovalQuery`
with a :class:`sp.query.RemovalResult`. Around its own idea (which poses to try) every planner
needs the same few things, and they live here, once:

- a **budget** (:class:`Budget`): the query's deadline, cut to the planner's own ``max_seconds``
  if it has one, the planner's clock (for ``RemovalResult.seconds``) and the world's check counter
  (for ``RemovalResult.checks``); :meth:`Budget.sub` gives a stage its share;
- the **refusals** every single-part planner makes (:func:`refusal`: a group of parts, a part that
  collides where it is) and the query's **directions** as unit vectors (:func:`query_directions`,
  :func:`axis_lines`, :func:`direction_label`);
- **motion validation** of a path of poses (:func:`check_path`), discrete, with the world's motion
  check (:meth:`sp.world.World.check_motion`) at the *fine* resolution, a quarter of the world's
  (:func:`fine_resolution`; the world's resolution comes from the parts' sizes, see
  :class:`sp.world.World`): what ``sp check`` uses, so that a path that passes here passes there;
- **path improvement**: greedy shortcuts checked at that resolution (:func:`shortcut`), a failing
  motion split at valid midpoints (:func:`split_motion`), the straight move that takes a part out
  of the boundary from a pose (:func:`straight_exit`) and the direction of a path's last motion
  (:func:`exit_direction`);
- small geometry of the part and where it is held (:func:`corners`, :func:`bearings`,
  :func:`radius_about`).

``docs/example_planner.py`` is a complete planner written with this kit and :mod:`sp.query` only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sp import clock
from sp import geometry as g
from sp.geometry import direction_label
from sp.query import RemovalQuery, RemovalResult, Status

__all__ = ["Budget", "FINE_FACTOR", "fine_resolution", "PathCheck", "check_path", "shortcut",
           "split_motion", "straight_exit", "exit_direction", "refusal", "query_directions",
           "begin", "axis_lines", "direction_label", "corners", "bearings", "radius_about"]


# ------------------------------------------------------------------------------------ budget


@dataclass
class Budget:
    """A planner's time and work on one query: a deadline (``clock.now()``), the planner's
    clock (``clock.now()`` at its start) and the world's check counter at its start.

    Make it with :meth:`of` as the planner starts; test :meth:`expired` (or pass :attr:`deadline`
    to code that compares the clock itself) and give a stage its own, shorter budget with
    :meth:`sub`. :attr:`seconds` and :attr:`checks` are what the result reports."""

    deadline: float
    """Absolute ``clock.now()`` after which the planner must stop."""
    world: object = None
    """The world whose checks are counted (None: :attr:`checks` is 0)."""
    t0: float = field(default_factory=clock.now)
    checks0: int = 0

    @classmethod
    def of(cls, query: RemovalQuery, max_seconds: float | None = None, *,
           query_limit: bool = True) -> "Budget":
        """The budget of ``query``: the time it has left (:meth:`sp.query.RemovalQuery.time_left`),
        at most ``max_seconds`` (a planner's own cap, e.g. a cheap try before a costlier one).

        ``query_limit=False``: only the plan's deadline (``query.deadline``, none when it is None)
        bounds it, not the query's ``time_limit``: for the straight moves, which cost a few sweeps
        and which the search asks for even where a part has spent its query time."""
        t0 = clock.now()
        if query_limit:
            left = query.time_left() if max_seconds is None else min(query.time_left(), max_seconds)
            deadline = clock.now() + left
        else:
            deadline = math.inf if query.deadline is None else query.deadline
            if max_seconds is not None:
                deadline = min(deadline, clock.now() + max_seconds)
        world = query.world
        c0 = world.counters.checks if world is not None else 0
        return cls(deadline, world, t0, c0)

    def left(self) -> float:
        """Seconds left (never negative; infinite without a deadline)."""
        return max(0.0, self.deadline - clock.now())

    def expired(self) -> bool:
        return clock.now() > self.deadline

    def sub(self, seconds: float) -> "Budget":
        """A budget for one stage: at most ``seconds`` from now, within this one (same clock and
        check counter)."""
        return Budget(min(self.deadline, clock.now() + seconds), self.world, self.t0, self.checks0)

    @property
    def seconds(self) -> float:
        """Seconds since the planner started."""
        return clock.now() - self.t0

    @property
    def checks(self) -> int:
        """Pose checks the world has made since the planner started."""
        return self.world.counters.checks - self.checks0 if self.world is not None else 0


# ------------------------------------------------------------------------------------ the query


def refusal(name: str, query: RemovalQuery, t0: float) -> RemovalResult | None:
    """The answer of a single-part planner that cannot take this query, or None: a group of parts
    (they move straight only), or a part that collides at its assembled pose (``INVALID_START``
    with the parts it hits). ``t0``: the planner's ``clock.now()`` at the start
    (:attr:`Budget.t0`)."""
    if not isinstance(query.part, str):
        return RemovalResult(Status.BLOCKED, name, seconds=clock.now() - t0,
                             tried=(f"{name} (groups move straight only)",))
    hits = query.world.collisions(query.part, g.IDENTITY)
    if hits:
        return RemovalResult(Status.INVALID_START, name, blockers=hits, complete=True,
                             seconds=clock.now() - t0, checks=1, tried=("start pose",))
    return None


def begin(name: str, query: RemovalQuery, max_seconds: float | None = None
          ) -> tuple["Budget", RemovalResult | None]:
    """The start of a single-part planner's ``plan``: its :class:`Budget` and, when it cannot
    take the query, the answer to give at once (:func:`refusal`)::

        budget, refused = begin(self.name, query, self.max_seconds)
        if refused is not None:
            return refused
    """
    budget = Budget.of(query, max_seconds)
    return budget, refusal(name, query, budget.t0)


def query_directions(query: RemovalQuery, *, world_axes: bool = True, limit: int | None = None) -> list:
    """The query's directions as unit vectors, best first, then (``world_axes``) the six world
    axis directions, without repeats; at most ``limit``."""
    cands = list(query.directions)
    if world_axes:
        cands += [s * e for e in np.eye(3) for s in (1.0, -1.0)]
    out: list = []
    for d in cands:
        u = g.unit(d)
        if all(float(np.dot(u, o)) < 1 - 1e-9 for o in out):
            out.append(u + 0.0)
    return out[:limit] if limit is not None else out


def axis_lines(directions, n: int) -> list[np.ndarray]:
    """The first ``n`` distinct lines among ``directions`` (a direction and its opposite are one
    line; lines within 8 degrees are one), completed by the world axes."""
    out: list[np.ndarray] = []
    for d in list(directions) + [np.eye(3)[k] for k in range(3)]:
        u = g.unit(d)
        if all(abs(float(np.dot(u, o))) < 0.99 for o in out):
            out.append(u + 0.0)
        if len(out) >= n:
            break
    return out


# ------------------------------------------------------------------------------------ geometry


def corners(box: g.Box) -> np.ndarray:
    """The eight corners ``(8, 3)`` of a box."""
    lo, hi = box.lo, box.hi
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def bearings(world, name: str) -> list[tuple[str, g.Box]]:
    """Where the part bears on the present parts: ``(other part, overlap box)`` for each present
    part whose box meets the part's, widened by two tolerances, in the world's order of names."""
    box = world.part_box(name)
    pad = 2 * world.tolerance
    present = world.present
    out = []
    for other in world.names:
        if other == name or other not in present:
            continue
        ob_ = world.part_box(other)
        lo = np.maximum(box.lo, ob_.lo - pad)
        hi = np.minimum(box.hi, ob_.hi + pad)
        if np.all(hi >= lo):
            out.append((other, g.Box(lo, hi)))
    return out


def radius_about(world, name: str, point) -> float:
    """The part's radius about ``point``: the farthest corner of its box (at least 1e-9)."""
    return max(float(np.max(np.linalg.norm(corners(world.part_box(name)) - point, axis=1))), 1e-9)


# ------------------------------------------------------------------------------------ validation

#: The fine resolution is the world's resolution over this: what ``sp check`` uses.
FINE_FACTOR = 4


def fine_resolution(world) -> float:
    """The resolution every returned path is checked at: a quarter of the world's (``sp check``'s)."""
    return world.resolution / FINE_FACTOR


@dataclass(frozen=True)
class PathCheck:
    """The world's motion check of a path, motion by motion."""

    bad: tuple[int, ...]
    """Indices of the motions that failed (the first only, when the check stopped there)."""
    blockers: frozenset[str]
    """Present parts met by the failing motions (at their first invalid pose)."""
    last_valid: float
    """Fraction of the first failing motion known valid from its start (1.0 when all are valid)."""
    checks: int

    @property
    def valid(self) -> bool:
        return not self.bad

    @property
    def first_bad(self) -> int | None:
        return self.bad[0] if self.bad else None


def check_path(world, part: str, path, resolution: float | None = None, *,
               first_only: bool = True) -> PathCheck:
    """Check each motion of ``path`` (poses ``(k, 7)``) with the world's motion check at
    ``resolution`` (default :func:`fine_resolution`). ``first_only``: stop at the first failing
    motion (cheaper); else check every motion and report all that fail."""
    res = fine_resolution(world) if resolution is None else resolution
    bad: list[int] = []
    blockers: set[str] = set()
    last = 1.0
    checks = 0
    for k, (a, b) in enumerate(zip(path[:-1], path[1:])):
        mc = world.check_motion(part, a, b, resolution=res)
        checks += mc.checks
        if not mc.valid:
            if not bad:
                last = mc.last_valid
            bad.append(k)
            blockers |= mc.blockers
            if first_only:
                break
    return PathCheck(tuple(bad), frozenset(blockers), last, checks)


# ------------------------------------------------------------------------------------ improvement


def shortcut(world, part: str, path, resolution: float | None = None,
             deadline: float | None = None) -> np.ndarray:
    """Greedy shortcuts checked by the world at ``resolution`` (default :func:`fine_resolution`):
    from each kept pose, the farthest later pose it reaches in one valid motion (found by halving
    the jump; deterministic). The ends are kept; every motion of the result has been checked. After
    ``deadline`` (``clock.now()``) the rest of the path is kept as it is."""
    res = fine_resolution(world) if resolution is None else resolution
    path = np.asarray(path, dtype=np.float64)
    if len(path) <= 2:
        return path
    out = [path[0]]
    i, n = 0, len(path)
    while i < n - 1:
        j = n - 1
        while j > i + 1:
            if deadline is not None and clock.now() > deadline:
                j = i + 1
                break
            if world.check_motion(part, path[i], path[j], resolution=res).valid:
                break
            j = i + 1 + (j - i - 1) // 2
        out.append(path[j])
        i = j
    return np.array(out)


def split_motion(world, part: str, a, b, resolution: float, depth: int = 10):
    """The motion ``a`` -> ``b`` as poses whose motions all pass the world's check at
    ``resolution``, made by inserting midpoints (valid ones only); None when a midpoint is invalid
    (a real obstacle, not a graze between samples)."""
    if world.check_motion(part, a, b, resolution=resolution).valid:
        return np.array([a, b])
    if depth <= 0:
        return None
    mid = g.interpolate(a, b, 0.5)
    if not world.is_valid(part, mid):
        return None
    left = split_motion(world, part, a, mid, resolution, depth - 1)
    if left is None:
        return None
    right = split_motion(world, part, mid, b, resolution, depth - 1)
    if right is None:
        return None
    return np.vstack([left, right[1:]])


def straight_exit(world, part: str, pose, direction, resolution: float | None = None, *,
                  must_leave: bool = False):
    """The pose straight out along the unit ``direction`` from ``pose`` (just outside the
    boundary), when that motion passes the world's check at ``resolution`` (default
    :func:`fine_resolution`); else None. ``must_leave``: also None when the end pose is not
    outside the boundary."""
    res = fine_resolution(world) if resolution is None else resolution
    d = np.asarray(direction, dtype=np.float64)
    dist = world.exit_distance(part, d, pose)
    end = np.array(pose, dtype=np.float64)
    end[:3] = end[:3] + dist * d
    if must_leave and not world.outside_boundary(part, end):
        return None
    if world.check_motion(part, pose, end, resolution=res).valid:
        return end
    return None


def exit_direction(path, fallback) -> np.ndarray:
    """The unit direction of the last motion of ``path`` (the approach the robot works from), or
    ``fallback`` where that motion does not translate the part."""
    d = path[-1][:3] - path[-2][:3]
    n = float(np.linalg.norm(d))
    return d / n if n > 0 else np.asarray(fallback, dtype=np.float64)
