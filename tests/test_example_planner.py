"""The example planner (docs/example_planner.py), loaded from its file: it plans a part out of a
pocket under an overhang (lift, then slide), the plan passes the check, and a closed pocket is a
correct BLOCKED answer."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from conftest import REPO, removal_query  # noqa: E402

from sp.check import check  # noqa: E402
from sp.formats import load  # noqa: E402
from sp.query import RemovalPlanner, Status  # noqa: E402
from sp.search import plan  # noqa: E402
from sp.world import World  # noqa: E402


def _example():
    path = REPO / "docs" / "example_planner.py"
    spec = importlib.util.spec_from_file_location("example_planner", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod        # dataclasses look their module up while the class is made
    try:
        spec.loader.exec_module(mod)
    finally:
        del sys.modules[spec.name]
    return mod


def _box(name, lo, hi, lines):
    """A box as an extruded rectangle (the .sp format's lexsolid), its lines numbered from ``lines``."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    c = f"curve_{name}"
    ls = [f"line_{lines + k}" for k in range(4)]
    pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    out = [f"{name}(lexsolid({c}, 0.0, 0.0, {z1 - z0}))."]
    out.append(f"{c}(polygon([{', '.join(ls)}])).")
    for k in range(4):
        (a, b), (p, q) = pts[k], pts[(k + 1) % 4]
        out.append(f"{ls[k]}(start({a}, {b}, {z0}), end({p}, {q}, {z0})).")
    return out


def _scene(closed: bool) -> str:
    """A block with a pocket (x, y 4..6, z 1..4.5) and a tunnel off it along +y (z 2..4.5); the peg
    sits on the pocket's floor (z 1..2.75). Up is blocked by the roof, sideways by the walls: it
    rises and slides out of the tunnel. ``closed``: the tunnel ends inside the block."""
    far = 9.0 if closed else 10.5
    text = ["partlist([peg_1, base_1]).", "units(cm).",
            "base_1(difference(solid_1, hole_1)).", "hole_1(union(pocket_1, tunnel_1)).", ]
    text += _box("peg_1", (4.125, 4.125, 1.0), (5.875, 5.875, 2.75), 1)
    text += _box("solid_1", (0.0, 0.0, 0.0), (10.0, 10.0, 6.0), 5)
    text += _box("pocket_1", (4.0, 4.0, 1.0), (6.0, 6.0, 4.5), 9)
    text += _box("tunnel_1", (4.0, 4.0, 2.0), (6.0, far, 4.5), 13)
    return "\n".join(text) + "\n"


@pytest.fixture(scope="module")
def example():
    return _example()


def test_the_example_is_a_planner(example):
    p = example.LiftThenSlide()
    assert isinstance(p, RemovalPlanner)
    assert p.name == "lift-slide"


def _load(tmp_path, closed: bool):
    f = tmp_path / ("closed.sp" if closed else "open.sp")
    f.write_text(_scene(closed))
    return load(f)


def test_lift_then_slide_plans_the_peg_out(example, tmp_path):
    asm = _load(tmp_path, closed=False)
    world = World(asm)
    r = example.LiftThenSlide().plan(removal_query(world, "peg_1"))
    assert r.status is Status.FOUND, r.tried
    assert len(r.path) == 3 and np.allclose(r.path[0], [0, 0, 0, 1, 0, 0, 0])
    assert 1.0 <= r.path[1][2] <= 1.75 + 1e-9                          # up, into the tunnel
    assert np.allclose(r.direction, [0, 1, 0])                          # out along it
    assert world.outside_boundary("peg_1", r.path[-1])
    # the search with the example in its chain: a plan that its self-check accepts
    p = plan(asm, planner_objects=[example.LiftThenSlide()], check=True)
    assert p.complete
    assert [s.planner for s in p.steps][:1] == ["lift-slide"]
    assert check(asm, p).ok                                             # the independent check


def test_a_closed_pocket_is_blocked_by_the_base(example, tmp_path):
    world = World(_load(tmp_path, closed=True))
    r = example.LiftThenSlide().plan(removal_query(world, "peg_1"))
    assert r.status is Status.BLOCKED
    assert r.blockers == frozenset({"base_1"})


def test_the_kit_budget_and_path_check(tmp_path):
    """The kit's pieces that the example leans on: the budget's deadline and its stages, and the
    path check's first failing motion with its blockers."""
    import math
    import time

    from planners.kit import Budget, check_path, fine_resolution

    world = World(_load(tmp_path, closed=True))
    q = removal_query(world, "peg_1", time_limit=30.0)
    b = Budget.of(q, max_seconds=2.0)
    assert 1.5 < b.left() <= 2.0 and not b.expired()
    assert b.sub(0.5).deadline <= b.deadline and b.sub(60.0).deadline == b.deadline
    assert Budget.of(q, query_limit=False).deadline == math.inf      # no plan deadline: none
    assert Budget(time.monotonic() - 1.0).expired()
    up = np.array([[0, 0, 0, 1, 0, 0, 0], [0, 0, 5.0, 1, 0, 0, 0]], dtype=float)   # into the roof
    c0 = world.counters.checks
    pc = check_path(world, "peg_1", up)
    assert not pc.valid and pc.first_bad == 0 and pc.blockers == frozenset({"base_1"})
    assert 0 < pc.last_valid < 1 and pc.checks == world.counters.checks - c0
    assert fine_resolution(world) == world.resolution / 4
