"""CSG trees to meshes (sp/mesh/): closed meshes, analytic volumes, the tessellation policy
(DESIGN.md, "Contact": a solid's mesh stays inside the true solid, a cavity's mesh contains the true
cavity), erosion, and the seed's blocks model."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sp import geometry as g
from sp import mesh
from sp import model as m
from sp.formats import kr

from conftest import DATA, SCENES, scenes

PI = math.pi
KINDS = DATA / "kinds"


def _volume(part) -> float:
    return float(mesh.part_manifold(part).volume())


def _part(text: str, name: str = "x") -> m.Part:
    return kr.loads(text).part(name)


# ------------------------------------------------------------------------------------ closed meshes


SCENE_PARTS = [(p, n) for p in scenes(SCENES) + scenes(DATA) for n in kr.read(p).names]


@pytest.mark.parametrize("path,name", SCENE_PARTS, ids=[f"{p.stem}-{n}" for p, n in SCENE_PARTS])
def test_every_scene_part_meshes_watertight(path, name):
    part = kr.read(path).part(name)
    tm = mesh.part_mesh(part)
    assert tm.is_watertight and tm.is_winding_consistent and tm.is_volume
    assert tm.volume > 0
    assert tm.volume == pytest.approx(mesh.mesh_volume(part), rel=1e-9)


# --------------------------------------------------------------------------------- analytic volumes


def _ellipse_area(A, B, C, D, E, F) -> float:
    """The area inside A x^2 + B xy + C y^2 + D x + E y + F = 0 (an ellipse)."""
    M = np.array([[A, B / 2], [B / 2, C]])
    c0 = np.linalg.solve(2 * M, -np.array([D, E]))
    Fp = F + 0.5 * (D * c0[0] + E * c0[1])
    return PI * -Fp / math.sqrt(np.linalg.det(M))


def _cyl(r, h):
    return PI * r * r * h



VOLUMES = [
    # (file, part, exact volume)
    ("kinds/polygon.sp", "box_1", 2 * 1 * 3),
    ("kinds/polygon.sp", "oblique_1", 2 * 1 * 2),  # base area x height along the normal
    ("kinds/polygon.sp", "ell_1", 3),
    ("kinds/circarc.sp", "cyl_1", _cyl(1, 2)),
    ("kinds/circarc.sp", "cyl_2", _cyl(0.5, 0.5)),
    ("kinds/circarc.sp", "cyl_3", _cyl(1, math.sqrt(2))),
    ("kinds/conic_ellipse.sp", "ellprism_1", PI * 2 * 1 * 1),
    ("kinds/conic_ellipse.sp", "ellprism_2", _ellipse_area(0.4375, -0.649519052838329, 0.8125000000000001,
                                                            -0.5502404735808355, -0.1629809471616711,
                                                            -0.6841345264191645) * 2),
    ("kinds/conic_ellipse.sp", "ellprism_3", PI * 1 * 0.5 * math.sqrt(3)),
    ("kinds/conic_ellipse.sp", "halfell_1", PI * 2 * 1 / 2),
    ("kinds/conic_ellipse.sp", "slot_1", 2 * 1 + PI * 0.5 ** 2),
    ("kinds/conic_parabola_hyperbola.sp", "parseg_1", 2 / 3 * 2 * 1),  # 2/3 chord x sagitta
    ("kinds/conic_parabola_hyperbola.sp", "parseg_2", 2 / 3 * 4 * 1 * 3),
    ("kinds/conic_parabola_hyperbola.sp", "arch_1", 2 / 3 * 2 * 1 + 2),
    ("kinds/conic_parabola_hyperbola.sp", "hypseg_1", math.sqrt(2) - math.asinh(1)),
    ("kinds/revsolid.sp", "cone_1", PI * 1 * 2 / 3),
    ("kinds/revsolid.sp", "torus_1", 2 * PI ** 2 * 2 * 0.5 ** 2),
    ("kinds/revsolid.sp", "halftorus_1", PI ** 2 * 2 * 0.5 ** 2),
    ("kinds/revsolid.sp", "ringsector_1", (PI / 2) / 2 * (2 ** 2 - 1) * 1),
    pytest.param("kinds/revsolid.sp", "elltorus_1", 2 * PI * 3 * PI * 0.5 * 1),
    ("kinds/booleans.sp", "u_box", 4 + 4 - 1),
    ("kinds/booleans.sp", "i_box", 1),
    ("kinds/booleans.sp", "d_box", 4 - 1),
    ("kinds/booleans.sp", "x_box", 4 + 4 - 2),
    ("kinds/booleans.sp", "u_cyl", 2 * _cyl(1, 4) - 16 / 3),  # Steinmetz: 16 r^3 / 3
    ("kinds/booleans.sp", "i_cyl", 16 / 3),
    ("kinds/booleans.sp", "d_cyl", _cyl(1, 4) - 16 / 3),
    ("kinds/extensions.sp", "block_1", 1 * 2 * 3),
    ("kinds/extensions.sp", "wedge_1", (2 + 1) / 2 * 1 * 1),
    ("kinds/extensions.sp", "cylinder_1", _cyl(1, 2)),
    ("kinds/extensions.sp", "cone_1", PI * 3 * (1 + 0.5 + 0.25) / 3),
    ("kinds/extensions.sp", "sphere_1", 4 / 3 * PI),
    ("kinds/extensions.sp", "torus_1", 2 * PI ** 2 * 2 * 0.5 ** 2),
    ("kinds/extensions.sp", "ellipsoid_1", 4 / 3 * PI * 1 * 2 * 3),
    ("kinds/attributes_units.sp", "plate_1", 4 * 2 * 0.5 - _cyl(0.25, 0.5)),
    ("kinds/attributes_units.sp", "peg_1", _cyl(0.375, 0.25) + _cyl(0.25, 1.5)),
    ("seed_figure1_lexsolid.sp", "block_1", 1),
    ("seed_figure2_revsolid.sp", "cone_1", PI * 1 * 2 / 3),
    ("seed_figure3_booleans.sp", "block_1", 2 * 2 * 1 - _cyl(0.5, 1)),
    ("seed_figure3_booleans.sp", "block_2", 2 + 1),
    ("seed_appendix_b_sblock_1.sp", "sblock_1", 5 * 2 * 1 - 2 * _cyl(0.25, 1)),
]


def _vid(v):
    f, n = (v.values if hasattr(v, "values") else v)[:2]
    return f"{f.split('/')[-1][:-3]}-{n}"


@pytest.mark.parametrize("file,name,exact", VOLUMES, ids=[_vid(v) for v in VOLUMES])
def test_analytic_volume(file, name, exact):
    """The default tessellation's volume is within 0.5 % of the exact one, and never above it
    (material is tessellated inside the true solid)."""
    v = _volume(kr.read(DATA / file).part(name))
    assert v == pytest.approx(exact, rel=5e-3)
    assert v <= exact * (1 + 1e-9)


def test_volume_files_cover_every_part():
    covered = {(v.values if hasattr(v, "values") else v)[:2] for v in VOLUMES}
    for path in scenes(KINDS):
        for n in kr.read(path).names:
            assert (f"kinds/{path.name}", n) in covered


def test_half_revolution_is_half_the_full_one():
    asm = kr.read(KINDS / "revsolid.sp")
    assert _volume(asm.part("halftorus_1")) == pytest.approx(_volume(asm.part("torus_1")) / 2, rel=2e-3)


def test_finer_tessellation_converges():
    part = kr.read(KINDS / "booleans.sp").part("i_cyl")
    fine = mesh.Tessellation(chord_rel=1e-5)
    assert float(mesh.part_manifold(part, tess=fine).volume()) == pytest.approx(16 / 3, rel=2e-5)


# ------------------------------------------------------------------------------ tessellation policy

BLOCK = "blk(block(size(10, 10, 10), corner(-5, -5, -5), xaxis(1, 0, 0), zaxis(0, 0, 1)))."


def _radial(p, centre, axis):
    d = g.unit(axis)
    rel = np.asarray(p) - centre
    return np.linalg.norm(rel - np.outer(rel @ d, d), axis=1), rel @ d


def _sd_prism(inside2d):
    """Signed 'distance' of a prism along z from z = -1 to 1 over a 2-D region (< 0 inside)."""
    return lambda p: np.maximum(inside2d(p[:, 0], p[:, 1]), np.abs(p[:, 2]) - 1)


def _sd_cylinder(r, h, z0=-1.0):
    def sd(p):
        rho, t = _radial(p, np.array([0.0, 0.0, z0]), (0, 0, 1))
        return np.maximum(rho - r, np.maximum(-t, t - h))
    return sd


def _sd_oblique_cylinder(r, v):
    """A disc of radius r about the origin in z = -1, swept along v (v[2] = 2)."""
    v = np.asarray(v, dtype=float)

    def sd(p):
        t = (p[:, 2] + 1) / v[2]
        q = p - np.outer(t, v)
        return np.maximum(np.hypot(q[:, 0], q[:, 1]) - r, np.maximum(-t, t - 1) * v[2])
    return sd


def _sd_torus(R, r):
    return lambda p: np.hypot(np.hypot(p[:, 0], p[:, 1]) - R, p[:, 2]) - r


def _sd_cone(r, h):
    """A cone with its base (radius r) in z = -1 and its apex at z = h - 1 (not a true distance)."""
    def sd(p):
        rho, t = np.hypot(p[:, 0], p[:, 1]), p[:, 2] + 1
        return np.maximum(rho - r * (1 - t / h), np.maximum(-t, t - h))
    return sd


POLICY = {
    # name: (the solid x, centred on the origin inside BLOCK, its signed distance (< 0 inside))
    "lexsolid_circle": ("x(lexsolid(circarc(center(0, 0, -1), radius(1)), 0, 0, 2)).", _sd_cylinder(1, 2)),
    "lexsolid_circle_oblique": ("x(lexsolid(circarc(center(0, 0, -1), radius(1), normal(0, 0, 1)), 1, 0.5, 2)).",
                                _sd_oblique_cylinder(1, (1, 0.5, 2))),
    "ellipse": ("x(lexsolid(conicarc(type(ellipse), coefficients(0.25, 0, 1, 0, 0, -1), locus(0, 0, -1)), 0, 0, 2)).",
                _sd_prism(lambda x, y: np.hypot(x / 2, y) - 1)),
    "ellipse_arc": ("x(lexsolid(conicarc(type(ellipse), coefficients(0.25, 0, 1, 0, 0, -1), locus(0, 0, -1), "
                    "start(2, 0, -1), end(-2, 0, -1)), 0, 0, 2)).",
                    _sd_prism(lambda x, y: np.maximum(np.hypot(x / 2, y) - 1, -y))),
    "parabola": ("x(lexsolid(conicarc(type(parabola), coefficients(1, 0, 0, 0, 1, -1), locus(0, 0, -1), "
                 "start(-1, 0, -1), end(1, 0, -1)), 0, 0, 2)).",
                 _sd_prism(lambda x, y: np.maximum(y - (1 - x * x), -y))),
    "hyperbola": ("x(lexsolid(conicarc(type(hyperbola), coefficients(1, 0, -1, 0, 0, -1), locus(0, 0, -1), "
                  "start(1.4142135623730951, -1, -1), end(1.4142135623730951, 1, -1)), 0, 0, 2)).",
                  _sd_prism(lambda x, y: np.maximum(np.sqrt(1 + y * y) - x, x - math.sqrt(2)))),
    "revsolid_torus": ("x(revsolid(line(start(0, 0, 0), end(0, 0, 1)), circarc(center(2, 0, 0), radius(0.5)), 0, 0)).",
                       _sd_torus(2, 0.5)),
    "revsolid_cone": ("x(revsolid(line(start(0, 0, -1), end(0, 0, 1)), polygon([line(start(0, 0, -1), end(1, 0, -1)), "
                      "line(start(1, 0, -1), end(0, 0, 1)), line(start(0, 0, 1), end(0, 0, -1))]), 0, 0)).",
                      _sd_cone(1, 2)),
    "cylinder": ("x(cylinder(height(2), radius(1), center(0, 0, -1), axis(0, 0, 1))).", _sd_cylinder(1, 2)),
    "cone": ("x(cone(height(2), radius(1), topradius(0), center(0, 0, -1), axis(0, 0, 1))).", _sd_cone(1, 2)),
    "sphere": ("x(sphere(radius(2), center(0, 0, 0))).", lambda p: np.linalg.norm(p, axis=1) - 2),
    "torus": ("x(torus(major(2), minor(0.5), center(0, 0, 0), axis(0, 0, 1))).", _sd_torus(2, 0.5)),
    "ellipsoid": ("x(ellipsoid(lengths(2, 1, 1.5), center(0, 0, 0), xaxis(1, 0, 0), zaxis(0, 0, 1))).",
                  lambda p: np.linalg.norm(p / [2, 1, 1.5], axis=1) - 1),
}
TOL = 1e-7  # manifold3d's 2-D sections round coordinates at about 1e-8


@pytest.mark.parametrize("kind", POLICY)
def test_solid_mesh_is_inside_the_true_solid(kind):
    text, sd = POLICY[kind]
    v = mesh.part_mesh(_part(text)).vertices
    assert np.max(sd(v)) <= TOL


@pytest.mark.parametrize("kind", POLICY)
def test_cavity_mesh_contains_the_true_cavity(kind):
    """The block minus the solid: no vertex of the block's mesh is inside the true cavity."""
    text, sd = POLICY[kind]
    v = mesh.part_mesh(_part(text + "\n" + BLOCK + "\nh(difference(blk, x)).", "h")).vertices
    assert np.min(sd(v)) >= -TOL


