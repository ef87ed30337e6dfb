"""The exact oracle's own CSG mesher (``sp/oracle_solids.py``) against sp.mesh's and against the
true solids.

Both meshers put their surfaces near the true surface: the oracle's within the chord tolerance
``c``; sp.mesh's inside it, within ``c``, or ``2 c`` on a doubly curved surface (a sphere, a torus,
a revolved circle: its profile's sagitta and its turn's add up; the oracle's split ``c`` between
them). So the two surfaces lie within ``2 c`` of each other, their volumes differ by at most
``2 c S`` (to first order, ``S`` the surface area), their symmetric difference lies in a band of
width ``2 c`` about the surface (volume at most ``2 c S``), and their boxes, where the true solid's
extremes bound them, differ by at most ``2 c``. Those are the bounds checked; the volumes also
agree to a relative 1e-3 at the default tolerance (the test reports the worst figures with ``-s``).
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from sp import model as m
from sp.errors import SceneError
from sp.formats import load
from sp.mesh import Tessellation, part_manifold
from sp.oracle_solids import MAX_SEGMENTS, MIN_SEGMENTS, part_solid, tree_solid, turn_segments

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.sp"))
DATA = sorted((ROOT / "tests" / "data" / "sp" / "kinds").glob("*.sp")) + sorted(
    p for p in (ROOT / "tests" / "data" / "iges").glob("*.igs") if p.stem != "arc_100")  # arc_100: no solid


def _reference(part, chord):
    return part_manifold(part, erosion=0.0, tess=Tessellation(chord_rel=math.inf, chord_abs=chord))


def _agree(part, chord, *, rel=None, box=2.0, sym=True):
    """Check the oracle's solid of ``part`` against sp.mesh's; returns the relative volume gap.
    ``box``: the boxes' allowed gap in chords: 2 where the box is the true solid's extremes (both
    lie inside the true box, the oracle's within ``c``, sp.mesh's within ``2 c``: on a doubly curved
    surface, a sphere, a torus, a revolved circle, its profile's sagitta and its turn's add up);
    more where a cut bounds it (a surface within ``c`` of the true one meets the cut within
    ``c / sin(angle)``)."""
    mine, ref = part_solid(part, chord), _reference(part, chord)
    assert mine.status().name == "NoError"
    v1, v2 = mine.volume(), ref.volume()
    assert v2 > 0 and v1 > 0, (part.name, v1, v2)
    band = 2.0 * chord * max(mine.surface_area(), ref.surface_area()) * 1.01 + 1e-12 * v2
    assert abs(v1 - v2) <= band, (part.name, v1, v2, band)
    if rel is not None:
        assert abs(v1 - v2) <= rel * v2, (part.name, v1, v2)
    if sym:  # (slow on fine meshes: about 20 s for two tori of 10^5 triangles)
        gap = (mine - ref).volume() + (ref - mine).volume()
        assert gap <= band, (part.name, gap, band)
    b1, b2 = np.array(mine.bounding_box()), np.array(ref.bounding_box())
    size = float(np.max(b2[3:] - b2[:3]))
    assert np.all(np.abs(b1 - b2) <= box * chord * (1 + 1e-6) + 1e-9 * size), (part.name, b1, b2, chord)
    return abs(v1 - v2) / v2


# ------------------------------------------------------------------------------------ the scenes


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_scene_meshes_as_sp_mesh_does(path):
    a = load(path)
    boxes = np.array([part_manifold(p).bounding_box() for p in a.parts])
    diag = float(np.linalg.norm(boxes[:, 3:].max(axis=0) - boxes[:, :3].min(axis=0)))
    for tol in (1e-4 * diag, 1e-2 * diag):  # the default tolerance, and the oracle's cap
        worst = max(_agree(p, tol / 8) for p in a.parts if p.solid is not None)
        print(f"{path.name}: tol {tol:.3g}: worst relative volume gap {worst:.2e}")
        if tol < 1e-3 * diag:
            assert worst <= 1e-3


@pytest.mark.parametrize("path", DATA, ids=[f"{p.parent.name}/{p.name}" for p in DATA])
def test_every_node_kind_of_the_readers_test_files_meshes_as_sp_mesh_does(path):
    a = load(path)
    boxes = np.array([part_manifold(p).bounding_box() for p in a.parts])
    diag = float(np.linalg.norm(boxes[:, 3:].max(axis=0) - boxes[:, :3].min(axis=0)))
    for p in a.parts:
        if p.solid is not None:
            _agree(p, 1e-3 * diag / 8)


# ----------------------------------------------------------------------------- hand-made nodes


def _line(a, b):
    return m.Line(a, b)


def _poly(*pts):
    return m.Polygon(tuple(_line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))))


L_SHAPE = _poly((0, 0, 0), (3, 0, 0), (3, 1, 0), (1, 1, 0), (1, 2, 0), (0, 2, 0))
SQUARE_XZ = _poly((1, 0, 0), (2, 0, 0), (2, 0, 1), (1, 0, 1))
ELLIPSE = m.Conic("ellipse", (1 / 4, 0.0, 1.0, 0.0, 0.0, -1.0), (0, 0, 0))  # x^2/4 + y^2 = 1
HALF_ELLIPSE = m.Conic("ellipse", (1 / 4, 0.0, 1.0, 0.0, 0.0, -1.0), (0, 0, 0),
                       start=(2, 0, 0), end=(-2, 0, 0))
PARABOLA = m.Conic("parabola", (1.0, 0.0, 0.0, 0.0, -1.0, 0.0), (0, 0, 0),
                   start=(-1, 1, 0), end=(1, 1, 0))  # y = x^2 closed by y = 1
HYPERBOLA = m.Conic("hyperbola", (1.0, 0.0, -1.0, 0.0, 0.0, -1.0), (0, 0, 0),
                    start=(math.sqrt(2), -1, 0), end=(math.sqrt(2), 1, 0))  # x^2 - y^2 = 1
D_SHAPE = m.Composite((HALF_ELLIPSE, _line((-2, 0, 0), (2, 0, 0))))
Z = np.array([0.0, 0.0, 1.0])

PRIMITIVES = {
    "lex_polygon": m.LexSolid(L_SHAPE, (0, 0, 1.5)),
    "lex_oblique": m.LexSolid(L_SHAPE, (0.5, -0.3, 1.0)),
    "lex_circle": m.LexSolid(m.Circle((1, 2, 3), 0.7), (0, 0, 2)),
    "lex_circle_normal": m.LexSolid(m.Circle((0, 0, 0), 0.5, normal=(1, 1, 0)), (1, 1, 0.5)),
    "lex_ellipse": m.LexSolid(ELLIPSE, (0, 0, 1)),
    "lex_ellipse_arc": m.LexSolid(HALF_ELLIPSE, (0, 0, 1)),
    "lex_parabola": m.LexSolid(PARABOLA, (0, 0, 1)),
    "lex_hyperbola": m.LexSolid(HYPERBOLA, (0, 0, -1)),
    "lex_composite": m.LexSolid(D_SHAPE, (0, 0, 0.5)),
    "rev_full": m.RevSolid(_line((0, 0, 0), (0, 0, 1)), SQUARE_XZ, 0.0, 0.0),
    "rev_partial": m.RevSolid(_line((0, 0, 0), (0, 0, 1)), SQUARE_XZ, 0.3, 2.0),
    "rev_circle": m.RevSolid(_line((0, 0, 0), (0, 1, 0)), m.Circle((2, 0, 0), 0.5), 0.0, 0.0),
    "block": m.Block((1, 2, 3), (0.5, 0, 0), (1, 1, 0), (0, 0, 1)),
    "wedge": m.Wedge((2, 1, 1.5), 0.5, (0, 0, 0), (1, 0, 0), (0, 1, 1)),
    "wedge_sharp": m.Wedge((2, 1, 1.5), 0.0, (0, 0, 0), (1, 0, 0), (0, 0, 1)),
    "cylinder": m.Cylinder(2.0, 0.6, (1, 1, 1), (1, 2, 3)),
    "frustum": m.ConeFrustum(1.5, 1.0, 0.4, (0, 0, 0), (0, 1, 0)),
    "cone": m.ConeFrustum(1.5, 1.0, 0.0, (0, 0, 0), (0, 0, 1)),
    "sphere": m.Sphere(1.2, (1, 0, 0)),
    "torus": m.Torus(2.0, 0.5, (0, 0, 0), (0, 1, 1)),
    "ellipsoid": m.Ellipsoid((2.0, 1.0, 0.5), (0, 0, 0), (1, 1, 0), (0, 0, 1)),
}

TRUE_VOLUME = {  # the true solids' volumes, where they are simple
    "lex_polygon": 4 * 1.5, "lex_oblique": 4 * 1.0, "lex_circle": math.pi * 0.49 * 2,
    "lex_circle_normal": math.pi * 0.25 * math.sqrt(2), "lex_ellipse": 2 * math.pi,
    "lex_ellipse_arc": math.pi, "lex_parabola": 4 / 3, "lex_composite": math.pi / 2,
    "lex_hyperbola": math.sqrt(2) - math.asinh(1),
    "rev_full": math.pi * 3, "rev_partial": 1.7 / 2 * 3, "rev_circle": 2 * math.pi ** 2 * 2 * 0.25,
    "block": 6.0, "wedge": 1.5 * 1.25 * 1.0, "wedge_sharp": 1.5, "cylinder": math.pi * 0.36 * 2,
    "frustum": math.pi * 1.5 / 3 * (1 + 0.4 + 0.16), "cone": math.pi * 1.5 / 3,
    "sphere": 4 / 3 * math.pi * 1.2 ** 3, "torus": 2 * math.pi ** 2 * 2 * 0.25,
    "ellipsoid": 4 / 3 * math.pi,
}


def _part(node, name="p"):
    return m.Part(name, solid=node)


@pytest.mark.parametrize("name", sorted(PRIMITIVES))
@pytest.mark.parametrize("chord", [1e-2, 1e-4])
def test_every_primitive_meshes_as_sp_mesh_does(name, chord):
    fine = chord < 1e-3
    _agree(_part(PRIMITIVES[name]), chord, rel=1e-3 if fine else None, sym=not fine)


@pytest.mark.parametrize("name", sorted(TRUE_VOLUME))
def test_every_primitive_has_its_true_volume(name):
    chord = 1e-3
    s = part_solid(_part(PRIMITIVES[name]), chord)
    assert abs(s.volume() - TRUE_VOLUME[name]) <= chord * s.surface_area() * 1.01, \
        (name, s.volume(), TRUE_VOLUME[name])


def test_material_is_inscribed_and_cavities_circumscribed():
    chord = 1e-3
    for cav in (m.Cylinder(1.0, 0.5, (0, 0, 0), Z), m.Sphere(0.5, (0, 0, 0.5))):
        hole = part_solid(_part(m.Difference(m.Block((2, 2, 1), (-1, -1, 0), (1, 0, 0), Z), cav)), chord)
        plug = part_solid(_part(cav), chord)
        # the plug (inscribed) fits the hole (circumscribed): no overlap
        assert (hole ^ plug).volume() <= 1e-9
    ball = part_solid(_part(m.Sphere(2.0, (0, 0, 0))), chord)
    v = np.asarray(ball.to_mesh64().vert_properties)[:, :3]
    assert np.allclose(np.linalg.norm(v, axis=1), 2.0)
    assert ball.volume() <= 4 / 3 * math.pi * 8 and ball.volume() >= 4 / 3 * math.pi * (2 - chord) ** 3


def test_a_torus_lies_within_the_chord_of_its_surface():
    # profile and turn share the chord (their sagittas add on a doubly curved surface)
    chord, R, r = 1e-3, 2.0, 0.5
    mesh = part_solid(_part(m.Torus(R, r, (0, 0, 0), Z)), chord).to_mesh64()
    v, t = np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)
    w = np.array([[1, 1, 1], [2, 2, 0], [2, 0, 2], [0, 2, 2], [1, 1, 2], [1, 2, 1], [2, 1, 1]]) / 4
    w[0] = 1 / 3
    p = np.einsum("kj,ijd->ikd", w, v[t]).reshape(-1, 3)
    dev = np.hypot(np.hypot(p[:, 0], p[:, 1]) - R, p[:, 2]) - r
    assert np.all(np.abs(dev) <= chord)
    dev_v = np.hypot(np.hypot(v[:, 0], v[:, 1]) - R, v[:, 2]) - r
    assert np.all(np.abs(dev_v) <= 1e-9)  # vertices on the surface


@pytest.mark.parametrize("name, lo, hi", [
    ("sphere", (-0.2, -1.2, -1.2), (2.2, 1.2, 1.2)),
    ("cylinder", None, None),
    ("rev_full", (-2, -2, 0), (2, 2, 1)),
    ("lex_ellipse", (-2, -1, 0), (2, 1, 1)),
    ("rev_circle", (-2.5, -0.5, -2.5), (2.5, 0.5, 2.5)),
])
def test_boxes_are_the_true_boxes_within_the_chord(name, lo, hi):
    chord = 1e-3
    node = PRIMITIVES[name]
    if lo is None:  # a cylinder's box: its end circles' extremes
        d = node.axis / np.linalg.norm(node.axis)
        ext = node.radius * np.sqrt(1 - d * d)
        ends = np.array([node.center, node.center + node.height * d])
        lo, hi = ends.min(axis=0) - ext, ends.max(axis=0) + ext
    b = np.array(part_solid(_part(node), chord).bounding_box())
    assert np.all(b[:3] >= np.asarray(lo) - 1e-9) and np.all(b[3:] <= np.asarray(hi) + 1e-9), (b, lo, hi)
    assert np.all(b[:3] <= np.asarray(lo) + chord) and np.all(b[3:] >= np.asarray(hi) - chord), (b, lo, hi)


def test_a_partial_turn_spans_its_angles_in_its_chords():
    chord = 1e-3
    v = np.asarray(part_solid(_part(PRIMITIVES["rev_partial"]), chord).to_mesh64().vert_properties)[:, :3]
    angles = np.unique(np.round(np.arctan2(v[:, 1], v[:, 0]), 9))
    assert len(angles) == turn_segments(2.0, chord, 1.7) + 1
    assert abs(angles[0] - 0.3) < 1e-9 and abs(angles[-1] - 2.0) < 1e-9


def test_chord_counts():
    for r in (1e-6, 0.1, 1.0, 1e3, 1e9):
        for c in (1e-3 * r, 1e-6 * r):
            n = turn_segments(r, c)
            assert n >= MIN_SEGMENTS
            assert r * (1 / math.cos(math.pi / n) - 1) <= c * (1 + 1e-9) or n >= MAX_SEGMENTS
            assert n == MIN_SEGMENTS or r * (1 / math.cos(math.pi / (n - 1)) - 1) > c


def test_booleans_of_every_kind():
    slab = m.Block((5, 5, 1), (-2.5, -2.5, -0.5), (1, 0, 0), Z)
    for node in (m.Union(PRIMITIVES["block"], PRIMITIVES["sphere"]),
                 m.Intersection(PRIMITIVES["torus"], slab),
                 m.Difference(m.Difference(PRIMITIVES["lex_polygon"], PRIMITIVES["cylinder"]),
                              m.Difference(PRIMITIVES["sphere"], PRIMITIVES["ellipsoid"])),
                 m.Difference(PRIMITIVES["rev_full"], m.Cylinder(3.0, 1.5, (0, 0, -1), Z))):
        _agree(_part(node), 5e-4, box=4.0)


def test_scale_does_not_matter():
    for k in (1e-6, 1e6):
        tiny = m.LexSolid(m.Circle((0, 0, 0), 0.5 * k), (0, 0, k))
        s = part_solid(_part(tiny), 1e-3 * k)
        assert abs(s.volume() - math.pi / 4 * k ** 3) <= 1e-2 * k ** 3


def test_deep_trees_do_not_recurse():
    cube = [m.Block((1, 1, 1), (2.0 * i, 0, 0), (1, 0, 0), Z) for i in range(3000)]
    node = cube[0]
    for c in cube[1:]:
        node = m.Union(node, c)  # left-deep, 2999 unions
    assert abs(tree_solid(node, 1e-3).volume() - 3000) < 1e-6
    node = cube[0]
    for c in cube[1:]:
        node = m.Union(c, node)  # right-deep
    assert abs(tree_solid(node, 1e-3).volume() - 3000) < 1e-6
    slab = m.Block((6000, 1, 1), (0, 0, 0), (1, 0, 0), Z)
    node = slab
    for c in cube[:1500]:
        node = m.Difference(node, c)  # a left-deep chain of differences
    assert abs(tree_solid(node, 1e-3).volume() - 4500) < 1e-6
    node = cube[0]
    for c in cube[1:1000]:  # nested alternately: ((a + b) - c) + d ...
        node = m.Difference(node, c) if int(c.corner[0]) % 4 else m.Union(node, c)
    assert tree_solid(node, 1e-3).volume() > 0


def test_shared_subtrees_are_meshed_once():
    s = PRIMITIVES["sphere"]
    node = s
    for _ in range(200):
        node = m.Union(node, node)  # 2^200 leaves as a tree, 201 nodes as a graph
    assert abs(tree_solid(node, 1e-3).volume() - tree_solid(s, 1e-3).volume()) < 1e-9


def test_bad_geometry_names_the_part():
    flat = m.LexSolid(L_SHAPE, (1, 0, 0))  # the vector lies in the curve's plane
    with pytest.raises(SceneError) as ex:
        part_solid(_part(flat, "bracket"), 1e-3)
    assert ex.value.entity == "bracket"
    off = m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -1.0), (0, 0, 0), start=(2, 0, 0), end=(0, 1, 0))
    with pytest.raises(SceneError):
        part_solid(_part(m.LexSolid(off, (0, 0, 1)), "q"), 1e-3)


# ----------------------------------------------------------------------------------- independence


def test_imports_only_the_model_and_the_errors_of_sp():
    allowed = {"sp.errors", "sp.model", "sp.oracle_measure", "sp.oracle_solids"}
    for module in ("oracle.py", "oracle_measure.py", "oracle_solids.py"):
        tree = ast.parse((ROOT / "sp" / module).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = "sp" + ("." + base if base else "")
                    names = [base] if node.module else [f"sp.{a.name}" for a in node.names]
                else:
                    names = [base]
            else:
                continue
            for name in names:
                if name == "sp" or name.startswith(("sp.", "planners")):
                    assert name in allowed, (module, name)
                    assert not name.startswith(("sp.world", "sp.mesh", "planners")), (module, name)
