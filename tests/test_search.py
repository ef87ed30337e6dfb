"""The sequence search: disassembly, assembly and repair of the blocks model, the order's
priorities, unsolvable and grouped parts, time limits, determinism, and the planner plug-in
boundary."""

from __future__ import annotations

import subprocess
import sys
from functools import lru_cache

import numpy as np
import pytest

import sp
from sp import heuristics as h
from sp import generators as G
from sp import geometry as g
from sp import model as m
from sp.errors import PlanningError
from sp.search import plan
from sp.world import World

from conftest import REPO, SCENES

Y = np.array([0.0, 1.0, 0.0])


@lru_cache(maxsize=None)
def blocks():
    return sp.load(SCENES / "blocks_model.sp")


@lru_cache(maxsize=None)
def blocks_world():
    return World(blocks())


@lru_cache(maxsize=None)
def blocks_plan(**kw):
    return plan(blocks(), reproducible=True, **kw)


def removal_order(p) -> list[str]:
    return [n for s in p.steps if s.action == "remove" for n in s.parts]


def test_blocks_model_disassembly_is_complete_and_checks():
    p = blocks_plan()
    assert p.complete and p.unresolved == ()
    assert p.operation == "disassembly"
    assert sorted(removal_order(p)) == sorted(blocks().names)
    assert all(s.action == "remove" and s.planner == "straight" and len(s.path) == 2 for s in p.steps)
    rep = sp.check(blocks(), p)
    assert rep.ok, rep.problems


def test_holds_is_derived_from_the_geometry():
    """A bolt holds the parts its shank passes through (their solids with the holes filled share
    volume with it); a head resting on a face, or sbolt_4's tip touching inblock_1's top, do not."""
    assert G.holds(blocks()) == {
        "sbolt_1": ("base_1", "topblock_1"), "sbolt_2": ("base_1", "topblock_1"),
        "sbolt_3": ("base_1", "sblock_1"), "sbolt_4": ("base_1", "sblock_1"),
        "sbolt_5": ("base_1", "inblock_1"),
        "lbolt_1": ("base_1", "overhang_1"), "lbolt_2": ("base_1", "overhang_1"),
    }


def test_every_bolt_leaves_before_the_parts_it_holds():
    order = removal_order(blocks_plan())
    for bolt, held in G.holds(blocks()).items():
        for part in held:
            assert order.index(bolt) < order.index(part), (bolt, part, order)


def test_the_order_follows_the_seed():
    """The top (+y) first; visible parts frontmost first (lbolt_1 and lbolt_2 reach y = 8.25);
    each face exhausted before turning, so the approach changes only twice (+y, then +z, then
    +x); the seed's Appendix A: "removing successfully in turn lbolt_2, overhang, and" the bolts
    on the topblock."""
    p = blocks_plan()
    approaches = [tuple(s.approach) for s in p.steps]
    assert approaches[0] == (0.0, 1.0, 0.0)
    assert removal_order(p)[:3] == ["lbolt_1", "lbolt_2", "overhang_1"]
    changes = sum(1 for a, b in zip(approaches, approaches[1:]) if a != b)
    assert changes == p.stats["approach_changes"] == 2
    runs = [approaches[0]] + [b for a, b in zip(approaches, approaches[1:]) if a != b]
    assert len(set(runs)) == len(runs)  # no face is come back to
    assert set(removal_order(p)[:6]) == {"lbolt_1", "lbolt_2", "overhang_1", "sbolt_1", "sbolt_2", "topblock_1"}
    for s in p.steps:  # every straight removal leaves toward the robot
        d = s.path[-1][:3] - s.path[0][:3]
        assert np.allclose(d / np.linalg.norm(d), s.approach)


def test_assembly_is_the_disassembly_reversed():
    d = blocks_plan()
    a = blocks_plan(operation="assembly")
    assert a.operation == "assembly" and a.complete
    assert [s.part for s in a.steps] == [s.part for s in reversed(d.steps)]
    for sa, sd in zip(a.steps, reversed(d.steps)):
        assert sa.action == "insert"
        assert np.array_equal(sa.path, sd.path[::-1])
        assert np.allclose(sa.path[-1], g.IDENTITY)
    rep = sp.check(blocks(), a)
    assert rep.ok, rep.problems


