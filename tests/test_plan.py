"""Plans: the ``sp-plan`` JSON (docs/plan-format.md), the seed's Appendix C text, and
``sp.check``, which must reject every kind of tampered plan."""

from __future__ import annotations

import copy
import json
import re
from functools import lru_cache

import numpy as np
import pytest

import sp
from sp import geometry as g
from sp.errors import PlanError
from sp.formats import kr
from sp.check import check
from sp.plan import Plan, Step
from sp.search import plan

from conftest import SCENES

#: The example of docs/plan-format.md, verbatim.
EXAMPLE = """{
  "format": "sp-plan",
  "version": 1,
  "scene": "scenes/blocks_model.sp",
  "operation": "disassembly",
  "target": null,
  "tolerance": 0.0017,
  "boundary": {"min": [-0.1, -0.1, -0.1], "max": [10.1, 8.35, 5.35]},
  "complete": true,
  "steps": [
    {
      "part": "lbolt_1",
      "action": "remove",
      "planner": "straight",
      "approach": [0.0, 1.0, 0.0],
      "path": [[0, 0, 0, 1, 0, 0, 0], [0, 4.25, 0, 1, 0, 0, 0]],
      "robot": null
    }
  ],
  "unresolved": [],
  "stats": {"seconds": 0.4, "collision_checks": 10234, "planner_calls": {"straight": 14}}
}"""


@lru_cache(maxsize=None)
def blocks():
    return sp.load(SCENES / "blocks_model.sp")


@lru_cache(maxsize=None)
def good(operation="disassembly", target=None):
    return plan(blocks(), operation=operation, target=target, reproducible=True)


def tampered(p: Plan, steps, upto: str | None = None) -> Plan:
    """``p`` with ``steps``; with ``upto``, only the steps up to the (first) step of that part, so
    that the check stays short (the parts left out are then reported too)."""
    from dataclasses import replace
    steps = list(steps)
    if upto is not None:
        steps = steps[: next(k for k, s in enumerate(steps) if s.part == upto) + 1]
    return replace(p, steps=tuple(steps))


def index(p: Plan, part: str) -> int:
    return next(k for k, s in enumerate(p.steps) if s.part == part)


# ------------------------------------------------------------------------------------- JSON


def test_the_format_example_loads():
    p = Plan.loads(EXAMPLE)
    assert p.operation == "disassembly" and p.complete and p.target is None
    assert p.tolerance == 0.0017
    assert np.allclose(p.boundary.hi, (10.1, 8.35, 5.35))
    (s,) = p.steps
    assert s.part == "lbolt_1" and s.action == "remove" and s.planner == "straight"
    assert s.path.shape == (2, 7) and np.allclose(s.path[1], (0, 4.25, 0, 1, 0, 0, 0))
    assert np.allclose(s.approach, (0, 1, 0)) and s.robot is None
    assert p.stats["collision_checks"] == 10234


def test_written_plans_have_the_keys_of_the_format():
    ex = json.loads(EXAMPLE)
    d = json.loads(good().dumps())
    assert set(d) - {"units"} == set(ex)
    assert list(d)[: len(ex)] == list(ex)  # in the order of the format page
    for st in d["steps"]:
        assert set(st) == set(ex["steps"][0])
        assert len(st["path"]) >= 2 and all(len(q) == 7 for q in st["path"])
        assert st["path"][0] == [0, 0, 0, 1, 0, 0, 0] or np.allclose(st["path"][0], g.IDENTITY)
    assert {"seconds", "collision_checks"} <= set(d["stats"])
    assert d["format"] == "sp-plan" and d["version"] == 1


