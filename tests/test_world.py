"""The collision world: contact semantics first (DESIGN.md, "Contact and tolerance"), then
blockers, counters, the motion check's order and the swept check.

Touching is not interference; overlap deeper than the tolerance is. Each contact of an assembly
(two blocks sharing a face, a shank in a hole of the same radius, a head resting on a plate) is
tested sliding along the contact (valid) and pushed into it by twice the tolerance (invalid).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sp import geometry as g
from sp import model as m
from sp.generators import bolt, box, cylinder
from sp.world import World, default_tolerance

import fcl  # noqa: F401 (a dependency: missing, it fails)

Y = np.array([0.0, 1.0, 0.0])


def _asm(**parts) -> m.Assembly:
    return m.Assembly(tuple(m.Part(n, solid=s) for n, s in parts.items()))


def two_blocks() -> m.Assembly:
    """``a`` = [0,1]^3 and ``b`` = [1,2] x [0,1] x [0,1]: they share the face x = 1."""
    return _asm(a=box((0, 0, 0), (1, 1, 1)), b=box((1, 0, 0), (2, 1, 1)))


def pin_in_plate() -> m.Assembly:
    """A plate (y 0..0.5) with a hole of radius 0.25 along y at x = z = 0, and a pin of the same
    radius through it (y -1..1.5)."""
    plate = m.Difference(box((-1, 0, -1), (1, 0.5, 1), 1), cylinder((0, -0.125, 0), (0, 0.75, 0), 0.25))
    return _asm(plate=plate, pin=cylinder((0, -1, 0), (0, 2.5, 0), 0.25))


def bolt_on_plate() -> m.Assembly:
    """A bolt whose head (radius 0.375, height 0.25) rests on the plate's top face y = 0.5 and whose
    shank (radius 0.25) fills the plate's hole down to its bottom face."""
    plate = m.Difference(box((-1, 0, -1), (1, 0.5, 1), 1), cylinder((0, -0.125, 0), (0, 0.75, 0), 0.25))
    return _asm(plate=plate, bolt=bolt((0, 0.5, 0), Y, 0.5, 0.25, 0.375, 0.25))


def disc_on_plate() -> m.Assembly:
    """A disc (radius 0.5, height 0.25) lying on a plate's top face y = 0.5."""
    return _asm(plate=box((-2, 0, -2), (2, 0.5, 2), 1), disc=cylinder((0, 0.5, 0), (0, 0.25, 0), 0.5))


def rot_y(deg: float) -> np.ndarray:
    return g.pose((0, 0, 0), g.quat_from_axis_angle((0, 1, 0), math.radians(deg)))


def shift(*t) -> np.ndarray:
    return g.pose(np.asarray(t, dtype=float))