def test_repair_of_inblock_takes_out_sbolt_5_and_inblock_only():
    p = blocks_plan(operation="repair", target="inblock_1")
    assert p.complete and p.operation == "repair" and p.target == "inblock_1"
    assert [(s.part, s.action) for s in p.steps] == [
        ("sbolt_5", "remove"), ("inblock_1", "remove"), ("inblock_1", "insert"), ("sbolt_5", "insert")]
    assert np.array_equal(p.steps[3].path, p.steps[0].path[::-1])
    assert sp.check(blocks(), p).ok


#: What must leave to free each part of the blocks model by straight moves, from the geometry and
#: the fastener attribute: a bolt holds every part its shank passes through (threads are not
#: modelled, so without the attribute the base could slide down off the blind holes of the bolts
#: that stand in it); sbolt_2's head lies under the overhang's arm (so the overhang and its two
#: bolts go first); the base is held by all seven bolts and, once they are out, slides off along -x,
#: leaving the inblock_1 of its pocket (open at +x) where it is; the topblock can slide out along +x
#: under the arm once its bolts are out, but sbolt_2 can only leave upward, past the arm.
REPAIR_SETS = {
    "base_1": {"lbolt_1", "lbolt_2", "overhang_1", "sbolt_1", "sbolt_2", "sbolt_3", "sbolt_4",
               "sbolt_5"},
    "inblock_1": {"sbolt_5"},
    "sblock_1": {"sbolt_3", "sbolt_4"},
    "topblock_1": {"lbolt_1", "lbolt_2", "overhang_1", "sbolt_1", "sbolt_2"},
    "overhang_1": {"lbolt_1", "lbolt_2"},
    "sbolt_2": {"lbolt_1", "lbolt_2", "overhang_1"},
    "sbolt_1": set(), "sbolt_3": set(), "sbolt_4": set(), "sbolt_5": set(),
    "lbolt_1": set(), "lbolt_2": set(),
}


_FAST_REPAIRS = ("base_1", "topblock_1", "sbolt_2")


@pytest.mark.parametrize("target", [t if t in _FAST_REPAIRS else pytest.param(t, marks=pytest.mark.slow)
                                    for t in sorted(REPAIR_SETS)])
def test_repair_removes_only_what_blocks_the_target(target):
    p = blocks_plan(operation="repair", target=target)
    assert p.complete
    removed = [s for s in p.steps if s.action == "remove"]
    inserted = [s for s in p.steps if s.action == "insert"]
    assert removed[-1].part == target
    assert {s.part for s in removed} == REPAIR_SETS[target] | {target}
    assert [s.part for s in inserted] == [s.part for s in reversed(removed)]
    # every part taken out besides the target holds a later one (a fastener) or is in the way of a
    # later removal's path
    w = blocks_world()
    holds = h.fastened(blocks())
    for k, s in enumerate(removed[:-1]):
        w.set_present(set(blocks().names) - {r.part for r in removed[:k]})
        later = removed[k + 1:]
        assert any(r.part in holds.get(s.part, ()) or
                   s.part in w.sweep(r.part, g.unit(r.path[-1][:3]), float(np.linalg.norm(r.path[-1][:3])))
                   .blockers for r in later), (target, s.part)
    assert sp.check(blocks(), p).ok


def test_repair_of_several_targets():
    p = blocks_plan(operation="repair", target=("inblock_1", "sblock_1"))
    removed = {s.part for s in p.steps if s.action == "remove"}
    assert p.complete and removed == {"sbolt_5", "inblock_1", "sbolt_3", "sbolt_4", "sblock_1"}
    assert sp.check(blocks(), p).ok


def test_bad_options_are_planning_errors():
    with pytest.raises(PlanningError, match="target"):
        plan(blocks(), operation="repair")
    with pytest.raises(PlanningError, match="nosuchpart"):
        plan(blocks(), operation="repair", target="nosuchpart")
    with pytest.raises(PlanningError):
        plan(blocks(), target="inblock_1")
    with pytest.raises(PlanningError):
        plan(blocks(), operation="explode")
    with pytest.raises(PlanningError):
        plan(blocks(), time_limit=0)
    with pytest.raises(PlanningError, match="planner"):
        plan(blocks(), planners=("nosuchplanner",))
    with pytest.raises(PlanningError):
        plan(blocks(), frobnicate=True)


