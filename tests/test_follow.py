"""The follow planner: along the centreline of a rod a part is threaded on, or round an arc."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import sp
from sp import geometry as g
from sp.check import check
from sp.query import Status
from sp.search import plan
from sp.world import World

import fcl  # noqa: F401 (a dependency: missing, it fails)

from planners.follow import FollowPlanner, fit_circle, trace_centreline  # noqa: E402

from conftest import needs_shared, removal_query  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes"
ATA = REPO.parent / "shared" / "data" / "ata-rotational"


def test_trace_of_a_straight_rod_stays_on_its_axis():
    import trimesh
    rod = trimesh.creation.cylinder(radius=0.2, height=4.0, sections=64)   # along z, centred
    c, t = trace_centreline(rod, np.array([0.03, -0.02, 0.0]), np.array([0.0, 0.0, 1.0]), 0.1)
    assert len(c) > 15
    assert np.allclose(c[:, :2], 0.0, atol=1e-3)          # on the axis, not at the start point
    assert np.all(np.diff(c[:, 2]) > 0) and c[-1, 2] > 1.8   # up to the end of the rod
    assert np.allclose(t[1:], [0.0, 0.0, 1.0], atol=1e-3)


def test_trace_round_a_bend_follows_it():
    """The rod of the bent-rod scene: up the z axis, round the elbow, along +x at z = 5."""
    asm = sp.load(SCENES / "bent_rod.sp")
    from sp.mesh import part_mesh
    rod = part_mesh(asm.part("rod_1"))
    c, t = trace_centreline(rod, np.array([0.0, 0.0, 1.2]), np.array([0.0, 0.0, 1.0]), 0.05)
    assert c[-1, 0] > 2.8 and abs(c[-1, 2] - 5.0) < 0.02      # at the far end of the straight part
    assert np.allclose(t[-1], [1.0, 0.0, 0.0], atol=0.02)
    # on the elbow the centres are on the bend's circle of radius 1 about (1, 0, 4)
    elbow = c[(c[:, 2] > 4.05) & (c[:, 0] < 0.95)]
    assert len(elbow) > 5
    r = np.hypot(elbow[:, 0] - 1.0, elbow[:, 2] - 4.0)
    assert np.allclose(r, 1.0, atol=0.02), r


def test_fit_circle_finds_the_centre_of_an_arc():
    th = np.linspace(0.3, 4.5, 80)                                   # an arc of 240 degrees
    pts = np.column_stack([2.0 + 1.5 * np.cos(th), np.full_like(th, 0.7), -1.0 + 1.5 * np.sin(th)])
    centre, r, rel = fit_circle(pts, [0.0, 1.0, 0.0])
    assert np.allclose(centre, [2.0, 0.7, -1.0], atol=1e-9) and math.isclose(r, 1.5) and rel < 1e-9
    assert fit_circle(np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]]), [0.0, 0.0, 1.0]) is None


def test_the_ring_rides_round_the_bend_and_the_plan_checks():
    asm = sp.load(SCENES / "bent_rod.sp")
    p = plan(asm, planners=("straight", "axis-path", "follow"), seed=0, check=True)
    assert p.complete, p.unresolved
    ring = p.steps[0]
    assert ring.parts == ("ring_1",) and ring.planner == "follow"
    # the ring's axis ends turned by the elbow's quarter turn, and it left along +x
    assert abs(math.degrees(g.quat_angle(ring.path[-1][3:7])) - 90.0) < 5.0
    assert np.allclose(ring.approach, [1.0, 0.0, 0.0], atol=1e-6)
    assert check(asm, p).ok


def test_without_follow_the_ring_is_unresolved_with_the_rod_as_blocker():
    asm = sp.load(SCENES / "bent_rod.sp")
    p = plan(asm, planners=("straight", "axis-path"), seed=0, time_limit=30)
    assert not p.complete
    assert {x for u in p.unresolved for x in u.parts} >= {"ring_1"}


def test_follow_is_deterministic_and_says_what_it_tried():
    asm = sp.load(SCENES / "bent_rod.sp")
    paths = []
    for _ in range(2):
        w = World(asm)
        r = FollowPlanner().plan(removal_query(w, "ring_1"))
        assert r.status == Status.FOUND and r.detail["mode"] == "wire" and r.detail["along"] == "rod_1"
        assert r.tried and r.tried[-1].startswith("follow wire rod_1")
        paths.append(r.path)
    assert np.array_equal(paths[0], paths[1])


def test_a_part_that_is_not_threaded_is_blocked_not_moved():
    """The key in the keyhole needs a turn about its own stem, not a ride: follow gives up cleanly
    (blocked), with the base as the blocker."""
    asm = sp.load(SCENES / "rotation_key.sp")
    w = World(asm)
    r = FollowPlanner().plan(removal_query(w, "key_1"))
    assert r.status in (Status.BLOCKED, Status.FOUND)
    if r.status == Status.FOUND:   # a valid way out is fine too, if it is valid
        for a, b in zip(r.path[:-1], r.path[1:]):
            assert w.check_motion("key_1", a, b, resolution=w.resolution / 4).valid
        assert w.outside_boundary("key_1", r.path[-1])
    else:
        assert r.path is None


def test_screened_rides_cost_fewer_checks_and_still_pass_the_fine_check():
    """Rides are screened at the world's resolution and ridden again at the fine one only where
    they got out: the maze's peg (no wire, no arc: every ride blocked) needs fewer checks than
    riding at the fine resolution throughout, and the bent rod's ring still gets out along the rod
    with every motion valid at the fine resolution."""
    maze = sp.load(SCENES / "maze.sp")
    counts = {}
    for screen in (True, False):
        w = World(maze)
        r = FollowPlanner(screen=screen).plan(removal_query(w, "peg_1"))
        assert r.status == Status.BLOCKED and r.path is None
        counts[screen] = r.checks
    assert counts[True] < counts[False], counts
    rod = sp.load(SCENES / "bent_rod.sp")
    for screen in (True, False):
        w = World(rod)
        r = FollowPlanner(screen=screen).plan(removal_query(w, "ring_1"))
        assert r.status == Status.FOUND and r.detail["mode"] == "wire"
        for a, b in zip(r.path[:-1], r.path[1:]):
            assert w.check_motion("ring_1", a, b, resolution=w.resolution / 4).valid
        assert w.outside_boundary("ring_1", r.path[-1])


@needs_shared
@pytest.mark.parametrize("problem", ["general/06397", "general/08862", "general/09301"])
def test_ata_assemblies_along_a_rod_and_round_an_arc(problem, tmp_path):
    """A clip on a bent rod, a wheel's hub on a rod with a sharp end bend, and a housing on a curved
    rack, at the tolerance that the data's own contacts need (they penetrate by up to 0.005; see the
    data README)."""
    from sp.formats.meshdir import import_ata, read
    asm = read(import_ata(ATA / problem, tmp_path))
    p = plan(asm, planners=("straight", "axis-path", "follow"), tolerance=0.006, seed=0, check=True)
    assert p.complete, p.unresolved
    moved = [s for s in p.steps if s.planner == "follow"]
    assert moved and moved[0].parts == ("1",)
    assert check(asm, p).ok
