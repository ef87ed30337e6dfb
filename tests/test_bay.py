"""Issue 19, item 0: the fastening rule is exact (a bolt holds the parts its shank passes into, not
a cover whose pocket holds its head), a cover over bolt heads with bolts of its own is planned
completely by straight moves, and deadlocks between a fastening rule and the geometry are found
as cycles (:func:`sp.heuristics.fastening_cycles`)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import sp
from sp import generators as G
from sp import geometry as g
from sp import heuristics as h
from sp import model as m
from sp.mesh import part_manifold
from sp.search import plan
from sp.world import World

from conftest import SCENES

R_S, R_H, H_H = 0.25, 0.375, 0.25
UP = (0.0, 0.0, 1.0)
AXES = [s * e for e in np.eye(3) for s in (1.0, -1.0)]


@lru_cache(maxsize=None)
def bay():
    return G.bay()


@lru_cache(maxsize=None)
def bay_plan():
    return plan(bay(), planners=("straight",), reproducible=True)


def _fastener(name, top, length):
    return m.Part(name, solid=G.bolt(top, UP, length, R_S, R_H, H_H), attributes=(G.FASTENER,))


def covered_box(pocket: bool = True) -> m.Assembly:
    """The smallest cover over bolt heads: a plate; a box on it held by two bolts (``box_bolt1``,
    ``box_bolt2``, at x 2) that thread into the plate; a lid on the box with pockets over their
    heads (or, with ``pocket=False``, a lid that rests on the heads: a bolt under a plain slab),
    held by two bolts of its own (``lid_bolt1``, ``lid_bolt2``, at x 4) that thread into the box."""
    ys = (1.25, 2.75)
    hole = lambda x, y, z0, z1: G.cylinder((x, y, z0), (0.0, 0.0, z1 - z0), R_S)
    plate = m.Part("plate", solid=G._minus(G.box((0, 0, 0), (6, 4, 1)), [hole(2, y, 1.125, 0.5) for y in ys]))
    box = m.Part("box", solid=G._minus(G.box((1, 0.5, 1), (5, 3.5, 3)),
                                       [hole(2, y, 0.875, 3.125) for y in ys] +
                                       [hole(4, y, 3.125, 2.0) for y in ys]))
    if pocket:
        lid_solid = G._minus(G.box((1, 0.5, 3), (5, 3.5, 3.5)),
                             [G.cylinder((2, y, 2.875), (0, 0, 0.4375), 0.4375) for y in ys] +
                             [hole(4, y, 2.875, 3.625) for y in ys])
    else:  # a slab on the heads
        lid_solid = G._minus(G.box((1, 0.5, 3.25), (5, 3.5, 3.75)), [hole(4, y, 3.125, 3.875) for y in ys])
    lid = m.Part("lid", solid=lid_solid)
    z_lid = 3.5 if pocket else 3.75
    bolts = [_fastener(f"box_bolt{i}", (2, y, 3), 2.5) for i, y in enumerate(ys, 1)]
    bolts += [_fastener(f"lid_bolt{i}", (4, y, z_lid), z_lid - 2.0) for i, y in enumerate(ys, 1)]
    return m.Assembly(tuple([plate, box, lid] + bolts))


def removal_order(p) -> list[str]:
    return [n for s in p.steps if s.action == "remove" for n in s.parts]


def old_rule(asm: m.Assembly, rel: float = 1e-3) -> dict[str, tuple[str, ...]]:
    """The rule before issue 19: the whole fastener (head included) against each part with its
    holes filled. Here only to show the deadlock it made."""
    out = {}
    for f in (p for p in asm.parts if p.has_attribute("fastener")):
        fm = part_manifold(f)
        out[f.name] = tuple(p.name for p in asm.parts if p.name != f.name and float(
            (fm ^ part_manifold(m.Part(p.name, solid=h.filled(p.solid)))).volume()) > rel * float(fm.volume()))
    return out


def turned(held: dict) -> dict[str, list[str]]:
    """``{fastener: parts}`` as ``{part: fasteners}``."""
    out: dict[str, list[str]] = {}
    for f, parts in held.items():
        for p in parts:
            out.setdefault(p, []).append(f)
    return out


def sweep_blockers(asm: m.Assembly) -> dict[str, list[frozenset]]:
    """Each part's blockers for straight moves along the six world axes, everything present."""
    w = World(asm)
    return {n: [frozenset(w.sweep(n, d, w.exit_distance(n, d)).blockers) for d in AXES] for n in asm.names}