def test_an_unsolvable_pair_is_reported_not_found_with_its_blockers():
    """A ring on a bar with caps: no straight move frees either, and nothing proves that no
    motion does (the ring rattles on the bar), so each is "not-found", not "inseparable"."""
    asm = G.ring_on_closed_bar(free_blocks=2)
    p = plan(asm, planners=("straight",))
    assert not p.complete
    assert removal_order(p) == ["free_1", "free_2"]
    got = {u.parts: u for u in p.unresolved}
    assert set(got) == {("bar",), ("ring",)}
    assert got[("bar",)].blocked_by == ("ring",) and got[("ring",)].blocked_by == ("bar",)
    for u in p.unresolved:
        assert u.reason == "not-found" and u.tried and u.planners == ("straight",)
        assert u.checks > 0 and u.seconds >= 0
    d = p.to_json()["unresolved"][0]
    assert d["reason"] == "not-found" and d["planners"] == ["straight"] and d["checks"] > 0
    assert sp.check(asm, p).ok


def _caged(gap: float = 0.0):
    """A cube in a closed box whose cavity is the cube grown by ``gap`` on every side."""
    outer = m.Difference(G.box((0, 0, 0), (4, 4, 4)), G.box((1 - gap,) * 3, (3 + gap,) * 3))
    return m.Assembly((m.Part("box", solid=outer), m.Part("cube", solid=G.box((1, 1, 1), (3, 3, 3)))))


def test_inseparable_only_where_every_small_motion_collides():
    tight = plan(_caged(), planners=("straight",))
    assert [(set(u.parts), u.reason) for u in tight.unresolved] == [({"box", "cube"}, "inseparable")]
    assert sp.check(_caged(), tight).ok
    # with room to rattle, the same cage proves nothing: not found
    loose = plan(_caged(0.2), planners=("straight",))
    assert {u.reason for u in loose.unresolved} == {"not-found"}


def test_a_pair_that_can_leave_together_is_moved_as_one_body():
    asm = G.ring_on_closed_bar(pairs=2)
    p = plan(asm, planners=("straight",))
    assert not p.complete
    groups = [s for s in p.steps if not isinstance(s.part, str)]
    assert len(groups) == 1 and set(groups[0].part) in ({"bar_1", "ring_1"}, {"bar_2", "ring_2"})
    # plan-format.md: parts that can only leave together are a step whose part is a list: the pair
    # that left as one body is the step; the other pair is what is left, each part not found
    reported = {u.parts[0] for u in p.unresolved}
    assert reported == {"bar_1", "ring_1", "bar_2", "ring_2"} - set(groups[0].part)
    assert all(u.reason == "not-found" for u in p.unresolved)
    assert sp.check(asm, p).ok
    assert [st["part"] for st in p.to_json()["steps"]] == [list(groups[0].part)]


def test_the_default_chain_finds_the_multi_segment_removal_of_the_l_slot():
    """Plain ``sp.plan`` (no planner named): the key in the L-shaped slot leaves by a path of
    several poses, not a straight move, and the plan checks."""
    asm = sp.load(SCENES / "l_slot.sp")
    p = plan(asm)
    assert p.complete
    key = next(s for s in p.steps if s.part == "peg_1")
    assert key.planner != "straight" and len(key.path) > 2
    assert sp.check(asm, p).ok