@pytest.mark.parametrize("op", ["disassembly", "assembly", "repair"])
def test_json_round_trip(op, tmp_path):
    p = good(op, "inblock_1" if op == "repair" else None)
    text = p.dumps()
    q = Plan.loads(text)
    assert q.dumps() == text
    assert q.operation == p.operation and q.target == p.target and q.complete == p.complete
    for a, b in zip(p.steps, q.steps):
        assert a.part == b.part and a.action == b.action and np.array_equal(a.path, b.path)
    f = tmp_path / "p.json"
    p.save(f)
    assert f.read_text() == text and Plan.load(f).dumps() == text


def test_unresolved_and_group_steps_round_trip():
    from sp.generators import ring_on_closed_bar
    p = plan(ring_on_closed_bar(pairs=2), reproducible=True, planners=("straight",))
    d = json.loads(p.dumps())
    assert isinstance(d["steps"][0]["part"], list)
    assert all(set(u) == {"part", "reason", "blocked_by", "tried", "planners", "seconds", "checks"}
               for u in d["unresolved"])
    assert Plan.loads(p.dumps()).dumps() == p.dumps()


def _broken(mutate) -> str:
    d = json.loads(EXAMPLE)
    mutate(d)
    return json.dumps(d)


BAD = {
    "not json": "{",
    "not an object": "[1, 2]",
    "wrong format": _broken(lambda d: d.update(format="other")),
    "wrong version": _broken(lambda d: d.update(version=2)),
    "no operation": _broken(lambda d: d.pop("operation")),
    "bad operation": _broken(lambda d: d.update(operation="explode")),
    "no tolerance": _broken(lambda d: d.pop("tolerance")),
    "negative tolerance": _broken(lambda d: d.update(tolerance=-1)),
    "no boundary": _broken(lambda d: d.pop("boundary")),
    "inverted boundary": _broken(lambda d: d.update(boundary={"min": [1, 1, 1], "max": [0, 0, 0]})),
    "no complete": _broken(lambda d: d.pop("complete")),
    "no steps": _broken(lambda d: d.pop("steps")),
    "step without path": _broken(lambda d: d["steps"][0].pop("path")),
    "path of one pose": _broken(lambda d: d["steps"][0].update(path=[[0, 0, 0, 1, 0, 0, 0]])),
    "pose of 6 numbers": _broken(lambda d: d["steps"][0].update(path=[[0, 0, 0, 1, 0, 0], [0, 1, 0, 1, 0, 0]])),
    "quaternion not unit": _broken(lambda d: d["steps"][0]["path"].__setitem__(1, [0, 4, 0, 2, 0, 0, 0])),
    "bad action": _broken(lambda d: d["steps"][0].update(action="throw")),
    "no part": _broken(lambda d: d["steps"][0].pop("part")),
    "no planner": _broken(lambda d: d["steps"][0].pop("planner")),
    "bad approach": _broken(lambda d: d["steps"][0].update(approach=[0, 1])),
    "bad unresolved reason": _broken(lambda d: d.update(unresolved=[{"part": "x", "reason": "lazy"}])),
}


@pytest.mark.parametrize("text", list(BAD.values()), ids=list(BAD))
def test_malformed_plans_are_plan_errors(text):
    with pytest.raises(PlanError):
        Plan.loads(text, "bad.json")


def test_a_plan_error_names_the_file_and_the_step(tmp_path):
    f = tmp_path / "bad.json"
    f.write_text(BAD["path of one pose"])
    with pytest.raises(PlanError, match=r"bad\.json.*step 1.*path"):
        Plan.load(f)
    with pytest.raises(PlanError, match="cannot read"):
        Plan.load(tmp_path / "missing.json")