# ------------------------------------------------------------------------------ the rule


def test_bay_layout():
    a = bay()
    assert len(a.parts) == 16
    assert World(a).overlapping_pairs() == []
    fasteners = {p.name for p in a.parts if p.has_attribute("fastener")}
    assert fasteners == {f"{b}_bolt{i}" for b in ("box_a", "box_b", "box_c", "lid", "bracket") for i in (1, 2)}


def test_bay_fastened_holds_what_the_geometry_says():
    """Each box bolt holds its box and the plate, not the lid over its head; the lid's bolts hold
    the lid and box_c; the bracket's bolts (heads in counterbores) hold the bracket and the plate."""
    held = h.fastened(bay())
    want = {f"{b}_bolt{i}": ("plate", b) for b in ("box_a", "box_b", "box_c") for i in (1, 2)}
    want |= {f"lid_bolt{i}": ("box_c", "lid") for i in (1, 2)}
    want |= {f"bracket_bolt{i}": ("plate", "bracket") for i in (1, 2)}
    assert held == want
    assert G.holds(bay()) == held  # one implementation


def test_bay_fastenings_name_the_threaded_part_and_the_cover():
    fa = h.fastenings(bay())
    for b in ("box_a", "box_b", "box_c", "bracket"):
        for i in (1, 2):
            f = fa[f"{b}_bolt{i}"]
            assert f.threaded == "plate", f  # the blind hole it ends in
            assert np.allclose(f.tip, (0, 0, -1)), f
    for i in (1, 2):
        assert fa[f"box_c_bolt{i}"].covers == ("lid",)  # its head is in the lid's pocket: not held
        assert fa[f"lid_bolt{i}"].threaded == "box_c"
        assert fa[f"lid_bolt{i}"].covers == ()
        assert fa[f"bracket_bolt{i}"].covers == ()  # the counterbore is the bracket's, and it is held
    # the head ends where the shank begins: the box bolts' heads rest on the boxes' tops
    assert fa["box_a_bolt1"].head_plane == pytest.approx(-4.0)
    assert fa["box_b_bolt1"].head_plane == pytest.approx(-3.0)
    assert fa["bracket_bolt1"].head_plane == pytest.approx(-1.75)  # the counterbore's floor


def test_the_old_rule_held_the_cover_and_deadlocked():
    """The rule before: the lid with its pockets filled contains the box_c bolts' heads, so it was
    held by them; the sweeps show that the bolts cannot leave while the lid is over them."""
    old = old_rule(bay())
    assert "lid" in old["box_c_bolt1"] and "lid" in old["box_c_bolt2"]
    assert "lid" not in h.fastened(bay())["box_c_bolt1"]
    blockers = sweep_blockers(bay())
    cycles = h.fastening_cycles(turned(old), blockers)
    assert [h.describe_cycle(c) for c in cycles] == [
        "lid held by box_c_bolt1; box_c_bolt1 blocked by lid",
        "lid held by box_c_bolt2; box_c_bolt2 blocked by lid"]
    assert h.fastening_cycles(turned(h.fastened(bay())), blockers) == []


def test_headless_fastener_holds_everything_it_passes_into():
    """A pin (no wider end) is all shank: it holds both parts it joins."""
    a = m.Part("a", solid=m.Difference(G.box((0, 0, 0), (2, 2, 1)), G.cylinder((1, 1, -0.125), (0, 0, 1.25), R_S)))
    b = m.Part("b", solid=m.Difference(G.box((0, 0, 1), (2, 2, 2)), G.cylinder((1, 1, 0.875), (0, 0, 1.25), R_S)))
    pin = m.Part("pin", solid=G.cylinder((1, 1, 0.5), (0, 0, 1.0), R_S), attributes=(G.FASTENER,))
    fa = h.fastenings(m.Assembly((a, b, pin)))["pin"]
    assert fa.held == ("a", "b") and fa.threaded is None and fa.tip is None


