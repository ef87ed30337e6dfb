"""The axis-path planner: slide until contact, turn, slide (planners/axis_path.py), on the L-slot and
maze scenes, with its settings and its honest failures."""

from __future__ import annotations

import numpy as np
import pytest

from sp import geometry as g
from sp.errors import PlanningError
from sp.formats import load
from sp.check import check
from sp.query import RemovalQuery, Status, load_planners
from sp.search import plan
from sp.world import World

from conftest import SCENES, removal_query  # noqa: E402

import fcl  # noqa: F401 (a dependency: missing, it fails)

from planners.axis_path import AxisPathPlanner, exit_distance_from, slide  # noqa: E402


query = removal_query


def assert_valid_removal(world, part, path):
    assert np.allclose(path[0], g.IDENTITY)
    assert world.outside_boundary(part, path[-1])
    for a, b in zip(path[:-1], path[1:]):
        assert world.check_motion(part, a, b, resolution=world.resolution / 4).valid
        assert np.allclose(a[3:], b[3:]) and g.quat_angle(b[3:]) < 1e-12  # straight moves only
        d = g.unit(b[:3] - a[:3])
        assert np.sum(np.abs(d) > 1e-9) == 1  # along a principal (here: world) axis


@pytest.mark.parametrize("scene, segments, first", [
    ("l_slot.sp", 2, [-1, 0, 0]),
    ("maze.sp", 4, [-1, 0, 0]),
])
def test_axis_path_finds_the_way_out(scene, segments, first):
    world = World(load(SCENES / scene))
    r = AxisPathPlanner().plan(query(world, "peg_1"))
    assert r.status is Status.FOUND and r.planner == "axis-path"
    assert len(r.path) - 1 == segments
    assert np.allclose(g.unit(r.path[1][:3]), first)
    assert_valid_removal(world, "peg_1", r.path)
    assert np.allclose(r.direction, [0, 1, 0])  # the last move leaves through the top


def test_maze_turns_at_the_side_opening_not_at_the_dead_end():
    """Leg 2 of the maze runs on to a dead end at y = 11 past the junction with leg 3 (y 6..8): the
    turn into leg 3 is found as a side opening along the slide up leg 2."""
    world = World(load(SCENES / "maze.sp"))
    r = AxisPathPlanner().plan(query(world, "peg_1"))
    turn = r.path[2][:3]  # after -x then +y
    # the peg (y 1..2.5 as assembled) is then in leg 3 (y 6..8), short of the dead end
    assert 5.0 - 0.01 <= turn[1] <= 5.5 + 0.01
    assert r.path[3][0] > r.path[2][0] + 5  # then +x along leg 3
    # without side openings only contacts are turning points: the maze is not solved in 4 segments
    r2 = AxisPathPlanner(openings=False, max_segments=4).plan(query(world, "peg_1"))
    assert r2.status is not Status.FOUND


def test_plan_with_axis_path_is_complete_and_checks():
    for scene in ("l_slot.sp", "maze.sp"):
        asm = load(SCENES / scene)
        p = plan(asm, planners=("straight", "axis-path"), seed=0, scene=str(scene))
        assert p.complete
        assert p.steps[0].part == "peg_1" and p.steps[0].planner == "axis-path"
        assert check(asm, p).ok
        rec = p.stats["per_part"]["peg_1"]
        assert rec["planner"] == "axis-path" and rec["seconds"] >= 0


def test_rotation_is_not_axis_path_work():
    """The key must turn by 90 degrees: no sequence of slides frees it, and axis-path says so."""
    world = World(load(SCENES / "rotation_key.sp"))
    r = AxisPathPlanner(max_nodes=60).plan(query(world, "key_1"))
    assert r.status in (Status.BLOCKED, Status.TIMEOUT)
    assert r.blockers == {"base_1"} and not r.complete


def test_axis_path_keeps_to_its_own_time_cap():
    """axis-path is the cheap try before OMPL: it stops at max_seconds even when the query allows
    more (a timeout, so that the search may come back to it), and the cap must be positive."""
    world = World(load(SCENES / "rotation_key.sp"))
    r = AxisPathPlanner(max_nodes=10**6, max_seconds=0.2).plan(query(world, "key_1", time_limit=600))
    assert r.status is Status.TIMEOUT and not r.found and not r.complete
    assert r.seconds < 60  # far below the query's 600 s (the cap is 0.2 s; a loose bound for loaded machines)
    with pytest.raises(PlanningError, match="max_seconds"):
        AxisPathPlanner(max_seconds=0)


def test_slide_locates_the_contact():
    world = World(load(SCENES / "l_slot.sp"))
    step = world.resolution
    sl = slide(world, "peg_1", np.zeros(3), np.array([-1.0, 0, 0]), 10.0, step, refine=16)
    # the peg (x 7.125..8.875) slides to the end of the leg at x = 1: 6.125, less the erosion
    assert sl.hit and sl.blockers == {"base_1"}
    assert 6.125 - 2 * world.tolerance <= sl.free <= 6.125 + world.tolerance
    sl = slide(world, "peg_1", np.array([-6.0, 0, 0]), np.array([0, 1.0, 0]), 10.0, step)
    assert not sl.hit


def test_exit_distance_from_a_translated_position():
    world = World(load(SCENES / "l_slot.sp"))
    d = np.array([0.0, 1.0, 0.0])
    a = exit_distance_from(world, "peg_1", np.zeros(3), d)
    assert a == pytest.approx(world.exit_distance("peg_1", d))
    b = exit_distance_from(world, "peg_1", np.array([0.0, 2.0, 0.0]), d)
    assert b == pytest.approx(a - 2.0, abs=world.unit)
    assert world.outside_boundary("peg_1", g.pose([0.0, 2.0 + b, 0.0]))


def test_settings_are_checked():
    with pytest.raises(PlanningError, match="axis-path"):
        load_planners(["axis-path"], {"axis-path": {"max_turns": 3}})
    with pytest.raises(PlanningError, match="max_segments"):
        AxisPathPlanner(max_segments=1)
    (p,) = load_planners(["axis-path"], {"axis-path": {"max_segments": 3}})
    assert p.max_segments == 3 and p.cost == 10


def test_groups_are_left_to_the_straight_planner():
    world = World(load(SCENES / "l_slot.sp"))
    q = RemovalQuery(("peg_1", "base_1"), world, (np.array([0, 1.0, 0]),))
    r = AxisPathPlanner().plan(q)
    assert r.status is Status.BLOCKED and r.path is None