def test_sampling_planners_get_longer_runs_until_the_part_budget_is_spent():
    """Iterative deepening: with nothing found, OMPL runs again on the part with twice the time,
    within the part's budget; the answer is "not found within budget", with the planners that ran."""
    seen = []
    p = plan(G.ring_on_closed_bar(), planners=("straight", "axis-path", "ompl-se3"), query_time_limit=8.0,
             first_slice=0.5, progress=lambda e: seen.append(e) if e.kind == "try" and e.planner == "ompl-se3" else None)
    assert not p.complete
    runs = [e.query_left for e in seen if e.part == seen[0].part]
    assert len(runs) >= 2 and runs[:2] == [0.5, 1.0]
    assert all(b <= 2 * a + 1e-9 for a, b in zip(runs, runs[1:]))
    assert sum(runs) <= 8.0 + 1e-9
    # with two parts left the first spends its whole budget before the second gets its turn, which
    # has the sampling planner too (OMPL's task differs from the two sides)
    parts = [e.part for e in seen]
    first_done = max(i for i, q in enumerate(parts) if q == parts[0])
    assert set(parts[first_done + 1:]) <= {parts[-1]} and parts[-1] != parts[0]
    assert sum(e.query_left for e in seen if e.part == parts[-1]) <= 8.0 + 1e-9
    u = next(u for u in p.unresolved if u.parts == (seen[0].part,))
    assert u.reason == "not-found" and "ompl-se3" in u.planners and "axis-path" in u.planners


def test_a_gross_overlap_is_refused_with_the_pair_and_its_depth():
    a = m.Part("a", solid=G.box((0, 0, 0), (2, 2, 2)))
    b = m.Part("b", solid=G.box((1.2, 0, 0), (3.2, 2, 2)))   # 0.8 deep: 40 % of the smaller part
    with pytest.raises(PlanningError, match=r"parts a and b overlap by about 0\.[78]\d* .*more than 0\.1"):
        plan(m.Assembly((a, b)), planners=("straight",))


def test_a_small_overlap_is_allowed_recorded_and_kept_not_deepened():
    a = m.Part("a", solid=G.box((0, 0, 0), (2, 2, 2)))
    b = m.Part("b", solid=G.box((1.96, 0, 0), (3.96, 2, 2)))   # 0.04 deep
    asm = m.Assembly((a, b))
    p = plan(asm, planners=("straight",), check=True)
    assert p.complete
    (pa, pb, depth), = p.allowances
    assert {pa, pb} == {"a", "b"} and 0.04 <= depth < 0.06
    assert sp.plan.Plan.loads(p.dumps()).allowances == p.allowances
    # the move that leaves keeps the overlap (it separates along x, or slides clear along y / z)
    assert sp.check(asm, p).ok


def test_the_time_limit_stops_the_search_with_a_partial_plan():
    asm = G.bolted_assembly(4)
    p = plan(asm, time_limit=0.05)
    # the plan's clock starts before the collision world is built (the budget covers meshing too),
    # so the seconds it reports are at least the limit; how far past it is the machine's business
    assert p.stats["seconds"] >= 0.05
    assert not p.complete
    assert {u.reason for u in p.unresolved} == {"timeout"}
    left = {n for u in p.unresolved for n in u.parts}
    assert left | set(removal_order(p)) == set(asm.names)
    assert sp.check(asm, p).ok


def test_a_deadline_anywhere_in_the_search_reports_timeout(monkeypatch):
    """Wherever the time limit runs out, the parts left are unresolved with reason "timeout" (a
    solvable assembly must never be reported blocked or inseparable because time ran out). The
    clock is faked: it stands still for ``k`` readings, then jumps past the deadline."""
    import itertools
    import time as _time
    asm = G.bolted_assembly(3)
    wrong = []
    for k in range(1, 90, 4):
        calls = itertools.count()
        monkeypatch.setattr(_time, "monotonic", lambda: 0.0 if next(calls) < k else 1e6)
        p = plan(asm, time_limit=10.0)
        monkeypatch.undo()
        reasons = {u.reason for u in p.unresolved}
        if not p.complete and reasons != {"timeout"}:
            wrong.append((k, sorted(reasons), len(p.steps)))
            break
    assert wrong == []


@pytest.mark.parametrize("make", [blocks, lambda: G.bolted_assembly(3, oblique=True)],
                         ids=["blocks", "oblique"])
def test_plans_are_deterministic(make):
    asm = make()
    a = plan(asm, reproducible=True).dumps()
    b = plan(asm, reproducible=True).dumps()
    assert a == b
    assert '"seconds": 0.0' in a


