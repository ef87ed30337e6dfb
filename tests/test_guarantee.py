"""The guarantee (issue 8): every plan sp writes passes ``sp check``.

- A property test over randomly generated assemblies (bolted assemblies, straight or oblique; rings
  on closed bars, which cannot come apart; bolted grids) and the example scenes, with planner
  chains that include ``follow``, ``axis-path`` and OMPL planners under a short time limit, for disassembly,
  assembly and repair: the plan that ``sp.search.plan(..., check=True)`` returns passes
  :func:`sp.check.check`, and so does the plan read back from the JSON it writes.
- The same through the command for a few scenes: ``sp plan`` then ``sp check`` exits 0.
- ``sp plan`` runs the check itself and refuses to write a plan that fails it.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import hypothesis
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import sp  # noqa: E402
from sp import generators as G  # noqa: E402
from sp.formats import kr  # noqa: E402
from sp.check import check  # noqa: E402
from sp.plan import Plan  # noqa: E402
from sp.search import plan  # noqa: E402

from conftest import REPO, SCENES, run_main  # noqa: E402

COMMON = dict(deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
FAST = settings(max_examples=5, **COMMON)
SLOW = settings(max_examples=80, **COMMON)

_SCENES = {name: sp.load(SCENES / f"{name}.sp") for name in ("l_slot", "maze", "rotation_key", "bent_rod")}

assemblies = st.one_of(
    st.builds(lambda seed, oblique: ("bolted", G.bolted_assembly(seed, oblique=oblique, max_plates=2, max_bolts=2)),
              st.integers(0, 2 ** 16), st.sampled_from([None, True, False])),
    st.builds(lambda c, pairs, free: ("ring", G.ring_on_closed_bar(clearance=c, pairs=pairs, free_blocks=free)),
              st.sampled_from([0.0, 0.1, 0.25]), st.integers(1, 2), st.integers(0, 2)),
    st.builds(lambda n, seed: ("grid", G.bolted_grid(n, seed)), st.integers(3, 14), st.integers(0, 1000)),
    st.sampled_from(sorted(_SCENES.items())),
)
CHAINS = [("straight",), ("straight", "axis-path"), ("straight", "rrtconnect"), ("straight", "ompl-r3"),
          ("straight", "axis-path", "rrtconnect"), ("straight", "axis-path", "kpiece1"),
          ("straight", "bitstar"), ("straight", "follow"), ("straight", "follow", "axis-path", "rrtconnect")]


def _assert_written_plan_passes(asm, p) -> None:
    rep = check(asm, p)
    assert rep.ok, rep.problems
    back = Plan.loads(p.dumps())            # what is written, read back: the floats as written
    assert back.dumps() == p.dumps()
    rep = check(asm, back)
    assert rep.ok, rep.problems
    if p.operation == "disassembly" and p.complete:
        rep = check(asm, p.assembly())
        assert rep.ok, rep.problems


def _guarantee(named, chain, op, pick, time_limit=2.0):
    kind, asm = named
    opts = {}
    if op == "repair":
        opts["target"] = asm.names[pick % len(asm.names)]
    p = plan(asm, operation=op, planners=chain, time_limit=time_limit, check=True, reproducible=True, **opts)
    assert p.operation == op
    _assert_written_plan_passes(asm, p)
    if kind == "bolted" and op == "disassembly":   # solvable by construction, by straight moves
        assert p.complete, [u.to_json() for u in p.unresolved]
    if kind == "ring":                             # a ring never leaves its bar, nor the bar its ring
        for st_ in p.steps:
            for x in st_.parts:
                if x.startswith(("bar", "ring")):
                    sfx = x[3:] if x.startswith("bar") else x[4:]
                    assert {"bar" + sfx, "ring" + sfx} <= set(st_.parts), st_.parts


@FAST
@given(named=assemblies, chain=st.sampled_from(CHAINS), op=st.sampled_from(["disassembly", "assembly", "repair"]),
       pick=st.integers(0, 100))
@example(named=("l_slot", _SCENES["l_slot"]), chain=("straight", "axis-path", "rrtconnect"), op="disassembly", pick=0)
@example(named=("rotation_key", _SCENES["rotation_key"]), chain=("straight", "rrtconnect"), op="assembly", pick=0)
@example(named=("bent_rod", _SCENES["bent_rod"]), chain=("straight", "follow"), op="repair", pick=1)
@example(named=("ring", G.ring_on_closed_bar(clearance=0.25, pairs=1, free_blocks=0)), chain=("straight", "follow"),
         op="disassembly", pick=0)
def test_every_plan_sp_returns_passes_the_check(named, chain, op, pick):
    _guarantee(named, chain, op, pick)


@pytest.mark.slow
@SLOW
@given(named=assemblies, chain=st.sampled_from(CHAINS), op=st.sampled_from(["disassembly", "assembly", "repair"]),
       pick=st.integers(0, 100))
def test_every_plan_sp_returns_passes_the_check_many(named, chain, op, pick):
    _guarantee(named, chain, op, pick, time_limit=4.0)


COMMAND_CASES = {
    "oblique bolted assembly, straight": (lambda: G.bolted_assembly(5, oblique=True), "straight", ()),
    "rings on closed bars, axis-path and OMPL": (lambda: G.ring_on_closed_bar(pairs=2, free_blocks=1),
                                                "straight,axis-path,rrtconnect", ()),
}


def test_plans_written_by_the_command_pass_the_command_check(tmp_path):
    """``sp plan`` then ``sp check`` for a few scenes (the plans run side by side, then the checks)."""
    procs = []
    for k, (make, chain, extra) in enumerate(COMMAND_CASES.values()):
        scene = tmp_path / f"s{k}.sp"
        scene.write_text(kr.dumps(make()))
        out = tmp_path / f"s{k}.plan.json"
        procs.append((scene, out, subprocess.Popen(
            [sys.executable, "-m", "sp.cli", "-q", "plan", scene, "-o", out, "--planner", chain,
             "--time-limit", "2", *extra], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
    for (scene, out, p), case in zip(procs, COMMAND_CASES):
        _, err = p.communicate(timeout=300)
        assert p.returncode in (0, 2), (case, err)
        assert out.is_file() and json.loads(out.read_text())["format"] == "sp-plan"
    checks = [subprocess.Popen([sys.executable, "-m", "sp.cli", "check", scene, out], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
              for scene, out, _ in procs]
    for c, case in zip(checks, COMMAND_CASES):
        o, err = c.communicate(timeout=300)
        assert c.returncode == 0, (case, o, err)




def test_sp_plan_refuses_to_write_a_plan_that_fails_its_own_check(tmp_path, monkeypatch, capsys):
    """A planner that returns a path through another part: ``sp plan`` (which plans with
    check=True) refuses to write it, says why, exits 1, and a previous plan file is left as it was."""
    import sp.search as S
    from planners.straight import StraightPlanner
    from sp.query import RemovalResult, Status

    class Through(StraightPlanner):
        def plan(self, query):
            r = super().plan(query)
            if r.found and query.part == "lbolt_1":   # down through the base instead of up
                path = r.path.copy()
                path[-1][:3] = -path[-1][:3]
                return RemovalResult(Status.FOUND, self.name, path=path, direction=-r.direction,
                                     complete=True)
            return r

    monkeypatch.setattr(S, "load_planners", lambda names, settings=None: [Through()])
    out = tmp_path / "plan.json"
    out.write_text("previous\n")
    code, o, err = run_main(capsys, "plan", SCENES / "blocks_model.sp", "-o", out)
    assert code == 1 and "the plan failed its own independent check" in err and "Traceback" not in err
    assert "lbolt_1" in err and out.read_text() == "previous\n"


def test_the_api_refuses_a_plan_that_fails_its_check_only_when_asked():
    """``check=True`` raises PlanningError with the problems; ``check=False`` (the library's
    default) returns the plan, which ``sp.check`` then rejects."""
    from sp.errors import PlanningError
    from planners.straight import StraightPlanner
    from sp.query import RemovalResult, Status

    class Through(StraightPlanner):
        def plan(self, query):
            r = super().plan(query)
            if r.found and query.part == "lbolt_1":
                path = r.path.copy()
                path[-1][:3] = -path[-1][:3]
                return RemovalResult(Status.FOUND, self.name, path=path, direction=-r.direction, complete=True)
            return r

    asm = sp.load(SCENES / "blocks_model.sp")
    with pytest.raises(PlanningError, match="lbolt_1 passes through"):
        plan(asm, planner_objects=[Through()], check=True)
    p = plan(asm, planner_objects=[Through()])
    assert not check(asm, p).ok
