"""The planning clock: the seconds that the search and the planners budget with.

By default it is the wall clock (``time.monotonic()``). A plan made with ``--reproducible``
(:attr:`sp.search.PlanOptions.reproducible`) runs on a *work clock* instead: its seconds are the
collision work done since the plan started, at a fixed nominal cost (:func:`work_seconds`: so
much a pose check and a narrow-phase pair test, the latter growing with the surface where the pair
lies close, its near-contact size). Every budget
(the plan's time limit, a part's query time, a sampling planner's stage share and rounds) is then
spent in work, not in seconds of a machine that may be slow or loaded, so the same scene, options
and seed give the same plan on any machine, at any load.

The wall clock still bounds the run: past :func:`wall_cap` of the plan's time limit, the work
clock jumps past every deadline (:attr:`WorkClock.overran`), the search ends as on any time limit,
and the plan says that it is not reproducible. Work that makes no collision checks (building the
collision world, meshing, the heuristics) costs no work-clock time.

Code that budgets reads :func:`now`; code that only reports how long something took may read the
wall clock.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager

__all__ = ["CHECK_SECONDS", "PAIR_SECONDS", "NEAR_SECONDS", "WorkClock", "now", "work_clock", "work_seconds",
           "wall_cap", "active"]

CHECK_SECONDS = 20e-6
"""Work-clock seconds of one pose check, its narrow-phase tests apart (the Python around them)."""
PAIR_SECONDS = 60e-6
"""Work-clock seconds of one narrow-phase (FCL) pair test of two parts that touch at a few places..."""
NEAR_SECONDS = 2e-6
"""... and per vertex of the pair's near-contact size (:meth:`sp.world.World.near_size`: the
vertices of either mesh that lie close to the other's as assembled): FCL's cost grows with the
surface that lies close, not with the meshes' sizes. Measured on one core at load about 2, a pose
check's real cost against its price (1,000 random poses at 0 to 0.2 of the diagonal
from the assembled one): ATA ``key_light_1`` and ``general/16505`` (6,000 to 7,600 collision
vertices, near sizes 46 and 145) 12 to 237 us, priced 86 to 370 us; the bolts of
``scenes/threaded`` in their nuts (near sizes 1,426 and 1,768) 7 to 12 ms as assembled, priced 2.9
to 3.6 ms, and 0.03 to 1.8 ms away from it, priced the same; a bolt of the blocks model in its hole
4 ms as assembled, priced 0.9 ms, and 18 to 30 us away from it. Until 2026-12-24 the price grew
with the meshes' vertex counts (0.75 us a vertex, calibrated on the threads): it priced the ATA
tests at 2.3 to 6 ms, 40 to 400 times their cost, so that a reproducible plan of an ATA assembly
did about a hundredth of the work its budget meant (``general/16505``, seed 1, gave up after 8 s
of wall time)."""


def work_seconds(checks: int, pairs: int, pair_near: int) -> float:
    """The work clock's seconds for this much collision work (see :class:`sp.world.Counters`)."""
    return checks * CHECK_SECONDS + pairs * PAIR_SECONDS + pair_near * NEAR_SECONDS


_FAR = 1e9
"""Seconds the work clock jumps ahead once the wall clock's cap has passed (past any deadline)."""


def wall_cap(time_limit: float | None) -> float:
    """Wall-clock seconds a work-clock plan with ``time_limit`` work seconds may run: three times
    the limit and 60 s (set-up and checking cost no work time; a loaded machine is slower)."""
    return math.inf if time_limit is None else 3.0 * float(time_limit) + 60.0


class WorkClock:
    """Seconds of collision work: ``work()`` returns the work done so far, in seconds
    (:func:`work_seconds` of the world's counters)."""

    def __init__(self, work, wall_seconds: float = math.inf):
        self.work = work
        self.start = time.monotonic()
        self._base = work()
        self.wall_deadline = self.start + wall_seconds
        self.overran = False
        """True once the wall clock passed its cap (the plan is then not reproducible)."""

    def now(self) -> float:
        if self.overran or time.monotonic() > self.wall_deadline:
            self.overran = True
            return self.start + _FAR
        return self.start + self.work() - self._base


_active: WorkClock | None = None


def now() -> float:
    """The planning clock's seconds (comparable with deadlines made from it)."""
    return time.monotonic() if _active is None else _active.now()


def active() -> WorkClock | None:
    """The work clock in use, or None (the wall clock)."""
    return _active


@contextmanager
def work_clock(work, wall_seconds: float = math.inf):
    """Run the enclosed planning on a :class:`WorkClock` (restored afterwards, also on error)."""
    global _active
    saved = _active
    _active = WorkClock(work, wall_seconds)
    try:
        yield _active
    finally:
        _active = saved