def test_hex_head_bolt_under_a_cover():
    """A hexagonal head (a polygon lexsolid) through a plate into a base, under a cover with a
    pocket: the shank holds the plate and the base; the cover over the head is not held."""
    import math
    pts = [np.array([0.6 * math.cos(k * math.pi / 3), 0.6 * math.sin(k * math.pi / 3), 2.0]) for k in range(6)]
    hexagon = m.Polygon(tuple(m.Line(pts[i], pts[(i + 1) % 6]) for i in range(6)))
    bolt = m.Part("hexbolt", solid=m.Union(m.LexSolid(hexagon, np.array([0.0, 0.0, 0.3])),
                                           G.cylinder((0, 0, 2.0), (0, 0, -1.5), R_S)), attributes=(G.FASTENER,))
    plate = m.Part("plate", solid=m.Difference(G.box((-2, -2, 1), (2, 2, 2)), G.cylinder((0, 0, 0.875), (0, 0, 1.25), R_S)))
    base = m.Part("base", solid=m.Difference(G.box((-2, -2, 0), (2, 2, 1)), G.cylinder((0, 0, 1.125), (0, 0, -0.75), R_S)))
    cover = m.Part("cover", solid=m.Difference(G.box((-2, -2, 2), (2, 2, 3)), G.cylinder((0, 0, 1.875), (0, 0, 0.5), 0.7)))
    fa = h.fastenings(m.Assembly((base, plate, cover, bolt)))["hexbolt"]
    assert fa.held == ("base", "plate") and fa.threaded == "base" and fa.covers == ("cover",)
    assert np.allclose(fa.tip, (0, 0, -1)) and fa.head_plane == pytest.approx(-2.0)


def test_seed_scene_is_unchanged():
    """The blocks model's bolts pass through a block into base_1: they hold both, as before, and
    thread into base_1."""
    blocks = sp.load(SCENES / "blocks_model.sp")
    fa = h.fastenings(blocks)
    assert {f: x.held for f, x in fa.items()} == {
        "sbolt_1": ("base_1", "topblock_1"), "sbolt_2": ("base_1", "topblock_1"),
        "sbolt_3": ("base_1", "sblock_1"), "sbolt_4": ("base_1", "sblock_1"),
        "sbolt_5": ("base_1", "inblock_1"),
        "lbolt_1": ("base_1", "overhang_1"), "lbolt_2": ("base_1", "overhang_1")}
    assert {x.threaded for x in fa.values()} == {"base_1"}


def test_oblique_bolts_find_their_shank():
    """The rule does not depend on the world axes: a bolted assembly turned obliquely."""
    asm = G.bolted_assembly(5, oblique=True)
    fa = h.fastenings(asm)
    assert fa and all(x.threaded == "base" and x.tip is not None for x in fa.values())
    for f, x in fa.items():
        face = f.split("_")[1]
        assert set(x.held) == {n for n in asm.names if n.startswith(f"plate_{face}_")} | {"base"}


# --------------------------------------------------------------------------- the cover case


def test_minimal_cover_over_bolt_heads():
    a = covered_box()
    assert World(a).overlapping_pairs() == []
    assert h.fastened(a) == {"box_bolt1": ("plate", "box"), "box_bolt2": ("plate", "box"),
                             "lid_bolt1": ("box", "lid"), "lid_bolt2": ("box", "lid")}
    p = plan(a, planners=("straight",), reproducible=True)
    assert p.complete and p.unresolved == ()
    order = removal_order(p)
    assert sorted(order) == sorted(a.names)
    for b in ("lid_bolt1", "lid_bolt2"):
        assert order.index(b) < order.index("lid")
    for b in ("box_bolt1", "box_bolt2"):
        assert order.index("lid") < order.index(b) < order.index("box")
    lid_step = next(s for s in p.steps if s.parts == ("lid",))
    d = lid_step.path[-1][:3] - lid_step.path[0][:3]
    assert np.allclose(d / np.linalg.norm(d), UP)  # straight up
    rep = sp.check(a, p)
    assert rep.ok, rep.problems


def test_a_slab_resting_on_bolt_heads_is_not_held_by_them():
    """Without pockets the lid lies on the heads (touching): still not held by those bolts."""
    a = covered_box(pocket=False)
    held = h.fastened(a)
    assert held["box_bolt1"] == ("plate", "box") and held["lid_bolt1"] == ("box", "lid")
    assert h.fastenings(a)["box_bolt1"].covers == ()  # touching shares no volume


# ------------------------------------------------------------------------------- the bay plan