def test_the_baseline_finds_the_same_plan_with_more_work():
    """Previous experience and the broadphase only save work: without them the search makes the
    same choices and so the same plan."""
    fast = blocks_plan()
    slow = blocks_plan(use_experience=False, broadphase=False)
    assert [s.to_json() for s in fast.steps] == [s.to_json() for s in slow.steps]
    assert slow.stats["planner_calls"]["straight"] > fast.stats["planner_calls"]["straight"]


def test_planners_come_from_entry_points_and_search_never_imports_them():
    from sp.query import available_planners, load_planners
    assert "straight" in available_planners()
    (sp_straight,) = load_planners(["straight"], {"straight": {"max_directions": 4}})
    assert sp_straight.max_directions == 4 and sp_straight.name == "straight"
    with pytest.raises(PlanningError):
        load_planners(["straight"], {"straight": {"no_such_setting": 1}})
    code = ("import sys, sp.search, sp.query; "
            "assert not any(m == 'planners' or m.startswith('planners.') for m in sys.modules), "
            "sorted(m for m in sys.modules if m.startswith('planners'))")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)
    for f in sorted((REPO / "sp" / "search").glob("*.py")):
        src = f.read_text()
        assert "import planners" not in src and "from planners" not in src, f.name


def test_planner_objects_can_be_given_directly():
    """A planner is anything with ``name``, ``cost`` and ``plan(query)``: the search only sees the
    protocol."""
    from planners.straight import StraightPlanner
    from sp.query import RemovalPlanner
    calls = []

    class Counting(StraightPlanner):
        def plan(self, query):
            calls.append(query.part)
            return super().plan(query)

    assert isinstance(Counting(), RemovalPlanner)
    p = plan(blocks(), planner_objects=[Counting()])
    assert p.complete and calls


def test_two_parts_left_get_every_costly_planner_in_turn():
    """With two parts left, removing either is the same relative motion: the chain runs on the
    first part (here the maze's peg: follow fails, axis-path frees it) before any costly planner
    runs on the second. The base never gets a follow try; planners outer and parts inner, it would
    have had one between the peg's two."""
    tries = []

    def progress(e):
        if e.kind == "try" and e.planner != "straight":
            tries.append((e.part, e.planner))

    p = plan(sp.load(SCENES / "maze.sp"), planners=("straight", "follow", "axis-path"), seed=0,
             progress=progress)
    assert p.complete
    assert tries == [("peg_1", "follow"), ("peg_1", "axis-path")]
    assert [(s.part, s.planner) for s in p.steps] == [("peg_1", "axis-path"), ("base_1", "straight")]


def test_straight_tries_directions_in_the_query_order_and_reports_blockers():
    from planners.straight import StraightPlanner
    from sp.query import RemovalQuery, Status
    w = World(blocks())
    r = StraightPlanner().plan(RemovalQuery("topblock_1", w, (Y, -Y, np.array([1.0, 0, 0]))))
    assert r.status is Status.BLOCKED and r.complete
    assert r.tried == ("straight +y", "straight -y", "straight +x")
    # every part along each of the three moves (complete blockers): up, the bolts and the arm;
    # down, everything under it; along +x, the bolts' shanks
    assert r.blockers == {"sbolt_1", "sbolt_2", "overhang_1", "base_1", "inblock_1", "sbolt_4", "sbolt_5"}
    w.remove("sbolt_1")
    w.remove("sbolt_2")
    r = StraightPlanner().plan(RemovalQuery("topblock_1", w, (Y, np.array([1.0, 0, 0]))))
    assert r.found and np.allclose(r.direction, (1, 0, 0)) and r.tried == ("straight +y", "straight +x")
    assert w.outside_boundary("topblock_1", r.path[-1])


def test_progress_events():
    events = []
    plan(blocks(), progress=events.append)
    kinds = [e.kind for e in events]
    assert kinds[0] == "start" and kinds[-1] == "done"
    assert kinds.count("step") == 12 and "approach" in kinds and "try" in kinds
    assert events[0].total == 12