def test_hole_in_a_block_is_at_least_its_radius():
    """A hole of radius r: every vertex of the block is at a radial distance >= r from its axis, and
    the vertices on the hole's wall are within the chord tolerance of r."""
    part = kr.read(KINDS / "attributes_units.sp").part("plate_1")  # hole r 0.25 at (3, 1) along z
    rho, _ = _radial(mesh.part_mesh(part).vertices, np.array([3.0, 1.0, 0.0]), (0, 0, 1))
    assert rho.min() >= 0.25 - TOL
    assert rho.min() <= 0.25 * (1 + 2 * mesh.DEFAULT_TESSELLATION.chord_rel)


def test_shank_in_a_hole_of_the_same_radius_does_not_overlap():
    peg, plate = (mesh.part_manifold(p) for p in kr.read(KINDS / "attributes_units.sp").parts)
    assert (peg ^ plate).volume() < 1e-12


# ------------------------------------------------------------------------------------------ erosion

E = 0.05


def test_eroded_box_shrinks_by_e_on_every_side():
    part = kr.read(KINDS / "polygon.sp").part("box_1")  # 2 x 1 x 3 at the origin
    tm = mesh.part_mesh(part, erosion=E)
    np.testing.assert_allclose(tm.bounds, [[E, E, E], [2 - E, 1 - E, 3 - E]], atol=1e-9)
    assert tm.volume == pytest.approx((2 - 2 * E) * (1 - 2 * E) * (3 - 2 * E), rel=1e-9)


