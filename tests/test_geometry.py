"""sp/geometry/: poses, plane frames, moving trees (``transformed``), envelopes (the seed's
rules) and principal axes (the seed's ordering)."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from sp import geometry as g
from sp import mesh
from sp import model as m
from sp.formats import kr

from conftest import DATA, SCENES, scenes

KINDS = DATA / "kinds"
SEED = 20240611


def _rng(k: int = 0) -> np.random.Generator:
    return np.random.default_rng(SEED + k)


def _random_pose(rng) -> np.ndarray:
    return g.pose(rng.normal(size=3) * 5, rng.normal(size=4))


def _same_pose(a, b, atol=1e-9):
    """Poses equal as rigid motions (q and -q are one rotation)."""
    np.testing.assert_allclose(g.pose_matrix(a), g.pose_matrix(b), atol=atol)


def _rot(axis, angle):
    return g.quat_matrix(g.quat_from_axis_angle(axis, angle))


# ------------------------------------------------------------------------------------------- poses


def test_pose_is_normalised_with_w_positive():
    p = g.pose((1, 2, 3), (-2.0, 0.0, 0.0, 2.0))
    np.testing.assert_allclose(p, [1, 2, 3, math.sqrt(0.5), 0, 0, -math.sqrt(0.5)])
    np.testing.assert_array_equal(g.IDENTITY, [0, 0, 0, 1, 0, 0, 0])
    with pytest.raises(ValueError):
        g.pose((0, 0, 0), (0, 0, 0, 0))


def test_quat_matrix_is_a_rotation():
    rng = _rng(1)
    for _ in range(50):
        R = g.quat_matrix(rng.normal(size=4))
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("axis,angle", [((1, 0, 0), math.pi), ((0, 1, 0), math.pi), ((0, 0, 1), math.pi),
                                        ((1, 1, 0), math.pi), ((1, -2, 3), 3.0), ((0, 0, 1), 0.0),
                                        ((1, 1, 1), 1e-9), ((0, 1, 0), -2.5)])
def test_matrix_quat_round_trip(axis, angle):
    """Every branch of matrix_quat (trace > 0 and each largest diagonal) gives the same rotation
    back, with w >= 0."""
    R = _rot(axis, angle)
    q = g.matrix_quat(R)
    assert q[0] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(g.quat_matrix(q), R, atol=1e-12)


def test_quat_from_axis_angle_is_right_handed():
    np.testing.assert_allclose(_rot((0, 0, 1), math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(_rot((1, 0, 0), math.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(_rot((0, 0, 2), 0.7) @ [0, 0, 5], [0, 0, 5], atol=1e-15)


def test_quat_from_euler_xyz_is_extrinsic_x_then_y_then_z():
    rng = _rng(2)
    for _ in range(20):
        rx, ry, rz = rng.uniform(-math.pi, math.pi, 3)
        want = _rot((0, 0, 1), rz) @ _rot((0, 1, 0), ry) @ _rot((1, 0, 0), rx)
        q = g.quat_from_euler_xyz(rx, ry, rz)
        assert q[0] >= 0
        np.testing.assert_allclose(g.quat_matrix(q), want, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 2, 3.0, math.pi])
def test_quat_angle(angle):
    assert g.quat_angle(g.quat_from_axis_angle((1, 2, 3), angle)) == pytest.approx(angle, abs=1e-7)
    assert g.quat_angle(-g.quat_from_axis_angle((1, 2, 3), angle)) == pytest.approx(angle, abs=1e-7)
    # beyond a half turn the angle is measured the short way
    assert g.quat_angle(g.quat_from_axis_angle((0, 0, 1), 2 * math.pi - 0.5)) == pytest.approx(0.5)


@pytest.mark.parametrize("a,b", [((1, 0, 0), (0, 1, 0)), ((1, 2, 3), (-3, 0.5, 2)), ((0, 0, 1), (0, 0, 3)),
                                 ((1, 0, 0), (-1, 0, 0)), ((0, 1, 0), (0, -2, 0)), ((0, 0, 1), (0, 0, -1)),
                                 ((1, 1, 1), (-1, -1, -1))])
def test_rotation_between_maps_a_to_b(a, b):
    q = g.rotation_between(a, b)
    np.testing.assert_allclose(g.quat_matrix(q) @ g.unit(a), g.unit(b), atol=1e-12)
    # the shortest rotation: its angle is the angle between the directions
    want = math.acos(np.clip(np.dot(g.unit(a), g.unit(b)), -1, 1))
    assert g.quat_angle(q) == pytest.approx(want, abs=1e-7)


def test_compose_is_the_matrix_product_and_associative():
    rng = _rng(3)
    for _ in range(50):
        a, b, c = _random_pose(rng), _random_pose(rng), _random_pose(rng)
        np.testing.assert_allclose(g.pose_matrix(g.compose(a, b)), g.pose_matrix(a) @ g.pose_matrix(b),
                                   atol=1e-9)
        _same_pose(g.compose(g.compose(a, b), c), g.compose(a, g.compose(b, c)))
        _same_pose(g.compose(g.IDENTITY, a), a)
        _same_pose(g.compose(a, g.IDENTITY), a)


def test_inverse():
    rng = _rng(4)
    for _ in range(50):
        a = _random_pose(rng)
        _same_pose(g.compose(a, g.inverse(a)), g.IDENTITY)
        _same_pose(g.compose(g.inverse(a), a), g.IDENTITY)
        _same_pose(g.inverse(g.inverse(a)), a)
        np.testing.assert_allclose(g.pose_matrix(g.inverse(a)), np.linalg.inv(g.pose_matrix(a)), atol=1e-9)


def test_matrix_pose_round_trip():
    rng = _rng(5)
    for _ in range(50):
        p = _random_pose(rng)
        back = g.matrix_pose(g.pose_matrix(p))
        np.testing.assert_allclose(back, p, atol=1e-12)  # both have w >= 0


def test_transform_points_is_the_pose_matrix():
    rng = _rng(6)
    p, pts = _random_pose(rng), rng.normal(size=(20, 3))
    T = g.pose_matrix(p)
    np.testing.assert_allclose(g.transform_points(p, pts), pts @ T[:3, :3].T + T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(g.transform_points(g.IDENTITY, pts), pts)


def test_interpolate_ends_and_midpoints():
    rng = _rng(7)
    for _ in range(30):
        a, b = _random_pose(rng), _random_pose(rng)
        _same_pose(g.interpolate(a, b, 0.0), a)
        _same_pose(g.interpolate(a, b, 1.0), b)
        rel = g.compose(g.inverse(a), b)
        for s in (0.25, 0.5, 0.9):
            p = g.interpolate(a, b, s)
            np.testing.assert_allclose(p[:3], (1 - s) * a[:3] + s * b[:3], atol=1e-12)  # linear in t
            # spherical in q: the rotation from a is s of the rotation from a to b, about the same axis
            step = g.compose(g.inverse(a), p)
            assert g.quat_angle(step[3:]) == pytest.approx(s * g.quat_angle(rel[3:]), abs=1e-9)
            if g.quat_angle(rel[3:]) > 1e-6:
                assert abs(np.dot(g.unit(step[4:]), g.unit(rel[4:]))) == pytest.approx(1.0, abs=1e-9)


def test_interpolate_takes_the_short_way_and_handles_equal_rotations():
    a = g.pose((0, 0, 0), g.quat_from_axis_angle((0, 0, 1), 0.1))
    b = g.pose((2, 0, 0), g.quat_from_axis_angle((0, 0, 1), 0.3))
    b_neg = np.concatenate([b[:3], -b[3:]])  # the same rotation, the other quaternion
    _same_pose(g.interpolate(a, b, 0.5), g.interpolate(a, b_neg, 0.5))
    _same_pose(g.interpolate(a, b, 0.5), g.pose((1, 0, 0), g.quat_from_axis_angle((0, 0, 1), 0.2)))
    c = g.pose((4, 0, 0), a[3:])
    _same_pose(g.interpolate(a, c, 0.5), g.pose((2, 0, 0), a[3:]))


# -------------------------------------------------------------------------------------- plane frame


@pytest.mark.parametrize("normal,x", [((0, 0, 1), (1, 0, 0)), ((0, 0, -3), (1, 0, 0)), ((1, 0, 0), (0, 1, 0)),
                                      ((0, 1, 0), (1, 0, 0)), ((1, 1, 1), (1, 0, 0)), ((0, 1, 1), (1, 0, 0)),
                                      ((1, 0, 1), (0, 1, 0)), ((1, 1, 0), (0, 0, 1)), ((1, 2, 3), (1, 0, 0)),
                                      ((3, 1, 2), (0, 1, 0)), ((2, 3, 1), (0, 0, 1))])
def test_plane_frame_rule(normal, x):
    """x is the projection of the world axis least aligned with the normal (x before y before z on
    ties); (x, y, n) is a right-handed orthonormal frame."""
    fx, fy, fn = g.plane_frame(normal)
    n = g.unit(normal)
    e = np.array(x, dtype=float)
    np.testing.assert_allclose(fn, n)
    np.testing.assert_allclose(fx, g.unit(e - np.dot(e, n) * n), atol=1e-15)
    np.testing.assert_allclose(np.cross(fx, fy), fn, atol=1e-15)
    np.testing.assert_allclose([np.dot(fx, fy), np.dot(fx, fn), np.dot(fy, fn)], 0, atol=1e-15)


def test_plane_frame_random_normals():
    rng = _rng(8)
    for n in rng.normal(size=(100, 3)):
        fx, fy, fn = g.plane_frame(n)
        i = int(np.argmin(np.abs(g.unit(n))))
        assert np.dot(fx, np.eye(3)[i]) > 0 and abs(np.dot(fx, fn)) < 1e-12
        assert np.linalg.det(np.stack([fx, fy, fn])) == pytest.approx(1.0)


# -------------------------------------------------------------------------------------- transformed


def _man(tm):
    import manifold3d as mf
    return mf.Manifold(mf.Mesh64(vert_properties=np.asarray(tm.vertices, dtype=np.float64),
                                 tri_verts=np.asarray(tm.faces, dtype=np.uint32)))


def _similarity(rng, scale, mirror):
    T = np.eye(4)
    T[:3, :3] = g.quat_matrix(rng.normal(size=4)) * scale
    if mirror:
        T[:3, :3] = T[:3, :3] @ np.diag([1.0, -1.0, 1.0])
    T[:3, 3] = rng.normal(size=3) * 4
    return T


TREE_PARTS = [(p, n) for p in scenes(KINDS) + scenes(DATA, "seed_figure*.sp") for n in kr.read(p).names]
def _tree_params():
    return [pytest.param(path, name, id=f"{path.stem}-{name}") for path, name in TREE_PARTS]


@pytest.mark.parametrize("path,name", _tree_params())
def test_transformed_tree_equals_transformed_mesh(path, name):
    _check_transformed(path, name, mirror=False)


@pytest.mark.parametrize("path,name", _tree_params())
def test_transformed_tree_equals_transformed_mesh_mirrored(path, name):
    _check_transformed(path, name, mirror=True)


#: Chords 4 times coarser than the default: the xor of two meshes of a torus costs 16 times less;
#: a wrong transformation (a turned conic, a mirrored arc) moves far more than 2 % of the volume.
COARSE = mesh.Tessellation(chord_rel=4e-3)


def _check_transformed(path, name, mirror):
    """The mesh of the moved tree is the moved mesh (up to the chord tolerance: the chords' phase
    follows the plane frame, which moves with the world axes), for rotations with a uniform scale
    and, with ``mirror``, a reflection."""
    part = kr.read(path).part(name)
    rng = _rng(zlib.crc32(name.encode()) % 1000)
    scale = float(rng.choice([0.5, 1.0, 2.5]))
    T = _similarity(rng, scale, mirror)
    moved = m.Part(name, solid=g.transformed(part.solid, T))
    a = mesh.part_manifold(moved, tess=COARSE)
    ref = mesh.part_mesh(part, tess=COARSE).copy()
    ref.apply_transform(T)  # trimesh keeps the winding outward under a reflection
    b = _man(ref)
    assert a.volume() == pytest.approx(b.volume(), rel=1e-2)
    assert b.volume() == pytest.approx(mesh.mesh_volume(part, tess=COARSE) * scale ** 3, rel=1e-9)
    xor = (a - b).volume() + (b - a).volume()
    assert xor <= 2e-2 * b.volume()


def _has_conic(node) -> bool:
    curves = [n.curve for n in m.walk(node) if isinstance(n, (m.LexSolid, m.RevSolid))]
    return any(isinstance(c, m.Conic) or (isinstance(c, m.Composite) and any(isinstance(s, m.Conic)
                                                                              for s in c.curves))
               for c in curves)


def test_transformed_by_identity_is_equal():
    """Exactly equal for the seed's primitives over lines and circles (conics get their coefficients
    recomputed in the new plane frame, the extension primitives their axes normalised: the same
    shapes, not the same numbers; the mesh tests above cover them)."""
    count = 0
    for path in scenes(KINDS) + [SCENES / "blocks_model.sp"]:
        for part in kr.read(path):
            seed_kinds = all(isinstance(p, (m.LexSolid, m.RevSolid)) for p, _ in m.primitives(part.solid))
            if seed_kinds and not _has_conic(part.solid):
                assert g.transformed(part.solid, np.eye(4)) == part.solid
                count += 1
    assert count > 30


def test_transformed_keeps_names_and_moves_exactly():
    part = kr.read(SCENES / "blocks_model.sp").part("sbolt_1")
    T = np.eye(4)
    T[:3, :3] = _rot((0, 0, 1), math.pi / 2).round(15)
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = g.transformed(part.solid, T)
    assert [n.name for n in m.walk(moved)] == [n.name for n in m.walk(part.solid)]
    head = moved.a
    np.testing.assert_allclose(head.curve.center, T[:3, :3] @ part.solid.a.curve.center + T[:3, 3])
    np.testing.assert_allclose(head.vector, T[:3, :3] @ part.solid.a.vector)
    assert head.curve.radius == part.solid.a.curve.radius


def test_transformed_conic_keeps_its_shape():
    """A conic's coefficients are rewritten in the new plane frame: its points move with T."""
    c = kr.read(KINDS / "conic_ellipse.sp").part("ellprism_3").solid
    T = _similarity(_rng(9), 2.0, False)
    moved = g.transformed(c, T)
    before = g.curve_loop(c.curve, c.vector, 64)
    after = g.curve_loop(moved.curve, moved.vector, 4096)
    want = before @ T[:3, :3].T + T[:3, 3]
    gaps = np.min(np.linalg.norm(want[:, None, :] - after[None, :, :], axis=2), axis=1)
    assert gaps.max() < 1e-4