def _bolts_on_many_axes(k: int):
    """A base block with ``k`` bolts in blind holes, each along its own axis (30 degrees off +y,
    at k azimuths), heads clear of the top face: every bolt can only leave along its own axis,
    then the base leaves."""
    import math
    from sp import model as m
    parts, base = [], G.box((0, 0, 0), (20, 10, 20))
    for i in range(k):
        az = 2 * math.pi * i / k
        u = np.array([0.5 * math.cos(az), math.cos(math.radians(30)), 0.5 * math.sin(az)])
        top = np.array([10 + 6 * math.cos(az), 10.0, 10 + 6 * math.sin(az)])
        head = top + 0.6 * u
        parts.append(m.Part(f"bolt_{i}", solid=m.Union(G.cylinder(head, 0.3 * u, 0.6),
                                                       G.cylinder(head, -2.6 * u, 0.25)),
                            attributes=(G.FASTENER,)))
        base = m.Difference(base, G.cylinder(top + 0.2 * u, -2.7 * u, 0.25))
    return m.Assembly(tuple([m.Part("base", solid=base)] + parts))


def test_bolts_on_a_few_oblique_axes_leave_along_them():
    asm = _bolts_on_many_axes(4)
    assert World(asm).overlapping_pairs() == []
    p = plan(asm)
    assert p.complete and sp.check(asm, p).ok


def test_every_part_is_tried_along_its_own_principal_axes():
    asm = _bolts_on_many_axes(8)
    p = plan(asm)
    assert p.complete, [u.to_json() for u in p.unresolved]


def test_several_removal_paths_on_request_are_distinct_valid_and_drawn(tmp_path):
    """``paths=3``: a block on a plate keeps its straight exit and up to two more, each more than
    30 degrees from the others, every one valid (the check sweeps them all); a bolt with one way out
    keeps one. A path shortened into a neighbour is caught; the alternatives survive the JSON and
    the reversal into an assembly, and ``sp show`` draws them."""
    asm = blocks()
    p = plan(asm, paths=3, reproducible=True)
    assert p.complete
    by = {s.part: s for s in p.steps}
    assert len(by["topblock_1"].alternatives) == 2 and by["sbolt_1"].alternatives == ()
    for s in p.steps:
        exits = [s.path[-1, :3] - s.path[-2, :3]] + [a[-1, :3] - a[-2, :3] for _, a in s.alternatives]
        exits = [e / np.linalg.norm(e) for e in exits]
        assert all(float(np.dot(a, b)) < np.cos(np.radians(30)) for i, a in enumerate(exits)
                   for b in exits[i + 1:])
    assert sp.check(asm, p).ok
    again = sp.plan.Plan.loads(p.dumps())
    assert again.dumps() == p.dumps()
    assert sp.check(asm, p.assembly()).ok
    # an alternative cut short, inside the base: the check says which step and which alternative
    from dataclasses import replace
    k = next(i for i, s in enumerate(p.steps) if s.part == "topblock_1")
    name, alt = p.steps[k].alternatives[0]
    short = alt.copy()
    short[-1, :3] = 0.05 * alt[-1, :3]
    bad = replace(p, steps=p.steps[:k] + (replace(p.steps[k], alternatives=((name, short),)),) + p.steps[k + 1:])
    rep = sp.check(asm, bad)
    assert not rep.ok and any("alternative 1" in msg and "inside the boundary" in msg for msg in rep.problems)
    from sp.cli import main
    p.save(tmp_path / "plan.json")
    html = tmp_path / "plan.html"
    assert main(["-q", "show", str(SCENES / "blocks_model.sp"), "--plan", str(tmp_path / "plan.json"),
                 "-o", str(html), "--paths"]) == 0
    assert "alternative paths" in html.read_text()
    with pytest.raises(PlanningError, match="paths"):
        plan(asm, paths=0)


def test_a_planner_that_fails_costs_its_try_not_the_plan(caplog):
    """A planner bug (an exception where an answer is due) is logged, counts as a blocked try with
    the error in ``tried``, and the next planner still runs."""
    import logging
    from planners.axis_path import AxisPathPlanner
    from planners.straight import StraightPlanner

    class Broken:
        name, cost = "broken", 1

        def plan(self, query):
            raise OverflowError("math range error")

    asm = sp.load(SCENES / "l_slot.sp")
    with caplog.at_level(logging.WARNING, logger="sp"):
        p = plan(asm, planner_objects=[StraightPlanner(), Broken(), AxisPathPlanner()], check=True)
    assert p.complete and any(s.planner == "axis-path" for s in p.steps)
    assert any("planner broken failed" in r.getMessage() for r in caplog.records)