def test_eroded_block_primitive_shrinks_and_its_cavity_grows_by_e():
    """The block extension (IGES 150) erodes like a lexsolid: material in by e on every side, a
    cavity out by e (the contact rule depends on the sign; a mutation check flips it)."""
    tm = mesh.part_mesh(_part(BLOCK, "blk"), erosion=E)
    np.testing.assert_allclose(tm.bounds, [[-5 + E] * 3, [5 - E] * 3], atol=1e-9)
    assert tm.volume == pytest.approx((10 - 2 * E) ** 3, rel=1e-9)
    hollow = ("s(block(size(4, 4, 4), corner(-2, -2, -2), xaxis(1, 0, 0), zaxis(0, 0, 1))).\n"
              "c(block(size(2, 2, 2), corner(-1, -1, -1), xaxis(1, 0, 0), zaxis(0, 0, 1))).\n"
              "h(difference(s, c)).")
    assert mesh.part_mesh(_part(hollow, "h"), erosion=E).volume == pytest.approx((4 - 2 * E) ** 3 - (2 + 2 * E) ** 3,
                                                                                rel=1e-9)


def _oblique_face_distances(erosion):
    """The distances of the vertices of polygon.sp's oblique_1 (x 5..7, y 0..1, swept along
    (1.5, -0.5, 2)) eroded by ``erosion`` to its six faces: the bottom, the top, the swept faces
    through x = 5 and 7, and through y = 0 and 1."""
    part = kr.read(KINDS / "polygon.sp").part("oblique_1")
    v = mesh.part_mesh(part, erosion=erosion).vertices
    sweep = np.array([1.5, -0.5, 2.0])
    base = v - np.outer(v[:, 2] / 2.0, sweep)  # each vertex moved back along the sweep to z = 0
    assert np.all((base[:, 0] > 5) & (base[:, 0] < 7) & (base[:, 1] > 0) & (base[:, 1] < 1))
    n_x = g.unit(np.cross(sweep, [0, 1, 0]))  # the normal of the swept faces x = 5, 7
    n_y = g.unit(np.cross([1, 0, 0], sweep))
    return [v[:, 2], 2 - v[:, 2], np.abs((base - [5, 0, 0]) @ n_x), np.abs((base - [7, 0, 0]) @ n_x),
            np.abs((base - [5, 0, 0]) @ n_y), np.abs((base - [5, 1, 0]) @ n_y)]