@pytest.mark.parametrize("A", [np.diag([1.0, 1.0, 2.0]), np.zeros((3, 3)), [[1, 1, 0], [0, 1, 0], [0, 0, 1]]])
def test_transformed_refuses_what_is_no_similarity(A):
    T = np.eye(4)
    T[:3, :3] = A
    with pytest.raises(ValueError):
        g.transformed(kr.read(KINDS / "polygon.sp").part("box_1").solid, T)


# ---------------------------------------------------------------------------------------- envelopes


def _box(lo, hi):
    return g.Box(np.array(lo, dtype=float), np.array(hi, dtype=float))


def _assert_box(b, lo, hi, atol=1e-12):
    np.testing.assert_allclose(b.lo, lo, atol=atol)
    np.testing.assert_allclose(b.hi, hi, atol=atol)


def test_envelope_rules_for_the_boolean_operators():
    """Union: the larger extent on each axis; intersection: the smaller; difference: the first
    operand's (the seed's rules 1-3)."""
    asm = kr.read(KINDS / "booleans.sp")
    a, b = asm.part("u_box").solid.a, asm.part("u_box").solid.b
    ea, eb = g.envelope(a), g.envelope(b)
    _assert_box(ea, [0, 0, 0], [2, 2, 1])
    _assert_box(eb, [1, 1, 0], [3, 3, 1])
    _assert_box(g.envelope(asm.part("u_box").solid), [0, 0, 0], [3, 3, 1])
    _assert_box(g.envelope(asm.part("i_box").solid), [1, 1, 0], [2, 2, 1])
    _assert_box(g.envelope(asm.part("d_box").solid), [0, 0, 0], [2, 2, 1])
    _assert_box(g.envelope(asm.part("x_box").solid), [0, 0, 0], [3, 3, 1])
    cz, cx = asm.part("i_cyl").solid.a, asm.part("i_cyl").solid.b
    _assert_box(g.envelope(cz), [9, -1, -2], [11, 1, 2])
    _assert_box(g.envelope(cx), [8, -1, -1], [12, 1, 1])
    _assert_box(g.envelope(asm.part("i_cyl").solid), [9, -1, -1], [11, 1, 1])
    _assert_box(g.envelope(asm.part("u_cyl").solid), [8, -1, -2], [12, 1, 2])
    # disjoint operands: the intersection's envelope is empty
    far = m.LexSolid(m.Circle((50, 0, 0), 1.0), (0, 0, 1.0))
    assert g.envelope(m.Intersection(a, far)).empty
    env = g.part_envelope(asm.part("d_box"))
    _assert_box(env, ea.lo, ea.hi)


