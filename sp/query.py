"""The removal query, the unit of work, and the protocol that removal planners implement.

Every candidate extraction is one query: *part P, with the present parts fixed, from its assembled
pose to anywhere outside the boundary*. A planner answers with a :class:`RemovalResult`: a status
(found, blocked, timeout, invalid start), a path, and the parts that blocked it. Planners never
raise for an unsolvable query and never touch the search's state; they see the world only through
its validity interface.

Planners are found through the ``sp.planners`` entry-point group (see :func:`load_planners`), so
that :mod:`sp.search` never imports the ``planners`` package by name. What every planner needs
besides this protocol (a time budget, the refusals, motion validation of a path, shortcuts) is in
:mod:`planners.kit`; ``docs/example_planner.py`` shows a whole planner.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from . import clock
from .errors import PlanningError

__all__ = ["Status", "RemovalQuery", "RemovalResult", "RemovalPlanner", "load_planners",
           "available_planners", "DEFAULT_CHAIN", "DEFAULT_QUERY_TIME_LIMIT", "DEFAULT_PLAN_TIME_LIMIT",
           "SAMPLING_COST"]

#: The planner chain tried by default, cheapest first: straight moves along the principal axes,
#: then the multi-segment, follow, hinge and screw planners, then OMPL in SE(3). The search runs
#: the costlier ones only when no straight move frees a part, and gives OMPL longer runs on the
#: parts still left (``sp.search``, iterative deepening).
DEFAULT_CHAIN = ("straight", "follow", "axis-path", "hinge", "screw", "ompl-se3")

#: Seconds one part query may take, all planners together (as Assemble-Them-All gives a path).
DEFAULT_QUERY_TIME_LIMIT = 120.0

#: Seconds a whole plan may take by default.
DEFAULT_PLAN_TIME_LIMIT = 600.0

#: Planners of this cost or more are sampling planners (OMPL): they may find a path given more
#: time, so the search runs them again, with doubled time, on the parts still left.
SAMPLING_COST = 100


class Status(enum.Enum):
    FOUND = "found"
    BLOCKED = "blocked"
    """No path: the blockers say which present parts stopped it."""
    TIMEOUT = "timeout"
    INVALID_START = "invalid-start"
    """The part overlaps a present part in its assembled pose (deeper than the tolerance)."""


@dataclass(frozen=True)
class RemovalQuery:
    """One extraction to plan."""

    part: str | tuple[str, ...]
    """The moving part (or a group of parts moving as one rigid body)."""
    world: object
    """The :class:`sp.world.World` (its present set is fixed during the query)."""
    directions: tuple[np.ndarray, ...]
    """Preferred directions, best first (principal axes, the approach direction)."""
    approach: np.ndarray | None = None
    """The current approach direction of the robot (a unit vector), if any."""
    time_limit: float = 10.0
    """Seconds this query may take."""
    seed: int = 0
    deadline: float | None = None
    """Absolute ``clock.now()`` after which the planner must stop."""

    def time_left(self) -> float:
        t = self.time_limit
        if self.deadline is not None:
            t = min(t, self.deadline - clock.now())
        return max(0.0, t)


@dataclass(frozen=True)
class RemovalResult:
    """A planner's answer."""

    status: Status
    planner: str
    path: np.ndarray | None = None
    """``(k, 7)`` poses from the assembled pose (identity) to outside the boundary."""
    direction: np.ndarray | None = None
    """The direction of the final move (the approach the robot works from)."""
    blockers: frozenset[str] = frozenset()
    complete: bool = False
    """True when ``blockers`` is every part that stopped this try: once they have all left, the same
    try succeeds. Sampling planners give False (their blockers are only those they met)."""
    seconds: float = 0.0
    checks: int = 0
    tried: tuple[str, ...] = ()
    """What was tried, for the plan's ``unresolved`` entries (e.g. ``"straight +y"``)."""
    detail: dict = field(default_factory=dict)

    @property
    def found(self) -> bool:
        return self.status is Status.FOUND


@runtime_checkable
class RemovalPlanner(Protocol):
    """What a removal planner provides."""

    name: str
    cost: int
    """Relative cost; the search tries cheaper planners first."""

    def plan(self, query: RemovalQuery) -> RemovalResult: ...


def available_planners() -> dict[str, object]:
    """The planner classes registered under the ``sp.planners`` entry-point group, by name."""
    from importlib.metadata import entry_points
    return {ep.name: ep for ep in entry_points(group="sp.planners")}


def load_planners(names, settings: dict | None = None) -> list:
    """Planner objects for ``names`` (e.g. ``["straight", "axis-path"]``), in the given order.

    ``settings`` maps a planner name to a dict of its settings; unknown planners or settings are
    an error.
    """
    eps = available_planners()
    out = []
    settings = settings or {}
    for name in names:
        ep = eps.get(name)
        if ep is None:
            known = ", ".join(sorted(eps)) or "none (is sp installed?)"
            raise PlanningError(f"unknown planner {name!r}; available: {known}")
        cls = ep.load()
        try:
            out.append(cls(**settings.get(name, {})))
        except TypeError as e:
            raise PlanningError(f"bad settings for planner {name!r}: {e}") from None
    unknown = set(settings) - set(names)
    if unknown:
        raise PlanningError(f"settings given for planners not in the chain: {', '.join(sorted(unknown))}")
    return out
