"""The OMPL planners (planners/ompl_se3.py): registration and settings, the scenes they plan alone,
the re-validation of every path (a simplifier that breaks a path is caught), determinism for the
same --seed (in one process and in fresh ones), and no OMPL or nanobind noise on the terminal."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from sp import geometry as g
from sp.errors import PlanningError
from sp.formats import load
from sp.check import check
from sp.query import Status, available_planners, load_planners
from sp.search import plan
from sp.world import World

from conftest import REPO, SCENES, assert_valid_removal, removal_query, work_clock_of  # noqa: E402

import ompl  # noqa: F401 (a dependency: missing, it fails)
import fcl  # noqa: F401 (a dependency: missing, it fails)

from planners import ompl_se3  # noqa: E402
from planners.kit import shortcut  # noqa: E402
from planners.ompl_se3 import OmplPlanner, Parametrisation  # noqa: E402
from planners.ompl_space import Space  # noqa: E402

OMPL_NAMES = ["ompl-se3", "ompl-r3", "rrt", "rrtconnect", "rrtstar", "informedrrtstar", "sorrtstar",
              "aorrtc", "bitstar", "fmt", "bfmt", "kpiece1", "bkpiece1", "lbkpiece1"]
REFUSED = ["prm", "prmstar"]   # their solve() calls Python from a second thread: a deadlock


query = removal_query


# ------------------------------------------------------------------------------------ registry


def test_every_planner_is_registered_with_its_name_and_cost():
    eps = available_planners()
    for name in ["straight", "axis-path"] + OMPL_NAMES:
        assert name in eps, name
    planners = load_planners(OMPL_NAMES)
    assert [p.name for p in planners] == OMPL_NAMES
    assert all(p.cost == 100 for p in planners)
    assert load_planners(["bitstar"])[0].planner == "BITstar"
    assert load_planners(["ompl-r3"])[0].space == "r3"


@pytest.mark.parametrize("name", REFUSED)
def test_prm_is_registered_but_refused_with_the_reason(name):
    assert name in available_planners()
    with pytest.raises(PlanningError, match="second thread"):
        load_planners([name])


@pytest.mark.parametrize("settings, message", [
    ({"rangee": 1.0}, "rangee"),
    ({"planner": "STRIDE"}, "STRIDE"),
    ({"space": "se2"}, "space"),
    ({"stages": ("r3", "r5")}, "r5"),
    ({"stages": ("r3",), "shares": (1.0, 2.0)}, "shares"),
    ({"keep_problems": -1}, "keep_problems"),
])
def test_unknown_settings_are_errors(settings, message):
    with pytest.raises(PlanningError, match=message):
        load_planners(["rrtconnect"], {"rrtconnect": settings})


def test_ompl_setters_are_settings():
    with pytest.raises(PlanningError, match="no setting 'colour'"):
        OmplPlanner(options={"colour": 1})
    world = World(load(SCENES / "l_slot.sp"))
    r = OmplPlanner(planner="RRT", options={"goal_bias": 0.2}, stages=("r3",), shares=(1,)).plan(
        query(world, "peg_1", time_limit=20.0))
    assert r.found


# ------------------------------------------------------------------------------------ scenes


@pytest.mark.parametrize("scene", ["l_slot.sp", "maze.sp"])
@pytest.mark.parametrize("planner", ["rrtconnect", "ompl-r3"])
def test_scenes_planned_by_ompl_alone(scene, planner):
    asm = load(SCENES / scene)
    p = plan(asm, planners=(planner,), seed=1, time_limit=120, query_time_limit=60)
    assert p.complete, p.unresolved
    assert {s.planner for s in p.steps} == {planner}
    assert check(asm, p).ok


def test_rotation_needs_ompl_in_se3():
    asm = load(SCENES / "rotation_key.sp")
    p = plan(asm, planners=("straight", "axis-path", "rrtconnect"), seed=0, time_limit=90,
             query_time_limit=40)
    assert p.complete, p.unresolved
    first = p.steps[0]
    assert first.part == "key_1" and first.planner == "rrtconnect"
    turn = max(g.quat_angle(q[3:]) for q in first.path)
    assert turn > np.radians(60)  # the key turned to pass the slot
    assert check(asm, p).ok
    assert p.stats["per_part"]["key_1"]["planner"] == "rrtconnect"


def test_translation_only_cannot_turn_the_key():
    world = World(load(SCENES / "rotation_key.sp"))
    r = ompl_se3.OmplR3Planner().plan(query(world, "key_1", time_limit=2.0))
    assert r.status is Status.TIMEOUT and r.blockers == {"base_1"} and not r.complete


def test_invalid_start_is_reported():
    from sp import model as m
    from sp.generators import box
    asm = m.Assembly((m.Part("a", box((0, 0, 0), (1, 1, 1))), m.Part("b", box((0.5, 0, 0), (1.5, 1, 1)))))
    world = World(asm, allow_initial_overlap=False)
    r = OmplPlanner().plan(query(world, "b", time_limit=1.0))
    assert r.status is Status.INVALID_START and r.blockers == {"a"}


def test_quick_stage_plans_coarsely_and_returns_fine_paths():
    """The "quick" stage: all of SE(3), motions checked at 4x the world's resolution with long steps
    while planning; what it returns passes the fine check (the key turns out of its keyhole)."""
    world = World(load(SCENES / "rotation_key.sp"))
    r = OmplPlanner(stages=("quick",), shares=(1.0,)).plan(query(world, "key_1", seed=0, time_limit=30))
    assert r.found, r.detail
    st = r.detail["stages"][-1]
    assert st["space"] == "se3 (quick)"
    assert st["check_resolution"] == pytest.approx(4 * world.resolution)
    assert st["range"] == pytest.approx(0.05 * world.boundary.diagonal)
    assert_valid_removal(world, "key_1", r.path)
    assert max(g.quat_angle(q[3:]) for q in r.path) > np.radians(60)


def test_quick_paths_through_thin_walls_are_caught():
    """In the maze the coarse checks let the planner cut through walls; each such path is repaired
    or rejected by the fine re-validation, never returned."""
    world = World(load(SCENES / "maze.sp"))
    caught = 0
    for seed in (1, 2, 3):
        r = OmplPlanner(stages=("quick",), shares=(1.0,)).plan(
            query(world, "peg_1", seed=seed, time_limit=20))
        st = r.detail["stages"][-1]
        caught += st.get("path") in ("repaired", "rejected")
        if r.found:
            assert_valid_removal(world, "peg_1", r.path)
        else:
            assert st.get("path") in (None, "rejected")
    assert caught >= 1


def test_default_stages_start_quick_and_end_in_se3():
    p = OmplPlanner()
    assert p.stages == ("quick", "r3", "axes", "se3") and len(p.shares) == 4
    with pytest.raises(PlanningError, match="quick_"):
        OmplPlanner(quick_resolution_factor=0)


@pytest.mark.parametrize("resume", [True, False])
def test_a_stage_asked_again_goes_on_where_it_stopped(resume):
    """The search's deepening asks a planner again, with more time, for a part it did not find: a
    resumed stage keeps growing its trees, so that the runs add up (a fresh run with the same seed
    only repeats the last one's samples). On the work clock (deterministic) the key needs about 5 s
    of one run in SE(3); runs of 2 s find it on the third or fourth try when resumed, and never
    (in three tries) when each starts afresh."""
    world = World(load(SCENES / "rotation_key.sp"))
    pl = OmplPlanner(stages=("se3",), shares=(1.0,), resume=resume)
    found_at, stages = None, []
    with work_clock_of(world):
        for k in range(5 if resume else 3):
            r = pl.plan(query(world, "key_1", seed=2, time_limit=2.0))
            stages.append(r.detail["stages"][-1])
            if r.found:
                found_at = k
                break
    assert [st["resumed"] for st in stages] == [resume and k > 0 for k in range(len(stages))]
    if resume:
        assert found_at is not None and 2 <= found_at <= 4, stages
        assert_valid_removal(world, "key_1", r.path)
        assert not pl._kept  # a found problem is not kept
    else:
        assert found_at is None and not pl._kept
    # another set of present parts (or another world) drops what was kept
    if resume:
        pl.plan(query(world, "key_1", seed=2, time_limit=0.5))
        assert len(pl._kept) == 1
        world.remove("base_1")
        pl._kept_for(world)
        assert not pl._kept
        world.add("base_1")


# ------------------------------------------------------------------------------------ re-validation


def _lslot_paths(world):
    """A valid path of the peg out of the L-slot (-x, then +y), and a broken one straight up through
    the wall, as translation states of an R^3 stage."""
    good = np.array([[0.0, 0, 0], [-6.05, 0, 0], [-6.05, 9.5, 0]])
    broken = np.array([[0.0, 0, 0], [0.0, 9.5, 0]])
    return good, broken


def test_a_path_the_simplifier_broke_is_caught():
    import ompl.base as ob
    import ompl.geometric as og
    world = World(load(SCENES / "l_slot.sp"))
    par = Parametrisation.make(world, "peg_1", margin=0.1)
    space = Space(ob, par, "r3")
    good, broken = _lslot_paths(world)
    planner = OmplPlanner()
    path, how = planner._finish(world, "peg_1", space, good, broken, float("inf"), ob, og)
    assert how == "planner" and path is not None
    assert_valid_removal(world, "peg_1", path)


def test_a_broken_path_is_repaired_or_rejected():
    import ompl.base as ob
    import ompl.geometric as og
    world = World(load(SCENES / "l_slot.sp"))
    par = Parametrisation.make(world, "peg_1", margin=0.1)
    space = Space(ob, par, "r3")
    good, broken = _lslot_paths(world)
    # the corner cut: from the far end of the leg diagonally into the vertical leg, through the wall
    cut = np.array([[0.0, 0, 0], [-3.0, 0, 0], [-6.05, 4.0, 0], [-6.05, 9.5, 0]])
    planner = OmplPlanner()
    path, how = planner._finish(world, "peg_1", space, cut, None, float("inf"), ob, og)
    assert how == "repaired"
    assert_valid_removal(world, "peg_1", path)

    class NoRepair(OmplPlanner):
        def _reconnect(self, *args, **kw):
            return None

    path, how = NoRepair()._finish(world, "peg_1", space, broken, broken, float("inf"), ob, og)
    assert path is None and how == "rejected"


def test_a_planner_whose_simplifier_breaks_paths_still_returns_valid_ones():
    class Breaking(ompl_se3.OmplR3Planner):
        def _simplify(self, og, si, opath, sp_):
            coords = super()._simplify(og, si, opath, sp_)
            return coords[[0, -1]]  # start to end in one move: through the walls

    world = World(load(SCENES / "l_slot.sp"))
    r = Breaking().plan(query(world, "peg_1", time_limit=30))
    assert r.found
    assert r.detail["stages"][-1]["path"] in ("planner", "repaired")
    assert_valid_removal(world, "peg_1", r.path)


def test_shortcut_keeps_every_motion_valid():
    world = World(load(SCENES / "maze.sp"))
    r = ompl_se3.OmplR3Planner(simplify=False).plan(query(world, "peg_1", seed=3))
    assert r.found
    dense = r.path
    short = shortcut(world, "peg_1", dense, world.resolution / 4)
    assert len(short) <= len(dense)
    assert_valid_removal(world, "peg_1", short)


# ------------------------------------------------------------------------------------ determinism


def _dump(p) -> str:
    d = p.to_json()
    d.pop("stats", None)
    return json.dumps(d)


def test_same_seed_same_plan_in_one_process():
    """The same seed, the same plan, also after other OMPL queries in the same process (a run that
    ends on its time limit is not reproducible: the query here has time to spare)."""
    asm = load(SCENES / "l_slot.sp")
    kw = dict(planners=("ompl-r3",), time_limit=120, query_time_limit=60, reproducible=True)
    a = plan(asm, seed=7, **kw)
    other = plan(asm, seed=8, **kw)
    b = plan(asm, seed=7, **kw)
    assert a.complete and b.complete
    assert _dump(a) == _dump(b)
    assert _dump(a) != _dump(other)


def test_same_seed_same_plan_file_in_fresh_processes(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"p{k}.json"
        r = subprocess.run([sys.executable, "-m", "sp.cli", "-q", "plan", str(SCENES / "maze.sp"),
                            "--planner", "straight,ompl-r3", "--seed", "5", "--reproducible",
                            "-o", str(out)], cwd=REPO, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


# ------------------------------------------------------------------------------------ noise


LIBRARY_USE = """
import logging, sys
if len(sys.argv) > 1:
    logging.basicConfig(level=logging.INFO)
from sp.formats import load
from sp.search import plan
p = plan(load(SCENE), planners=("ompl-r3",), seed=0)
print("complete", p.complete)
# a planner kept to the end with a problem kept for resuming (OMPL objects alive at exit)
from sp.world import World
from sp.query import RemovalQuery
from planners.ompl_se3 import OmplPlanner
KEEP = OmplPlanner(stages=("se3",), shares=(1.0,))
w = World(load(KEY))
r = KEEP.plan(RemovalQuery("key_1", w, ((1.0, 0.0, 0.0),), None, 0.3, 2))
print("kept", len(KEEP._kept))
"""


def test_no_ompl_log_or_nanobind_leak_warnings_in_library_use():
    """A script that plans with OMPL and ends normally (no os._exit): nothing from OMPL or nanobind
    on stderr, unless logging is turned up."""
    code = LIBRARY_USE.replace("SCENE", repr(str(SCENES / "l_slot.sp"))).replace(
        "KEY", repr(str(SCENES / "rotation_key.sp")))
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "complete True" in r.stdout and "kept 1" in r.stdout
    assert "leaked" not in r.stderr and "nanobind" not in r.stderr
    assert "Info:" not in r.stderr and "Warning:" not in r.stderr and "Error:" not in r.stderr
    # asked for (-v, logging at INFO): OMPL's information is shown
    r = subprocess.run([sys.executable, "-c", code, "verbose"], cwd=REPO, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and "Info:" in (r.stderr + r.stdout)
    assert "leaked" not in r.stderr


def test_cli_plan_is_quiet():
    r = subprocess.run([sys.executable, "-m", "sp.cli", "-q", "plan", str(SCENES / "l_slot.sp"), "--planner",
                        "ompl-r3", "-o", "/dev/null"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "" and r.stdout.strip() == ""
    # written in place: a rename onto it (as root) would make /dev/null a plain file for everyone
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
