"""An example removal planner, "lift, then slide", written with the planner kit only.

How to write a planner
----------------------
A planner is any object with a ``name`` (str), a ``cost`` (int: the search tries cheaper planners
first; straight is 0, follow 5, axis-path 10, hinge 20, screw 30, the OMPL planners 100 and more)
and a method ``plan(query)`` that answers one :class:`sp.query.RemovalQuery` with one
:class:`sp.query.RemovalResult` (see :mod:`sp.query`, the protocol). A query asks: *move
``query.part`` from its assembled pose (the identity) to outside the boundary, with the present
parts of ``query.world`` fixed*. A planner never raises for an unsolvable query and never changes
the search's state; it answers:

- ``FOUND`` with ``path``, poses ``(k, 7)`` (``[x, y, z, qw, qx, qy, qz]``, the first the
  identity, the last outside the boundary) whose every motion passes the world's motion check at
  the fine resolution (what ``sp check`` uses), and ``direction``, the unit direction of the last
  move;
- ``BLOCKED`` with the ``blockers`` it met (``complete=True`` only if, once they have all left,
  the same try is sure to succeed);
- ``TIMEOUT`` when its budget ran out first;
- ``INVALID_START`` when the part collides where it is (the kit's :func:`planners.kit.begin`
  answers that, and refuses groups of parts, which move straight only).

Everything else a planner needs is in :mod:`planners.kit`: :class:`planners.kit.Budget` (the
query's deadline, cut to the planner's ``max_seconds``, and the counters the result reports),
:func:`planners.kit.check_path` (the motion check of a path at the fine resolution),
:func:`planners.kit.straight_exit` (the straight move out of the boundary from a pose),
:func:`planners.kit.shortcut`, :func:`planners.kit.query_directions` and a few more. A planner's
module then holds only its own idea: which poses to try.

How to register one
-------------------
Planners are found by name through the ``sp.planners`` entry-point group, so that the search never
imports them. In the ``pyproject.toml`` of the package that ships the planner::

    [project.entry-points."sp.planners"]
    lift-slide = "my_package.lift_slide:LiftThenSlide"

and, once that package is installed, ``sp plan scene.sp --planner straight,lift-slide`` runs it;
its settings (the dataclass fields) come from the plan's ``planner_settings``
(``{"lift-slide": {"max_seconds": 2.0}}``), through :func:`sp.query.load_planners`. A planner
object can also be given to the search directly:
``sp.search.plan(assembly, planner_objects=[LiftThenSlide()])``. This
example is *not* registered; ``tests/test_example_planner.py`` loads it from this file.

The idea of this one
--------------------
A part that sits in a pocket under an overhang can leave neither straight up (the overhang) nor
sideways (the pocket's walls), but it can rise a little and then slide out. The planner raises the
part along +z in steps of the world's resolution, as long as the rise is free, and at each height
tries a straight move out along each of the query's directions (then the world axes). The first
that is free gives the path ``[start, lifted, out]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planners.kit import Budget, begin, check_path, direction_label, query_directions, straight_exit
from sp.query import RemovalQuery, RemovalResult, Status

__all__ = ["LiftThenSlide"]

UP = np.array([0.0, 0.0, 1.0])
START = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
"""The assembled pose: no translation, the identity rotation."""


def lifted(height: float) -> np.ndarray:
    """The pose ``height`` above the assembled one."""
    pose = START.copy()
    pose[:3] = height * UP
    return pose


@dataclass
class LiftThenSlide:
    """Rise along +z step by step; at each height try a straight move out (settings below)."""

    max_seconds: float = 5.0
    """Most seconds per query (within the query's own limit)."""
    max_directions: int = 12
    """Most slide directions tried at each height."""

    name = "lift-slide"
    cost = 15

    def plan(self, query: RemovalQuery) -> RemovalResult:
        # the deadline and the counters; an answer at once for a group or a part that collides already
        budget, refused = begin(self.name, query, self.max_seconds)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        slides = [d for d in query_directions(query, limit=self.max_directions)
                  if abs(float(d @ UP)) < 1 - 1e-9]      # the rise itself is not a slide
        step = world.resolution
        top = world.exit_distance(part, UP)              # higher up, the part is out already
        blockers: set[str] = set()
        height, pose = 0.0, START
        while True:
            if height > 0:                               # at the start, straight moves are straight's
                for d in slides:
                    if budget.expired():
                        return self._result(Status.TIMEOUT, budget, blockers, height)
                    out = straight_exit(world, part, pose, d)
                    if out is not None:
                        path = np.array([START, pose, out])
                        return RemovalResult(Status.FOUND, self.name, path=path, direction=d,
                                             complete=False, seconds=budget.seconds,
                                             checks=budget.checks,
                                             tried=(f"{self.name} ({height:.3g} up, then "
                                                    f"{direction_label(d)})",),
                                             detail={"lift": height})
            if height >= top:
                break
            # one step higher, if the whole rise from the start is free (one motion of the path)
            nxt = min(top, height + step)
            rise = check_path(world, part, np.array([START, lifted(nxt)]))
            if not rise.valid:
                blockers |= rise.blockers
                break
            height, pose = nxt, lifted(nxt)
        return self._result(Status.BLOCKED, budget, blockers, height)

    def _result(self, status: Status, budget: Budget, blockers, height: float) -> RemovalResult:
        return RemovalResult(status, self.name, blockers=frozenset(blockers), complete=False,
                             seconds=budget.seconds, checks=budget.checks,
                             tried=(f"{self.name} (up to {height:.3g})",))