def test_bay_plans_completely_by_straight_moves():
    p = bay_plan()
    assert p.complete and p.unresolved == ()
    order = removal_order(p)
    assert sorted(order) == sorted(bay().names)
    assert all(s.planner == "straight" and len(s.path) == 2 for s in p.steps)
    for f, held in h.fastened(bay()).items():
        for part in held:
            assert order.index(f) < order.index(part), (f, part, order)
    for b in ("box_c_bolt1", "box_c_bolt2"):
        assert order.index("lid") < order.index(b)  # the lid is over their heads
    assert order[-1] == "plate"
    rep = sp.check(bay(), p)
    assert rep.ok, rep.problems


def test_bay_scene_file_is_the_generator():
    a = sp.load(SCENES / "bay.sp")
    assert a == bay()
    assert h.fastened(a) == h.fastened(bay())


def test_a_blocked_case_reports_what_was_tried():
    """The bay next to a ring on a closed bar (inseparable by construction, well apart from the
    bay): the bay is taken apart, and the entries left list the sweeps that really ran."""
    T = np.eye(4)
    T[:3, 3] = (0.0, 20.0, 0.0)
    ring = G.ring_on_closed_bar()
    moved = [m.Part(p.name, solid=g.transformed(p.solid, T)) for p in ring.parts]
    a = m.Assembly(bay().parts + tuple(moved))
    p = plan(a, planners=("straight",), reproducible=True)
    assert not p.complete
    assert set(removal_order(p)) == set(bay().names)
    left = {n for u in p.unresolved for n in u.parts}
    assert left == {"bar", "ring"}
    for u in p.unresolved:
        assert u.tried, u
        assert all(t.startswith("straight ") for t in u.tried), u
        assert set(u.blocked_by) <= {"bar", "ring"}, u


# ---------------------------------------------------------------------------- the cycle finder


def test_fastening_cycles_on_sets():
    held_by = {"lid": ["bolt1"], "box": ["bolt1"]}
    blockers = {"bolt1": frozenset({"lid"}), "lid": frozenset(), "box": frozenset({"lid"})}
    assert h.fastening_cycles(held_by, blockers) == [(("lid", "held by", "bolt1"), ("bolt1", "blocked by", "lid"))]
    # no fastener: no fastening cycle, even where the geometry alone interlocks
    assert h.fastening_cycles({}, {"a": {"b"}, "b": {"a"}}) == []
    # the bolt is free: nothing deadlocks
    assert h.fastening_cycles(held_by, {"bolt1": frozenset()}) == []
    # a longer cycle: the bolt under a cover that a clip holds down
    cyc = h.fastening_cycles({"clip": ["bolt"]}, {"bolt": {"cover"}, "cover": {"clip"}})
    assert cyc == [(("clip", "held by", "bolt"), ("bolt", "blocked by", "cover"), ("cover", "blocked by", "clip"))]
    assert h.describe_cycle(cyc[0]) == "clip held by bolt; bolt blocked by cover; cover blocked by clip"


def test_fastening_cycles_with_one_blocker_set_per_direction():
    """With a set per direction, the bolt is blocked by the cover over it (its way out), not by
    the plate it threads into; so the plate, held but not on a cycle, is named in none."""
    held_by = {"lid": ["bolt"], "plate": ["bolt"]}
    per_dir = {"bolt": [frozenset({"lid"}), frozenset({"plate"}), frozenset({"lid", "plate"})],
               "lid": [frozenset()], "plate": [frozenset({"box"})], "box": [frozenset()]}
    assert h.fastening_cycles(held_by, per_dir) == [(("lid", "held by", "bolt"), ("bolt", "blocked by", "lid"))]
    union = {k: frozenset().union(*v) for k, v in per_dir.items()}
    assert h.fastening_cycles(held_by, union) == [
        (("lid", "held by", "bolt"), ("bolt", "blocked by", "lid")),
        (("plate", "held by", "bolt"), ("bolt", "blocked by", "plate"))]
    # once a direction of the bolt is clear of stuck parts, there is no deadlock
    per_dir["bolt"].append(frozenset({"box"}))
    assert h.fastening_cycles(held_by, per_dir) == []


def test_fastening_cycles_are_listed_once():
    held_by = {"a": ["f"], "f": ["a"]}
    out = h.fastening_cycles(held_by, {})
    assert out == [(("a", "held by", "f"), ("f", "held by", "a"))]
    with pytest.raises(TypeError):
        h.fastening_cycles({}, {"a": "b"})