UNKNOWN = {
    "unknown top-level field": _broken(lambda d: d.update(colour="red")),
    "unknown step field": _broken(lambda d: d["steps"][0].update(speed=3)),
    "unknown unresolved field": _broken(lambda d: d.update(unresolved=[{"part": "x", "reason": "blocked",
                                                                        "blocked_by": [], "tried": [],
                                                                        "why": "?"}])),
}
MISSING = {
    "no unresolved": _broken(lambda d: d.pop("unresolved")),
    "no stats": _broken(lambda d: d.pop("stats")),
    "stats without collision_checks": _broken(lambda d: d["stats"].pop("collision_checks")),
    "no target": _broken(lambda d: d.pop("target")),
    "no scene": _broken(lambda d: d.pop("scene")),
    "step without approach": _broken(lambda d: d["steps"][0].pop("approach")),
    "step without robot": _broken(lambda d: d["steps"][0].pop("robot")),
}


@pytest.mark.parametrize("text", list(UNKNOWN.values()), ids=list(UNKNOWN))
def test_unknown_fields_are_plan_errors(text):
    with pytest.raises(PlanError):
        Plan.loads(text, "bad.json")


@pytest.mark.parametrize("text", list(MISSING.values()), ids=list(MISSING))
def test_missing_fields_are_plan_errors(text):
    with pytest.raises(PlanError):
        Plan.loads(text, "bad.json")


# ------------------------------------------------------------------------ Appendix C text

SEED_APPENDIX_C = [
    ("base_1", (-5.25, 0, 0)), ("inblock_1", (-1.25, 0, 0)), ("sbolt_5", (-2.25, 0, 0)),
    ("sblock_1", (0, 0, -1.25)), ("sbolt_4", (0, 0, -2.25)), ("sbolt_3", (0, 0, -2.25)),
    ("topblock_1", (0, -3.25, 0)), ("sbolt_1", (0, -4.25, 0)), ("sbolt_2", (0, -4.25, 0)),
    ("overhang_1", (0, -3.25, 0)), ("lbolt_2", (0, -4.25, 0)), ("lbolt_1", (0, -4.25, 0)),
]
"""The seed's Appendix C: the assembly order and each part's motion vector."""

_NUM = r"(?:-\(\d\.\d+E[+-]\d\d\)|\d\.\d+E[+-]\d\d)"
_VECTOR = re.compile(rf"^\(({_NUM}), ({_NUM}), ({_NUM})\)$")


def _seed_float(s: str) -> float:
    neg = s.startswith("-(")
    return -float(s[2:-1]) if neg else float(s)


def test_assembly_text_has_the_layout_of_appendix_c():
    """For each part in assembly order: its motion vector in the seed's number form, then its
    description (as ``.sp`` facts) at its initial position, outside the assembly; moving it by the
    vector assembles it.

    Against the seed's Appendix C: the same order but for sbolt_1 and sbolt_2, which change places
    for the reason test_heuristics.test_appendix_a_approach_and_visibility explains (the bolt under
    the overhang's arm, sbolt_2, leaves last of the topblock's bolts, so it goes in first); and
    every vector is the seed's and 0.15 longer in the same direction: the seed moves each part
    until its box reaches the model's box, sp until it has left a boundary 0.1 (1 % of the model's
    diagonal, rounded) outside the model's box by more than the tolerance, rounded up to 0.1.
    """
    asm = blocks()
    p = good("assembly")
    text = p.to_text(asm)
    lines = text.splitlines()
    assert lines[0].startswith("% sp plan: assembly")
    blocks_ = [b.strip("\n").splitlines() for b in "\n".join(lines[1:]).split("\n\n") if b.strip()]
    assert len(blocks_) == len(p.steps) == 12
    order = []
    for step, blk in zip(p.steps, blocks_):
        mt = _VECTOR.match(blk[0])
        assert mt, blk[0]
        vec = np.array([_seed_float(x) for x in mt.groups()])
        assert np.allclose(vec, step.path[-1][:3] - step.path[0][:3])
        assert blk[1].startswith(f"{step.part}(")
        listed = kr.loads(f"partlist([{step.part}]).\n" + "\n".join(blk[1:]) + "\n").part(step.part)
        env_listed = g.part_envelope(listed)
        env_assembled = g.part_envelope(asm.part(step.part))
        assert np.allclose(env_listed.lo + vec, env_assembled.lo)
        assert np.allclose(env_listed.hi + vec, env_assembled.hi)
        assert not env_listed.overlaps(p.boundary)
        order.append((step.part, vec))
    seed = dict(SEED_APPENDIX_C)
    swap = {"sbolt_1": "sbolt_2", "sbolt_2": "sbolt_1"}
    assert [swap.get(n, n) for n, _ in order] == [n for n, _ in SEED_APPENDIX_C]
    for name, vec in order:
        sv = np.array(seed[name], dtype=float)
        length = float(np.linalg.norm(sv))
        assert np.allclose(vec, sv / length * (length + 0.15)), (name, vec, sv)