def test_boxes_compare():
    assert _box([0, 0, 0], [1, 2, 3]) == _box([0, 0, 0], [1, 2, 3])
    assert _box([0, 0, 0], [1, 2, 3]) != _box([0, 0, 0], [1, 2, 4])


def test_envelope_of_primitives():
    poly = kr.read(KINDS / "polygon.sp")
    _assert_box(g.envelope(poly.part("oblique_1").solid), [5, -0.5, 0], [8.5, 1, 2])  # curve box + moved box
    circ = kr.read(KINDS / "circarc.sp")
    _assert_box(g.envelope(circ.part("cyl_1").solid), [-1, -1, 0], [1, 1, 2])
    s = math.sqrt(0.5)  # a unit circle in the plane x + y = 20
    _assert_box(g.envelope(circ.part("cyl_3").solid), [10 - s, 10 - s, -1], [11 + s, 11 + s, 4])
    rev = kr.read(KINDS / "revsolid.sp")
    _assert_box(g.envelope(rev.part("cone_1").solid), [-1, -1, 0], [1, 1, 2])
    # curved profiles and partial turns are bounded closely (padded by a little)
    _assert_box(g.envelope(rev.part("torus_1").solid), [7.5, -2.5, -0.5], [12.5, 2.5, 0.5], atol=2e-3)
    _assert_box(g.envelope(rev.part("ringsector_1").solid), [30, 0, 0], [32, 2, 1], atol=2e-3)
    ext = kr.read(KINDS / "extensions.sp")
    _assert_box(g.envelope(ext.part("sphere_1").solid), [39, -1, -1], [41, 1, 1])
    _assert_box(g.envelope(ext.part("torus_1").solid), [49.5, -2.5, -2.5], [50.5, 2.5, 2.5])
    _assert_box(g.envelope(ext.part("ellipsoid_1").solid), [57, -1, -2], [63, 1, 2])