def _lipped_hole(tmp_path, lip: float):
    """Meshes: a peg 2 wide in a hole of its width whose top lip is ``lip`` narrower on each side
    (a mesh export's slight interference); the scene's default tolerance is about 1.4e-3."""
    import manifold3d as mf
    import trimesh

    def box(lo, hi):
        return mf.Manifold.cube(np.subtract(hi, lo).tolist()).translate(list(lo))

    base = box((-4, -4, 0), (4, 4, 6)) - box((-1, -1, 1), (1, 1, 5.5)) - box((-1 + lip, -1 + lip, 5.4), (1 - lip, 1 - lip, 7))
    peg = box((-1, -1, 1), (1, 1, 5.3))
    for name, man in (("base", base), ("peg", peg)):
        mesh = man.to_mesh()
        trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)).export(tmp_path / f"{name}.stl")
    return sp.load(tmp_path)


def test_a_mesh_scene_not_found_at_the_default_tolerance_is_tried_at_coarser_ones(tmp_path):
    asm = _lipped_hole(tmp_path, 0.004)
    p = plan(asm, planners=("straight",), check=True)
    tried = p.stats["tolerances_tried"]
    assert p.complete and len(tried) >= 2 and p.tolerance == tried[-1] > tried[0]
    assert tried == sorted(tried) and tried[1] / tried[0] == pytest.approx(8.0)
    assert sp.check(asm, p).ok
    # a tolerance given is held: no other is tried, and the peg is not found
    held = plan(asm, planners=("straight",), tolerance=tried[0])
    assert not held.complete and "tolerances_tried" not in held.stats


def test_a_fastening_that_deadlocks_with_the_geometry_names_the_cycle():
    """A bolt threaded into a block whose own closed cap covers the bolt's head: the block is held
    by the bolt, and the bolt is blocked by the block. The report says so, link by link, and that
    the block was not swept (held)."""
    cap = G.box((-2, -2, 0), (2, 2, 4))
    block = m.Difference(cap, m.Union(G.cylinder((0, 0, 0.5), (0, 0, 2.6), 0.4),
                                      G.cylinder((0, 0, 3.0), (0, 0, 0.5), 0.9)))
    bolt = G.bolt((0, 0, 3.0), (0, 0, 1), 2.5, 0.4, 0.9, 0.5)
    asm = m.Assembly((m.Part("block", solid=block),
                      m.Part("bolt", solid=bolt, attributes=(G.FASTENER,))))
    p = plan(asm, planners=("straight",), check=True)
    assert not p.complete
    got = {u.parts[0]: u for u in p.unresolved}
    assert got["block"].reason == "blocked"
    assert got["block"].cycle == ("block held by bolt", "bolt blocked by block")
    assert "straight: held by bolt" in got["block"].tried
    assert "bolt" in got["block"].blocked_by


def test_the_last_part_leaves_even_when_the_time_is_up(monkeypatch):
    """When the plan's time runs out just as the last but one part leaves, the last part, alone,
    still leaves straight (nothing is left for it to collide with): the plan is complete, not
    "timeout" for a part that needs no search. With two or more parts left the time still ends
    the plan."""
    from sp.formats import load
    from sp.check import check
    from sp.search import Search
    asm = load(SCENES / "l_slot.sp")
    monkeypatch.setattr(Search, "time_up", lambda self: len(self.present_list()) <= 1)
    p = plan(asm, seed=0)
    assert p.complete, p.unresolved
    assert [s.part for s in p.steps] == ["peg_1", "base_1"] and p.steps[-1].planner == "straight"
    assert check(asm, p).ok
    monkeypatch.setattr(Search, "time_up", lambda self: True)
    p = plan(asm, seed=0)
    assert not p.complete and not p.steps and {u.reason for u in p.unresolved} == {"timeout"}