def test_eroded_oblique_prism_moves_every_face_by_e():
    """Every face of an oblique prism moves in by e (each swept side face needs its own in-plane
    offset), never by less; a few 1e-6 more for the rounding of the 2-D sections is allowed."""
    for d in _oblique_face_distances(E):
        assert E - 1e-12 <= float(np.min(d)) <= E * (1 + 1e-5)


@pytest.mark.parametrize("kind", ["lexsolid_circle", "cylinder", "sphere", "torus", "revsolid_torus"])
def test_eroded_solid_is_e_inside(kind):
    text, sd = POLICY[kind]
    v = mesh.part_mesh(_part(text), erosion=E).vertices
    assert np.max(sd(v)) <= -E + TOL


@pytest.mark.parametrize("kind", ["lexsolid_circle", "cylinder", "sphere", "torus", "revsolid_torus"])
def test_eroded_cavity_grows_by_e(kind):
    text, sd = POLICY[kind]
    v = mesh.part_mesh(_part(text + "\n" + BLOCK + "\nh(difference(blk, x)).", "h"), erosion=E).vertices
    inner = np.all(np.abs(v) < 5 - E - 1e-9, axis=1)  # not the block's own (eroded) faces
    assert inner.any() and np.min(sd(v[inner])) >= E - TOL