ALL_PARTS = [(p, n) for p in scenes(SCENES) + scenes(DATA) for n in kr.read(p).names]


@pytest.mark.parametrize("path,name", ALL_PARTS, ids=[f"{p.stem}-{n}" for p, n in ALL_PARTS])
def test_envelope_encloses_the_mesh(path, name):
    part = kr.read(path).part(name)
    env, bounds = g.part_envelope(part), mesh.part_mesh(part).bounds
    # manifold3d's cross-sections (Clipper2) round coordinates to a grid of 1e-8 (sp.mesh scales
    # sections outside sizes 1/16 .. 2^20 into that range): half a cell, and the revolution of it
    slack = 1e-8 * max(1.0, float(np.max(np.abs([env.lo, env.hi]))))
    assert np.all(env.lo <= bounds[0] + slack) and np.all(bounds[1] <= env.hi + slack)
    if not any(isinstance(n, (m.Intersection, m.Difference)) for n in m.walk(part.solid)):
        # without intersections and differences the envelope is the true box: tight up to the chords
        np.testing.assert_allclose(bounds, [env.lo, env.hi], atol=2e-3 * max(1.0, env.diagonal))


# ----------------------------------------------------------------------------------- principal axes


def _rect(x0, y0, x1, y1, z=0.0):
    c = [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]
    return m.Polygon([m.Line(c[i], c[(i + 1) % 4]) for i in range(4)])


