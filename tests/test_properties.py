"""Properties over generated scenes (hypothesis, derandomized so that every run tests the same
cases): every plan sp writes for a bolted assembly passes the independent check and takes every
bolt out before what it holds; a ring around a closed bar is never separated, and the plan says
so by name."""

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
from sp.search import plan  # noqa: E402

from conftest import REPO  # noqa: E402

FAST = settings(max_examples=4, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])

bolted = st.builds(lambda seed, oblique: G.bolted_assembly(seed, oblique=oblique),
                   st.integers(0, 2 ** 20), st.sampled_from([None, True, False]))


def _check_bolted(asm, reverse: bool = False) -> None:
    p = plan(asm, reproducible=True)
    rep = sp.check(asm, p)
    assert rep.ok, rep.problems
    assert p.complete, [u.to_json() for u in p.unresolved]  # solvable by construction
    order = [n for s in p.steps for n in s.parts]
    assert sorted(order) == sorted(asm.names)
    # every bolt leaves before the parts its shank passes *through* while its head is on them:
    # the geometry alone enforces that for the plates between head and base, not for the base
    # (see test_fasteners_leave_before_the_parts_they_hold)
    for bolt, held in G.holds(asm).items():
        for part in held:
            if part != "base" and order.index("base") > order.index(part):
                assert order.index(bolt) < order.index(part), (bolt, part)
    if reverse:  # the assembly (the disassembly reversed) passes too
        assert sp.check(asm, p.assembly()).ok


@FAST
@given(bolted)
@example(G.bolted_assembly(0))
@example(G.bolted_assembly(5, oblique=True))
def test_plans_of_bolted_assemblies_pass_check(asm):
    _check_bolted(asm)


def test_fasteners_leave_before_the_parts_they_hold():
    asm = G.bolted_assembly(0)
    order = [n for s in plan(asm, reproducible=True).steps for n in s.parts]
    late = [(b, p) for b, held in G.holds(asm).items() for p in held if order.index(b) > order.index(p)]
    assert late == []


@pytest.mark.slow
@SLOW
@given(bolted)
def test_plans_of_bolted_assemblies_pass_check_many(asm):
    _check_bolted(asm, reverse=True)


def _check_ring(asm, pairs: int, free: int) -> None:
    # straight moves only: the default chain would spend its whole budget on the captive pair
    p = plan(asm, reproducible=True, planners=("straight",))
    assert not p.complete
    assert sp.check(asm, p).ok
    captive = {n for n in asm.names if n.startswith(("bar", "ring"))}
    reported = {n for u in p.unresolved for n in u.parts}
    # plan-format.md: parts that leave together are a group step *or* an inseparable entry
    grouped = {n for s in p.steps if not isinstance(s.part, str) for n in s.part}
    assert reported == captive - grouped and not (reported & grouped)
    for u in p.unresolved:
        # nothing proves that the ring cannot come off (it rattles on the bar): not found
        assert u.reason == "not-found"
        assert set(u.parts) <= captive
        assert u.blocked_by and set(u.blocked_by) <= captive
        assert u.tried
    # the free blocks leave; at most pairs - 1 pairs leave as one body (a group step)
    moved = [s.part for s in p.steps]
    assert {m for m in moved if isinstance(m, str)} == {f"free_{i}" for i in range(1, free + 1)}
    groups = [m for m in moved if not isinstance(m, str)]
    assert len(groups) == pairs - 1
    for grp in groups:
        assert len(grp) == 2 and {n.split("_")[0] for n in grp} == {"bar", "ring"}


@FAST
@given(st.sampled_from([0.0, 0.25, 0.5]), st.integers(1, 2), st.integers(0, 3))
@example(0.25, 1, 0)
def test_a_ring_on_a_closed_bar_is_reported_not_separated(clearance, pairs, free):
    _check_ring(G.ring_on_closed_bar(clearance=clearance, pairs=pairs, free_blocks=free), pairs, free)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 6])
def test_plans_the_command_writes_pass_the_command_check(seed, tmp_path):
    """Through the command line: ``sp plan`` on a generated .sp file exits 0 and ``sp check``
    accepts what it wrote."""
    from sp.formats import kr
    scene = tmp_path / f"bolted_{seed}.sp"
    scene.write_text(kr.dumps(G.bolted_assembly(seed)))
    out = tmp_path / "plan.json"
    r = subprocess.run([sys.executable, "-m", "sp.cli", "-q", "plan", str(scene), "-o", str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["complete"]
    r = subprocess.run([sys.executable, "-m", "sp.cli", "check", str(scene), str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