def unit(*v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


# (scene, moving part, the other part, motions along the contact, directions into the contact)
CONTACTS = [
    (two_blocks, "b", "a", [shift(0, 0.6, 0), shift(0, 0, -0.7), shift(0, 0.4, 0.4)],
     [unit(-1, 0, 0), unit(-1, 1, 0)]),
    (pin_in_plate, "pin", "plate", [shift(0, 0.8, 0), shift(0, -0.9, 0), rot_y(40)],
     [unit(1, 0, 0), unit(0, 0, -1), unit(1, 0, 1)]),
    (bolt_on_plate, "bolt", "plate", [rot_y(30), rot_y(-75), shift(0, 0.3, 0)],
     [unit(0, -1, 0), unit(1, 0, 0), unit(-1, 0, -1)]),
    (disc_on_plate, "disc", "plate", [shift(0.7, 0, 0), shift(0, 0, -1.2), rot_y(30)],
     [unit(0, -1, 0)]),
]
IDS = ["two-blocks", "shank-in-hole", "head-on-plate", "disc-on-plate"]


@pytest.fixture(params=[True, False], ids=["broadphase", "no-broadphase"])
def broadphase(request):
    return request.param


@pytest.mark.parametrize("scene,mover,other,slides,pushes", CONTACTS, ids=IDS)
def test_touching_is_not_interference(scene, mover, other, slides, pushes, broadphase):
    w = World(scene(), broadphase=broadphase)
    assert w.overlapping_pairs() == []
    assert w.is_valid(mover, g.IDENTITY)
    assert w.collisions(mover, g.IDENTITY) == frozenset()


@pytest.mark.parametrize("scene,mover,other,slides,pushes", CONTACTS, ids=IDS)
def test_sliding_along_the_contact_is_valid(scene, mover, other, slides, pushes, broadphase):
    w = World(scene(), broadphase=broadphase)
    for end in slides:
        mc = w.check_motion(mover, g.IDENTITY, end)
        assert mc.valid, (end, mc)
        assert mc.blockers == frozenset()
        assert mc.last_valid == 1.0
        assert w.is_valid(mover, end)


@pytest.mark.parametrize("scene,mover,other,slides,pushes", CONTACTS, ids=IDS)
def test_pushed_into_the_contact_by_twice_the_tolerance_is_invalid(scene, mover, other, slides, pushes,
                                                                   broadphase):
    w = World(scene(), broadphase=broadphase)
    for d in pushes:
        deep = shift(*(2 * w.tolerance * d))
        assert not w.is_valid(mover, deep), d
        assert w.collisions(mover, deep) == frozenset({other})
        mc = w.check_motion(mover, g.IDENTITY, deep)
        assert not mc.valid and mc.blockers == frozenset({other})
        # less than the tolerance deep is still contact, not interference
        shallow = shift(*(0.4 * w.tolerance * d))
        assert w.is_valid(mover, shallow), d


def test_default_tolerance_is_1e4_of_the_diagonal():
    asm = pin_in_plate()
    w = World(asm)
    lo = np.min([g.part_envelope(p).lo for p in asm.parts], axis=0)
    hi = np.max([g.part_envelope(p).hi for p in asm.parts], axis=0)
    diag = float(np.linalg.norm(hi - lo))
    assert w.tolerance == pytest.approx(1e-4 * diag, rel=1e-12)
    assert default_tolerance(g.Box(lo, hi)) == pytest.approx(1e-4 * diag, rel=1e-12)


def test_tolerance_sets_what_counts_as_interference():
    w = World(two_blocks(), tolerance=0.01)
    assert w.tolerance == 0.01
    assert w.is_valid("b", shift(-0.005, 0, 0))
    assert not w.is_valid("b", shift(-0.02, 0, 0))
    with pytest.raises(ValueError):
        World(two_blocks(), tolerance=0.0)
    with pytest.raises(ValueError):
        World(two_blocks(), tolerance=-1.0)


def row_of_walls() -> m.Assembly:
    """A unit cube ``mover`` at x 0..1 and three walls across its way along +x (x 3, 5 and 7), plus
    a part ``aside`` that is not in its way."""
    return _asm(
        mover=box((0, 0, 0), (1, 1, 1)),
        w1=box((3, -1, -1), (3.2, 2, 2)),
        w2=box((5, 0.5, 0.5), (5.2, 2, 2)),
        w3=box((7, -1, -1), (7.05, 0.2, 0.2)),
        aside=box((3, 3, 3), (9, 4, 4)),
    )


def test_blockers_are_reported(broadphase):
    w = World(row_of_walls(), broadphase=broadphase)
    assert w.collisions("mover", shift(2.5, 0, 0)) == frozenset({"w1"})
    assert w.collisions("mover", shift(4.5, 0, 0)) == frozenset({"w2"})
    sw = w.sweep("mover", (1, 0, 0), 10.0)
    assert sw.blockers == frozenset({"w1", "w2", "w3"})
    assert sw.first_hit["w1"] < sw.first_hit["w2"] < sw.first_hit["w3"]
    assert 2.0 - 2 * w.resolution <= sw.first_hit["w1"] <= 2.0 + 2 * w.resolution
    assert sw.free_distance <= 2.0
    mc = w.check_motion("mover", g.IDENTITY, shift(10, 0, 0), collect=True)
    assert not mc.valid and mc.blockers == frozenset({"w1", "w2", "w3"})
    mc = w.check_motion("mover", g.IDENTITY, shift(10, 0, 0))
    assert not mc.valid and mc.blockers and mc.blockers <= {"w1", "w2", "w3"}
    # a part that has left blocks nothing
    w.remove("w2")
    assert w.sweep("mover", (1, 0, 0), 10.0).blockers == frozenset({"w1", "w3"})
    assert w.present == frozenset({"mover", "w1", "w3", "aside"})
    w.add("w2")
    w.set_present({"mover", "aside"})
    sw = w.sweep("mover", (1, 0, 0), 10.0)
    assert sw.blockers == frozenset() and sw.free_distance == 10.0


def test_counters():
    w = World(row_of_walls())
    w.reset_counters()
    assert w.is_valid("mover", g.IDENTITY)
    assert (w.counters.checks, w.counters.valid, w.counters.invalid) == (1, 1, 0)
    assert not w.is_valid("mover", shift(2.5, 0, 0))
    assert (w.counters.checks, w.counters.valid, w.counters.invalid) == (2, 1, 1)
    mc = w.check_motion("mover", g.IDENTITY, shift(1.5, 0, 0))
    assert mc.valid
    assert w.counters.motions == 1
    assert w.counters.checks == 2 + mc.checks
    assert w.counters.valid == 1 + mc.checks
    assert w.counters.pairs >= 1
    before = w.counters.checks
    sw = w.sweep("mover", (1, 0, 0), 10.0)
    assert w.counters.motions == 2
    assert w.counters.checks == before + sw.checks


def test_moving_box_is_the_box_of_the_turned_corners():
    """The broadphase's box of a moved part (computed from the box's centre and half sizes, not by
    turning its corners) is the box of its turned corners, grown by no more than a rounding margin,
    and holds every vertex of the moved mesh: a box too small would hide a collision. Also for
    quaternions not of length 1 (they are normalised, as everywhere)."""
    w = World(row_of_walls())
    i = w.index["mover"]
    rng = np.random.default_rng(7)
    lo0, hi0 = w._lo[i], w._hi[i]
    corners = np.array([[x, y, z] for x in (lo0[0], hi0[0]) for y in (lo0[1], hi0[1]) for z in (lo0[2], hi0[2])])
    for _ in range(200):
        q = rng.normal(size=4) * rng.uniform(0.2, 3.0)
        pose = np.r_[rng.normal(size=3) * 5.0, q]
        lo, hi = w._moving_box(i, pose)
        c = g.transform_points(pose, corners)
        v = g.transform_points(pose, w._vert[i])
        assert np.all(v.min(axis=0) >= lo) and np.all(v.max(axis=0) <= hi)
        assert np.allclose(lo, c.min(axis=0), atol=1e-9) and np.allclose(hi, c.max(axis=0), atol=1e-9)
    with pytest.raises(ValueError):
        w._moving_box(i, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    # and what it is for: a part turned into a wall is seen (the box is not left where it was)
    assert w.collisions("mover", np.r_[2.5, 0.0, 0.0, g.quat_from_axis_angle((0, 0, 1), 0.7)]) == frozenset({"w1"})


def test_the_broadphase_of_a_few_parts_is_the_boxes_test():
    """With 16 parts or fewer the broadphase compares plain floats: the same parts, in the same
    order, as the boxes' array test, for random boxes (touching ones included) and present sets."""
    w = World(row_of_walls())
    assert len(w.names) <= 16
    rng = np.random.default_rng(11)
    for k in range(300):
        w.present_mask[:] = rng.random(len(w.names)) < 0.7
        skip = int(rng.integers(len(w.names)))
        j = int(rng.integers(len(w.names)))
        lo = w._lo[j] + rng.normal(size=3) * 2.0
        hi = lo + np.abs(rng.normal(size=3)) * 2.0
        if k % 3 == 0:  # a box that touches part j's from outside
            lo = w._hi[j].copy()
            hi = lo + 1.0
        want = np.nonzero(w.present_mask & (w._lo <= hi).all(axis=1) & (w._hi >= lo).all(axis=1))[0]
        got = w._candidates(lo, hi, skip)
        assert got.dtype == np.intp and got.tolist() == [x for x in want.tolist() if x != skip]


def test_check_motion_tests_the_end_pose_first():
    """An obstacle only at the end pose: one check, the end, and nothing else."""
    asm = _asm(mover=box((0, 0, 0), (1, 1, 1)), wall=box((10.4, 0, 0), (10.6, 1, 1)))
    w = World(asm)
    mc = w.check_motion("mover", g.IDENTITY, shift(10, 0, 0))
    assert not mc.valid and mc.checks == 1 and mc.blockers == frozenset({"wall"})
    assert mc.last_valid == 0.0


def test_check_motion_bisects_after_the_end_pose():
    """A thin wall half way: the end pose is free, the second check (the midpoint) hits it; a scan
    from the start would need about half the samples."""
    asm = _asm(mover=box((0, 0, 0), (1, 1, 1)), wall=box((5.45, 0, 0), (5.55, 1, 1)))
    w = World(asm)
    n = math.ceil(10.0 / w.resolution)
    assert n > 20
    mc = w.check_motion("mover", g.IDENTITY, shift(10, 0, 0))
    assert not mc.valid and mc.checks == 2 and mc.blockers == frozenset({"wall"})
    assert mc.last_valid < 0.5
    # a free motion is sampled at the resolution: the end and every interior sample once (here
    # through a frame whose opening the cube passes)
    frame = m.Difference(box((5.45, -1, -1), (5.55, 2, 2)), box((5.4, -0.5, -0.5), (5.6, 1.5, 1.5)))
    w = World(_asm(mover=box((0, 0, 0), (1, 1, 1)), frame=frame))
    mc = w.check_motion("mover", g.IDENTITY, shift(10, 0, 0))
    assert mc.valid and mc.checks == math.ceil(10.0 / w.resolution)


def test_resolution_comes_from_the_part_size():
    """The default resolution is at most a quarter of the smallest part's extent, so a part
    cannot jump over anything thicker than the tolerance (a foil of 0.01 here: the resolution is
    0.1)."""
    asm = _asm(big=box((0, 0, 0), (8, 8, 8)), small=box((9, 0, 0), (9.4, 0.4, 0.4)),
               foil=box((11, -1, -1), (11.01, 2, 2)))
    w = World(asm)
    assert w.resolution <= 0.25 * 0.4 + 1e-12
    assert w.resolution <= w.bounds.diagonal / 50 + 1e-12
    mc = w.check_motion("small", g.IDENTITY, shift(5, 0, 0))
    assert not mc.valid and mc.blockers == frozenset({"foil"})
    assert w.sweep("small", (1, 0, 0), 5.0).blockers == frozenset({"foil"})
    assert World(asm, resolution=0.01).resolution == 0.01


def test_rotation_is_checked_along_the_arc():
    """A long bar turned by 90 degrees about its end sweeps a quarter disc: a post inside the arc
    (clear of both end poses) blocks it."""
    asm = _asm(bar=box((0, 0, -0.1), (4, 0.2, 0.1)), post=box((2, -0.5, 2), (2.3, 0.7, 2.3)))
    w = World(asm)
    end = g.pose((0, 0, 0), g.quat_from_axis_angle((0, 1, 0), -math.pi / 2))  # +x to +z
    assert w.is_valid("bar", end)
    mc = w.check_motion("bar", g.IDENTITY, end)
    assert not mc.valid and mc.blockers == frozenset({"post"})


def test_sweep_and_check_motion_agree_on_straight_moves(broadphase):
    w = World(row_of_walls(), broadphase=broadphase)
    for d in [unit(1, 0, 0), unit(0, 1, 0), unit(0, 0, -1), unit(1, 1, 0), unit(-1, 0, 0)]:
        dist = w.exit_distance("mover", d)
        sw = w.sweep("mover", d, dist)
        mc = w.check_motion("mover", g.IDENTITY, shift(*(d * dist)), collect=True)
        assert sw.blockers == mc.blockers, d


def test_exit_distance_leaves_the_boundary():
    w = World(row_of_walls())
    assert w.boundary.lo[0] < w.bounds.lo[0] and w.boundary.hi[0] > w.bounds.hi[0]
    for d in [unit(1, 0, 0), unit(0, -1, 0), unit(1, 1, 1), unit(0, 0, -1)]:
        dist = w.exit_distance("mover", d)
        assert w.outside_boundary("mover", shift(*(d * dist)))
        assert not w.outside_boundary("mover", shift(*(d * 0.9 * dist)))
    assert not w.outside_boundary("mover", g.IDENTITY)


def overlapping_blocks() -> m.Assembly:
    """Two blocks that overlap by 0.01 as assembled (a press fit, or a modelling error)."""
    return _asm(a=box((0, 0, 0), (1, 1, 1)), b=box((0.99, 0, 0), (2, 1, 1)))


def test_initial_overlap_is_reported_and_given_an_allowance():
    asm = overlapping_blocks()
    strict = World(asm, allow_initial_overlap=False)
    assert strict.overlapping_pairs() == [("a", "b")]
    assert not strict.is_valid("b", g.IDENTITY)
    w = World(asm)
    assert set(w.allowances) == {("a", "b")}
    assert w.is_valid("b", g.IDENTITY)
    assert w.check_motion("b", g.IDENTITY, shift(3, 0, 0)).valid  # keeps (then ends) the overlap
    assert not w.is_valid("b", shift(-0.05, 0, 0))  # deepens it


def test_generated_bolted_assembly_has_no_overlap_and_bolts_only_leave_along_their_axis():
    from sp.generators import bolted_assembly
    asm = bolted_assembly(3, oblique=False)
    w = World(asm)
    assert w.overlapping_pairs() == []
    for p in asm.parts:
        if not p.has_attribute("fastener"):
            continue
        axis = g.principal_axes(p)[0]
        outs = [s * axis for s in (1, -1) if not w.sweep(p.name, s * axis, w.exit_distance(p.name, s * axis)).blockers]
        assert len(outs) == 1, p.name  # out along the axis, head first; not into the base
        side = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        assert not w.is_valid(p.name, shift(*(2 * w.tolerance * side)))