def test_seed_number_form():
    from sp.formats.appendix_c import seed_number as _seed_num
    assert _seed_num(5.25) == "0.525E+01"
    assert _seed_num(-5.25) == "-(0.525E+01)"
    assert _seed_num(0.0) == "0.00E+00"
    assert _seed_num(-0.0) == "0.00E+00"
    assert _seed_num(0.25) == "0.25E+00"
    assert _seed_num(10.25) == "0.1025E+02"


def test_disassembly_text_lists_parts_at_their_assembled_position():
    text = good().to_text(blocks())
    assert text.startswith("% sp plan: disassembly")
    first = text.split("\n\n")[0].splitlines()
    assert first[1] == "(0.00E+00, 0.44E+01, 0.00E+00)" and first[2].startswith("lbolt_1(")
    assert "curve_22(circarc(center(1.0, 8.0, 1.0), radius(0.375)))." in text


# ----------------------------------------------------------------------------------- check


def test_check_accepts_the_plans_sp_makes():
    for op, t in (("assembly", None), ("repair", "topblock_1")):
        rep = check(blocks(), good(op, t))
        assert rep.ok and rep.problems == (), (op, rep.problems)
        assert rep.checks > 0


def test_check_is_finer_than_the_planner():
    from sp.world import World
    rep = check(blocks(), good())
    assert rep.resolution == pytest.approx(World(blocks()).resolution / 4)
    assert rep.tolerance == good().tolerance


def test_check_rejects_a_step_moved_before_its_blocker():
    p = good()
    steps = list(p.steps)
    i, j = index(p, "sbolt_5"), index(p, "inblock_1")
    steps.insert(i, steps.pop(j))  # inblock_1 before the bolt through it
    rep = check(blocks(), tampered(p, steps, upto="inblock_1"))
    assert not rep.ok
    assert any("inblock_1" in m and "sbolt_5" in m and "passes through" in m for m in rep.problems), rep.problems
    # the base before everything
    steps = list(p.steps)
    steps.insert(0, steps.pop(index(p, "base_1")))
    rep = check(blocks(), tampered(p, steps, upto="base_1"))
    assert any("base_1 passes through" in m for m in rep.problems), rep.problems


def test_check_rejects_a_path_that_ends_inside_the_boundary():
    p = good()
    steps = list(p.steps)
    k = index(p, "lbolt_1")
    path = steps[k].path.copy()
    path[-1, :3] *= 0.5
    steps[k] = Step(steps[k].part, steps[k].action, path, steps[k].planner, steps[k].approach)
    rep = check(blocks(), tampered(p, steps, upto="lbolt_1"))
    assert not rep.ok
    assert any("lbolt_1" in m and "inside the boundary" in m for m in rep.problems), rep.problems


def test_check_rejects_a_path_bent_through_another_part():
    """lbolt_1 first slides sideways (through the overhang and the base), then leaves upward."""
    p = good()
    steps = list(p.steps)
    k = index(p, "lbolt_1")
    s = steps[k]
    out = s.path[-1]
    bent = np.array([g.IDENTITY, g.pose((2.0, 0, 0)), g.pose((2.0, out[1], 0)), out])
    steps[k] = Step(s.part, s.action, bent, s.planner, s.approach)
    rep = check(blocks(), tampered(p, steps, upto="lbolt_1"))
    assert not rep.ok
    msg = [m for m in rep.problems if "lbolt_1" in m and "passes through" in m]
    assert msg and "overhang_1" in msg[0] and "base_1" in msg[0], rep.problems


