"""The options and progress events of the search (:func:`sp.search.plan`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..plan import Operation
from ..query import DEFAULT_CHAIN, DEFAULT_PLAN_TIME_LIMIT, DEFAULT_QUERY_TIME_LIMIT

__all__ = ["PlanOptions", "Event", "MESH_TOLERANCE_STEPS", "MESH_TOLERANCE_SHARES"]


#: For an assembly with mesh parts and no ``tolerance`` given: the contact tolerances tried in
#: turn, as multiples of the default (1e-4 of the model's diagonal), while parts are left "not
#: found". Meshes carry no exact geometry: tessellated contacts and zero-clearance fits (a ring
#: on a rod, a pin in its bore) often pass only with some slack. The largest, 3.2e-3 of the
#: diagonal, stays well below ``sp check``'s cap of 1/100. The plan states the tolerance it is
#: valid at; the steps found at a finer one are valid there too (coarser erosion only shrinks the
#: parts). Each step gets its share of the part budget (:data:`MESH_TOLERANCE_SHARES`).
MESH_TOLERANCE_STEPS = (1.0, 8.0, 32.0)
#: The shares of a part's query budget that the steps of :data:`MESH_TOLERANCE_STEPS` get: a
#: twelfth each for the finer ones, the rest for the coarsest. At a fine tolerance a part leaves soon
#: or is held by its facets' contacts (on the ATA set, seed 0, every part that left at a finer step
#: did so within about 6 s of it); the sampling planner's long runs are better spent where the slack
#: is (ATA's abc_light and key_light_1 left by OMPL after 40-75 s at the coarsest, and not in the
#: 40 s that equal shares gave it). A part that needs longer at a finer step still leaves at the
#: coarsest, where it has more room.
MESH_TOLERANCE_SHARES = (1.0, 1.0, 10.0)


@dataclass(frozen=True)
class Event:
    """Progress of the search, for front ends: ``kind`` is ``"start"`` (``total`` parts),
    ``"approach"``, ``"try"``, ``"step"``, ``"unresolved"`` or ``"done"``."""

    kind: str
    part: str | tuple[str, ...] | None = None
    planner: str | None = None
    direction: np.ndarray | None = None
    done: int = 0
    total: int = 0
    query_left: float | None = None
    """For ``"try"``: the seconds this try may take (the part's budget left, or less)."""
    plan_left: float | None = None
    """Seconds left of the plan's budget (None: no limit)."""


@dataclass(frozen=True)
class PlanOptions:
    """Options of :func:`plan` (every field is a keyword argument of :func:`plan`)."""

    operation: Operation = Operation.DISASSEMBLY
    """What to plan (:class:`sp.plan.Operation`; a plain string ``"disassembly"``, ``"assembly"``
    or ``"repair"`` is converted)."""
    target: str | tuple[str, ...] | None = None
    """For a repair: the part(s) to replace."""
    planners: tuple[str, ...] = DEFAULT_CHAIN
    """The planner chain, cheapest first (names from the ``sp.planners`` entry points)."""
    planner_settings: dict = field(default_factory=dict)
    time_limit: float | None = DEFAULT_PLAN_TIME_LIMIT
    """Seconds for the whole plan (``sp plan --plan-time-limit``); None: no limit on the plan."""
    query_time_limit: float = DEFAULT_QUERY_TIME_LIMIT
    """Seconds each part query may take, all planners together (``sp plan --time-limit``): the
    budget of one part with the present parts fixed; it starts again when a part leaves."""
    paths: int = 1
    """Removal paths kept per step (``sp plan --paths K``): the one taken and up to ``K - 1``
    alternatives with distinct exits (:meth:`Search.alternatives`), for a robot that cannot reach
    the first."""
    first_slice: float = 10.0
    """Seconds of a sampling planner's (OMPL's) first run on a part; each later round doubles it,
    within the part's budget (iterative deepening, see :meth:`Search.costly_step`)."""
    tolerance: float | None = None
    seed: int = 0
    use_experience: bool = True
    """Previous experience (a baseline turns it off: every candidate is retried in every pass)."""
    broadphase: bool = True
    robot: object | None = None
    """A :class:`sp.robot.ReachChecker` to require robot reach for every move, or None."""
    scene: str | None = None
    check: bool = False
    """Re-validate the plan with :func:`sp.check.check` before returning it; a plan that fails is an
    error (the CLI turns this on)."""
    reproducible: bool = False
    """Plan on the work clock (:mod:`sp.clock`): every budget (the plan's and each query's time
    limit, the sampling planners' stage shares and rounds) is spent in collision work at a fixed
    nominal cost per check instead of in seconds, so that the same scene, options and seed give the
    same plan file byte for byte on any machine and at any load. The measured times are written as
    0.0, with ``"reproducible": true``; the counters are kept (they are the same in every run). The
    wall clock still bounds the run (:func:`sp.clock.wall_cap`); a plan that it ends is written with
    ``"reproducible": false``."""
