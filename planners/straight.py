"""Straight removals: the seed's extrusion-and-interference check.

For each direction of the query (the part's principal axes and their opposites, in the seed's order:
most-shared and longest first), the part is moved straight to just outside the boundary; the world's
swept check finds every present part in the way. The blockers of a straight try are complete: once
they have all left, the same move is free (removal is monotone).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sp import geometry as g
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import Budget, direction_label

__all__ = ["StraightPlanner"]


@dataclass
class StraightPlanner:
    """Straight moves along the query's directions (settings: ``max_directions``)."""

    max_directions: int = 12
    """At most this many directions are tried per query."""

    name = "straight"
    cost = 0

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget = Budget.of(query, query_limit=False)  # the plan's deadline only (as ever)
        if not isinstance(query.part, str):
            return self._plan_group(query, budget)
        world = query.world
        part = query.part
        blockers: set[str] = set()
        tried = []
        start = world.collisions(part, g.IDENTITY)
        if start:
            return RemovalResult(Status.INVALID_START, self.name, blockers=start, complete=True,
                                 seconds=budget.seconds, checks=budget.checks, tried=("start pose",))
        for d in query.directions[: self.max_directions]:
            if budget.expired():
                return RemovalResult(Status.TIMEOUT, self.name, blockers=frozenset(blockers),
                                     seconds=budget.seconds, checks=budget.checks, tried=tuple(tried))
            d = g.unit(d)
            dist = world.exit_distance(part, d)
            sw = world.sweep(part, d, dist)
            tried.append(f"{self.name} {direction_label(d)}")
            if not sw.blockers:
                path = np.array([g.IDENTITY, g.pose(d * dist)])
                return RemovalResult(Status.FOUND, self.name, path=path, direction=d, complete=True,
                                     seconds=budget.seconds, checks=budget.checks, tried=tuple(tried),
                                     detail={"distance": dist})
            blockers |= sw.blockers
        return RemovalResult(Status.BLOCKED, self.name, blockers=frozenset(blockers), complete=True,
                             seconds=budget.seconds, checks=budget.checks, tried=tuple(tried))

    def _plan_group(self, query: RemovalQuery, budget: Budget) -> RemovalResult:
        """A group of parts moved as one rigid body: free when no member meets a non-member."""
        world = query.world
        group = tuple(query.part)
        saved = world.present
        blockers: set[str] = set()
        tried = []
        try:
            world.set_present(saved - set(group))
            for d in query.directions[: self.max_directions]:
                if budget.expired():
                    return RemovalResult(Status.TIMEOUT, self.name, blockers=frozenset(blockers),
                                         seconds=budget.seconds, checks=budget.checks, tried=tuple(tried))
                d = g.unit(d)
                dist = max(world.exit_distance(p, d) for p in group)
                hit: set[str] = set()
                for p in group:
                    hit |= world.sweep(p, d, dist).blockers
                tried.append(f"{self.name} {direction_label(d)} (group)")
                if not hit:
                    path = np.array([g.IDENTITY, g.pose(d * dist)])
                    return RemovalResult(Status.FOUND, self.name, path=path, direction=d, complete=True,
                                         seconds=budget.seconds, checks=budget.checks,
                                         tried=tuple(tried))
                blockers |= hit
        finally:
            world.set_present(saved)
        return RemovalResult(Status.BLOCKED, self.name, blockers=frozenset(blockers), complete=True,
                             seconds=budget.seconds, checks=budget.checks, tried=tuple(tried))