def test_check_rejects_a_turn_through_another_part():
    """sbolt_5 turned by 90 degrees about its head before it leaves: the shank sweeps through the
    base."""
    p = good()
    steps = list(p.steps)
    k = index(p, "sbolt_5")
    s = steps[k]
    q = g.quat_from_axis_angle((0, 1, 0), np.pi / 2)
    c = np.array([5.0, 2.0, 2.0])  # the centre of the head's face on the base
    turned = g.pose(c - g.quat_matrix(q) @ c, q)
    path = np.array([g.IDENTITY, turned, g.compose(g.pose(s.path[-1][:3]), turned)])
    steps[k] = Step(s.part, s.action, path, s.planner, s.approach)
    rep = check(blocks(), tampered(p, steps, upto="sbolt_5"))
    assert not rep.ok and any("sbolt_5" in m and "base_1" in m for m in rep.problems), rep.problems


def test_check_rejects_a_missing_part():
    p = good()
    steps = [s for s in p.steps if s.part != "sbolt_3"]
    rep = check(blocks(), tampered(p, steps))
    assert not rep.ok
    assert any("sbolt_3" in m and "not removed" in m for m in rep.problems), rep.problems
    assert any("complete" in m for m in rep.problems)


def test_check_rejects_a_part_removed_twice():
    p = good()
    steps = list(p.steps)
    steps.append(steps[index(p, "lbolt_2")])
    rep = check(blocks(), tampered(p, steps))
    assert not rep.ok
    assert any("lbolt_2" in m and "twice" in m for m in rep.problems), rep.problems


def test_check_rejects_tampered_assemblies_and_repairs():
    a = good("assembly")
    steps = list(a.steps[:2]) + [a.steps[0]]  # the base inserted twice
    assert any("twice" in m for m in check(blocks(), tampered(a, steps)).problems)
    wrong_way = [Step(s.part, "remove", s.path[::-1].copy(), s.planner, s.approach) for s in a.steps[:1]]
    rep = check(blocks(), tampered(a, wrong_way))
    assert "step 1 (base_1 remove): an assembly only inserts parts" in rep.problems, rep.problems
    steps = [a.steps[1], a.steps[2], a.steps[0]]  # inblock_1 and its bolt before the base
    rep = check(blocks(), tampered(a, steps))
    assert any("base_1 passes through" in m for m in rep.problems), rep.problems
    r = good("repair", "inblock_1")
    steps = list(r.steps)
    steps[2], steps[3] = steps[3], steps[2]  # the bolt back before the block it holds
    rep = check(blocks(), tampered(r, steps))
    assert "step 4 (inblock_1 insert): inblock_1 passes through sbolt_5" in rep.problems, rep.problems
    assert any("reverse order of removal" in m for m in rep.problems), rep.problems
    rep = check(blocks(), tampered(r, r.steps[:2]))  # never put back
    assert "repair leaves parts out of the assembly: inblock_1, sbolt_5" in rep.problems, rep.problems


def test_check_rejects_a_step_that_does_not_start_at_the_assembled_pose():
    p = good()
    steps = list(p.steps)
    s = steps[0]
    path = s.path.copy()
    path[0, :3] = (0.0, 0.5, 0.0)
    steps[0] = Step(s.part, s.action, path, s.planner, s.approach)
    rep = check(blocks(), tampered(p, steps[:1]))
    assert not rep.ok and any("assembled pose" in m for m in rep.problems)