def test_eroded_hole_grows_by_e():
    part = kr.read(KINDS / "attributes_units.sp").part("plate_1")
    rho, _ = _radial(mesh.part_mesh(part, erosion=E).vertices, np.array([3.0, 1.0, 0.0]), (0, 0, 1))
    assert rho.min() >= 0.25 + E - TOL


def test_erosion_is_inside_the_nominal_mesh():
    for part in kr.read(SCENES / "blocks_model.sp"):
        nominal, eroded = mesh.part_manifold(part), mesh.part_manifold(part, erosion=E)
        assert (eroded - nominal).volume() < 1e-9
        assert eroded.volume() < nominal.volume()


def test_negative_erosion_is_refused():
    with pytest.raises(ValueError):
        mesh.part_mesh(kr.read(KINDS / "polygon.sp").part("box_1"), erosion=-0.1)


# -------------------------------------------------------------------------------- the blocks model

BOLTS = [f"sbolt_{i}" for i in range(1, 6)] + ["lbolt_1", "lbolt_2"]
BLOCK_NAMES = ["base_1", "inblock_1", "sblock_1", "topblock_1", "overhang_1"]


def _hole(length, r=0.25):
    return _cyl(r, length)


def _bolt(shank_length):
    return _cyl(0.375, 0.25) + _cyl(0.25, shank_length)  # head r 0.375 x 0.25, shank r 0.25


BLOCKS_VOLUMES = {
    # from the dimensions (scenes/blocks_model.sp's comments and Appendix C)
    "base_1": 5 * 5 * 4 - 1 * 2 * 2 - 7 * _hole(1),  # block, the inblock's pocket, seven holes
    "inblock_1": 1 * 2 * 2 - _hole(1),
    "sblock_1": 5 * 2 * 1 - 2 * _hole(1),
    "topblock_1": 2 * 1 * 4 - 2 * _hole(1),
    "overhang_1": 2 * 3 * 4 + 3 * 1 * 2 - 2 * _hole(3),  # post, arm, two holes through the post
    **{b: _bolt(2) for b in BOLTS[:5]},
    "lbolt_1": _bolt(4), "lbolt_2": _bolt(4),
}


