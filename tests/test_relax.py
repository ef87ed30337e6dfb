"""The relaxation planner (planners/relax.py): a way out found where the parts are eroded further,
carried back into the query's world level by level; what it returns holds in the query's world at
``sp check``'s resolution, its work counts in the query world's counters, it is deterministic on
the work clock, and it never calls a part blocked."""

from __future__ import annotations

import numpy as np
import pytest

from sp import model as m
from sp.check import check
from sp.errors import PlanningError
from sp.formats import load
from sp.generators import box
from sp.query import Status, load_planners
from sp.search import plan
from sp.world import World

from conftest import SCENES, assert_valid_removal, removal_query, work_clock_of

from planners.relax import RelaxPlanner


FAST = {"factor": 4.0, "max_relax": 0.005}  # three levels: 1, 4 and 16 times the tolerance


def test_registered_by_name_after_ompl():
    (p,) = load_planners(["relax"])
    assert isinstance(p, RelaxPlanner) and p.name == "relax" and p.cost > 100


@pytest.mark.parametrize("settings, message", [
    ({"factor": 1.0}, "factor"),
    ({"max_relax": 0.0}, "max_relax"),
    ({"seek_share": 0.0}, "seek_share"),
    ({"samples": 0}, "samples"),
])
def test_bad_settings_are_errors(settings, message):
    with pytest.raises(PlanningError, match=message):
        load_planners(["relax"], {"relax": settings})


def test_levels_go_from_the_query_tolerance_by_the_factor_to_the_cap():
    world = World(load(SCENES / "rotation_key.sp"))
    tols = RelaxPlanner()._levels(world)
    assert tols[0] == world.tolerance and len(tols) >= 3
    assert np.allclose(np.array(tols[1:]) / np.array(tols[:-1]), 2.0)
    assert tols[-1] <= 0.02 * world.boundary.diagonal * (1 + 1e-9) < 2 * tols[-1]


@pytest.mark.parametrize("scene, part", [pytest.param("rotation_key.sp", "key_1", marks=pytest.mark.slow),
                                         ("maze.sp", "peg_1")])
def test_the_path_holds_in_the_query_world(scene, part):
    """Found in a relaxed world and carried back: every motion passes the query world's own check
    at a quarter of its resolution (what sp check does), and the relaxed worlds' checks were
    counted in the query world's counters."""
    world = World(load(SCENES / scene))
    before = world.counters.checks
    pl = RelaxPlanner(**FAST)
    with work_clock_of(world):
        r = pl.plan(removal_query(world, part, seed=0, time_limit=30.0))
    assert r.status is Status.FOUND, r.detail
    assert r.checks == world.counters.checks - before > 0
    assert_valid_removal(world, part, r.path)
    assert r.detail["reached"] == world.tolerance and len(r.detail["levels"]) == 3
    # the relaxed worlds are the same assembly with further erosion, present parts as the query's
    assert pl._worlds and all(w.assembly is world.assembly and w.tolerance > world.tolerance
                              for w in pl._worlds.values())


@pytest.mark.slow
def test_same_seed_same_path_on_the_work_clock():
    paths = []
    for _ in range(2):
        world = World(load(SCENES / "maze.sp"))
        with work_clock_of(world):
            r = RelaxPlanner(**FAST).plan(removal_query(world, "peg_1", seed=3, time_limit=30.0))
        assert r.found
        paths.append(r.path)
    assert np.array_equal(paths[0], paths[1])


def test_a_caged_part_is_not_found_never_blocked():
    """A block shut in a closed box has no way out even when relaxed: the answer is a time-out
    with the box as what was in the way, not "blocked" (a relaxed world proves nothing)."""
    outer = [box((-3, -3, -3), (3, 3, -2)), box((-3, -3, 2), (3, 3, 3)), box((-3, -3, -2), (-2, 3, 2)),
             box((2, -3, -2), (3, 3, 2)), box((-2, -3, -2), (2, -2, 2)), box((-2, 2, -2), (2, 3, 2))]
    parts = [m.Part(f"wall_{k}", s) for k, s in enumerate(outer)] + [m.Part("block", box((-1, -1, -1), (1, 1, 1)))]
    world = World(m.Assembly(tuple(parts)))
    with work_clock_of(world):
        r = RelaxPlanner(**FAST).plan(removal_query(world, "block", seed=0, time_limit=3.0))
    assert r.status is Status.TIMEOUT and not r.complete and not r.found
    assert r.blockers and r.blockers <= {p.name for p in parts[:-1]}


def test_in_the_search_a_part_it_frees_is_a_step_and_the_plan_checks():
    """In the search (``--planner straight,relax``): a part it frees is a step of the plan, and the
    plan passes sp check."""
    asm = load(SCENES / "maze.sp")
    p = plan(asm, planners=("straight", "relax"), planner_settings={"relax": FAST}, seed=0, time_limit=120,
             query_time_limit=40)
    assert p.complete, p.unresolved
    assert "relax" in {s.planner for s in p.steps}
    assert check(asm, p).ok