def test_check_rejects_unknown_parts_and_a_shrunk_boundary():
    from dataclasses import replace
    p = good()
    steps = list(p.steps)
    s = steps[0]
    steps[0] = Step("lbolt_9", s.action, s.path, s.planner, s.approach)
    assert any("unknown part" in m for m in check(blocks(), tampered(p, steps[:1])).problems)
    small = replace(p, boundary=g.Box(p.boundary.lo + 1.0, p.boundary.hi), steps=p.steps[:1])
    assert any("boundary" in m for m in check(blocks(), small).problems)


def test_tampering_through_json_is_caught_too():
    d = json.loads(good().dumps())
    d2 = copy.deepcopy(d)
    d2["steps"] = d2["steps"][::-1][:1]  # the base first
    assert d2["steps"][0]["part"] == "base_1"
    rep = check(blocks(), Plan.from_json(d2))
    assert any(m.startswith("step 1 (base_1 remove): base_1 passes through inblock_1") for m in rep.problems), \
        rep.problems


def test_check_rejects_an_inflated_tolerance():
    from dataclasses import replace
    p = good()
    s = p.steps[index(p, "topblock_1")]
    through = Step("topblock_1", "remove", np.array([g.IDENTITY, g.pose((5.4, 0, 0))]), s.planner,
                   np.array([1.0, 0, 0]))
    honest = check(blocks(), tampered(p, [through]))
    assert any("topblock_1 passes through sbolt_1, sbolt_2" in m for m in honest.problems), honest.problems
    inflated = check(blocks(), replace(tampered(p, [through]), tolerance=0.6))
    assert any("topblock_1" in m and ("passes through" in m or "tolerance" in m) for m in inflated.problems), \
        inflated.problems


def test_parts_named_like_keywords_round_trip_through_sp_and_the_plan(tmp_path):
    """A part named ``block``, ``model``, ``union`` or ``part`` (or anything else CAD gives) is a
    name like any other: through ``.sp``, the plan JSON and its check (issue 16)."""
    from sp import model as m
    rename = {"base_1": "block", "inblock_1": "model", "sblock_1": "union", "topblock_1": "part",
              "overhang_1": "Overhang 1 (left)"}
    asm = blocks()
    named = m.Assembly(tuple(m.Part(rename.get(p.name, p.name), solid=p.solid, attributes=p.attributes)
                             for p in asm.parts), units=asm.units)
    f = tmp_path / "named.sp"
    kr.write(named, f)
    back = sp.load(f)
    assert back.names == named.names and back == named
    p = plan(back, reproducible=True)
    assert p.complete
    q = Plan.loads(p.dumps())
    assert [s.part for s in q.steps] == [s.part for s in p.steps]
    assert set(rename.values()) <= {s.part for s in q.steps}
    rep = check(back, q)
    assert rep.ok, rep.problems
    # the same plan as with the original names, step for step
    want = [rename.get(s.part, s.part) for s in good().steps]
    assert [s.part for s in q.steps] == want


def test_check_tests_the_motion_between_poses_not_only_the_poses():
    """Both poses of the segment are free; the motion between them passes through two bolts. The
    segment turns (by 1e-7 rad: a millionth of the tolerance at the model's size), so the check
    must sample the motion itself, not sweep a pure translation from the assembled pose."""
    p = good()
    s = p.steps[index(p, "topblock_1")]
    q = g.quat_from_axis_angle((0, 0, 1), 1e-7)
    path = np.array([g.IDENTITY, g.pose((0, 0, 0), q), g.pose((5.4, 0, 0), q)])
    from sp.world import World
    w = World(blocks())
    assert not w.collisions("topblock_1", path[1]) and not w.collisions("topblock_1", path[2])
    rep = check(blocks(), tampered(p, [Step("topblock_1", "remove", path, s.planner, np.array([1.0, 0, 0]))]))
    assert any("topblock_1 passes through sbolt_1, sbolt_2" in m for m in rep.problems), rep.problems