@pytest.fixture(scope="module")
def blocks():
    return kr.read(SCENES / "blocks_model.sp")


def test_blocks_model_parts_and_units(blocks):
    assert set(blocks.names) == set(BLOCK_NAMES + BOLTS) and len(blocks) == 12
    assert blocks.units == "inch"
    assert all(blocks.part(b).has_attribute("fastener") for b in BOLTS)


def test_blocks_model_exact_volumes_are_the_seeds():
    # the formulas above agree with the exact values stated for the model
    want = {"base_1": 96 - 7 * PI / 16, "inblock_1": 4 - PI / 16, "sblock_1": 10 - PI / 8,
            "topblock_1": 8 - PI / 8, "overhang_1": 30 - 3 * PI / 8, "sbolt_1": 41 * PI / 256,
            "lbolt_1": 73 * PI / 256}
    for k, v in want.items():
        assert BLOCKS_VOLUMES[k] == pytest.approx(v, rel=1e-14)


@pytest.mark.parametrize("name", BLOCK_NAMES + BOLTS)
def test_blocks_model_volume(blocks, name):
    v = _volume(blocks.part(name))
    assert v == pytest.approx(BLOCKS_VOLUMES[name], rel=5e-3)
    assert v <= BLOCKS_VOLUMES[name]


def test_blocks_model_parts_do_not_overlap(blocks):
    mans = {p.name: mesh.part_manifold(p) for p in blocks}
    overlaps = {(a, b): (mans[a] ^ mans[b]).volume() for a, b in itertools.combinations(blocks.names, 2)}
    assert max(overlaps.values()) < 1e-6, {k: v for k, v in overlaps.items() if v >= 1e-6}


@pytest.mark.parametrize("a,b,axis", [("base_1", "sblock_1", 2), ("base_1", "topblock_1", 1),
                                       ("base_1", "overhang_1", 1), ("sblock_1", "sbolt_3", 0),
                                       ("overhang_1", "lbolt_2", 2)])
def test_blocks_model_contacts_are_real(blocks, a, b, axis):
    """Parts that touch are not apart: moved 0.01 towards its neighbour along ``axis``, ``b``
    overlaps it (for the blocks, a face; for a bolt, the wall of its hole)."""
    ma, mb = mesh.part_manifold(blocks.part(a)), mesh.part_manifold(blocks.part(b))
    step = np.zeros(3)
    step[axis] = 0.01
    side = np.sign(g.part_envelope(blocks.part(a)).center - g.part_envelope(blocks.part(b)).center)[axis] or 1.0
    assert (ma ^ mb).volume() < 1e-9
    assert (ma ^ mb.translate(tuple(side * step))).volume() > 1e-4


@pytest.mark.parametrize("name", BOLTS)
def test_bolt_first_principal_axis_is_its_shank(blocks, name):
    bolt = blocks.part(name)
    shank = max((n for n in m.walk(bolt.solid) if isinstance(n, m.LexSolid)),
                key=lambda s: np.linalg.norm(s.vector))
    axis = g.principal_axes(bolt)[0]
    assert abs(float(np.dot(axis, g.unit(shank.vector)))) == pytest.approx(1.0, abs=1e-12)
    # and the shank runs along one world axis
    assert sorted(np.abs(axis)) == [0.0, 0.0, 1.0]


@pytest.mark.parametrize("name", BLOCK_NAMES + BOLTS)
def test_blocks_model_envelope_matches_the_mesh(blocks, name):
    part = blocks.part(name)
    env, bounds = g.part_envelope(part), mesh.part_mesh(part).bounds
    assert np.all(env.lo <= bounds[0] + 1e-9) and np.all(bounds[1] <= env.hi + 1e-9)  # it encloses
    # and it is tight: within the chord tolerance of the largest circle (r 0.375)
    np.testing.assert_allclose(bounds, [env.lo, env.hi], atol=0.375 * 2 * mesh.DEFAULT_TESSELLATION.chord_rel)