def _plate_with_holes(n_holes, size=(10.0, 10.0, 1.0)):
    sx, sy, sz = size
    node = m.LexSolid(_rect(0, 0, sx, sy), (0, 0, sz))
    for i in range(n_holes):
        hole = m.LexSolid(m.Circle((1.5 + 2 * i, sy / 2, 0.0), 0.25), (0, 0, sz))
        node = m.Difference(node, hole)
    return m.Part("plate", solid=node)


def test_plate_with_holes_along_z_gives_z_first():
    axes = g.principal_axes(_plate_with_holes(4))
    np.testing.assert_array_equal(axes[0], [0, 0, 1])
    assert {tuple(a) for a in axes[1:3]} == {(1, 0, 0), (0, 1, 0)}
    # two holes are enough to outnumber the plate's edge pairs
    np.testing.assert_array_equal(g.principal_axes(_plate_with_holes(2))[0], [0, 0, 1])


def test_plate_without_holes_gives_its_long_edges_first():
    axes = g.principal_axes(_plate_with_holes(0, (4.0, 2.0, 1.0)))
    np.testing.assert_array_equal(np.array(axes), np.eye(3))  # x (2 x 4), y (2 x 2), then z (1 x 1)


@pytest.mark.parametrize("direction", [(0, 0, 1), (1, 0, 0), (1, 1, 0), (1, -2, 3)])
def test_bolt_gives_its_axis_first(direction):
    d = g.unit(direction)
    head = m.LexSolid(m.Circle((0, 0, 0), 0.375), d * 0.25)
    shank = m.LexSolid(m.Circle((0, 0, 0), 0.25), -d * 2.0)
    axes = g.principal_axes(m.Part("bolt", solid=m.Union(head, shank)))
    assert abs(float(np.dot(axes[0], d))) == pytest.approx(1.0, abs=1e-12)
    # the sign is canonical: the largest component is positive
    assert axes[0][int(np.argmax(np.abs(axes[0])))] > 0
    assert len(axes) >= 3 and all(np.linalg.norm(a) == pytest.approx(1.0) for a in axes)


def test_revsolid_axis_is_a_principal_axis():
    cone = kr.read(DATA / "seed_figure2_revsolid.sp").part("cone_1")
    np.testing.assert_array_equal(g.principal_axes(cone)[0], [0, 0, 1])


def test_principal_axes_of_extension_primitives():
    ext = kr.read(KINDS / "extensions.sp")
    np.testing.assert_allclose(g.principal_axes(ext.part("cylinder_1"))[0], g.unit((0, 1, 1)))
    np.testing.assert_allclose(g.principal_axes(ext.part("cone_1"))[0], (0, 1, 0))
    ell = g.principal_axes(ext.part("ellipsoid_1"))  # lengths 1, 2, 3 along xaxis y, z, zaxis x
    np.testing.assert_allclose(ell, [(1, 0, 0), (0, 0, 1), (0, 1, 0)], atol=1e-12)  # longest first
