"""Open and self-intersecting meshes (issue 19, item 4): accepted as surfaces with a warning.

Collisions use the surface's triangles (FCL); the volume comes from a stated approximation (the
union of overlapping shells, a copy with its holes capped, or the convex hull), which ``sp info``
names per part; principal axes and envelopes come from the triangles. The scenes are written with
trimesh at test time: an open box (no lid) with a peg standing on its bottom inside it.
"""

from __future__ import annotations

import json
import math
import logging

import numpy as np
import pytest

from sp import geometry as g
from sp.errors import SceneError
from sp.formats import load
from sp.formats import meshdir
from conftest import run_main  # noqa: E402

import trimesh  # noqa: E402  (a hard dependency: imported, never skipped)


def box(lo, hi, size=None) -> "trimesh.Trimesh":
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    if size is not None:
        v, f = trimesh.remesh.subdivide_to_size(m.vertices, m.faces, size)
        m = trimesh.Trimesh(v, f)
    return m


def open_box(lo=(0, 0, 0), hi=(1, 1, 1), size=0.25) -> "trimesh.Trimesh":
    """A box without its top (+z) face: an open surface, wound outward."""
    b = box(lo, hi, size)
    keep = [i for i, n in enumerate(b.face_normals) if n[2] < 0.5]
    cup = trimesh.Trimesh(b.vertices, b.faces[keep])
    cup.remove_unreferenced_vertices()
    assert not cup.is_watertight
    return cup


@pytest.fixture
def cup_and_peg(tmp_path):
    """An open box 1 x 1 x 1 and a peg 0.4 x 0.4 x 1.2 standing on its bottom (touching it), sticking
    out of the open top."""
    folder = tmp_path / "cup_peg"
    folder.mkdir()
    open_box().export(str(folder / "cup.stl"))
    box((0.3, 0.3, 0.0), (0.7, 0.7, 1.2)).export(str(folder / "peg.stl"))
    return folder




# ------------------------------------------------------------------------------------ reading


def test_open_mesh_is_read_as_a_surface_with_a_warning(cup_and_peg, caplog):
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = load(cup_and_peg)
    cup = asm.part("cup").mesh
    assert not cup.closed and asm.part("peg").mesh.closed
    msgs = [r.getMessage() for r in caplog.records if "cup.stl" in r.getMessage()]
    assert len(msgs) == 1
    assert "not closed and could not be repaired (16 open edges" in msgs[0]
    assert "read as a surface" in msgs[0] and "a copy with its 1 hole capped" in msgs[0]
    # the triangles are kept as given (no face added), wound outward
    m = trimesh.Trimesh(cup.vertices, cup.faces, process=False)
    assert len(cup.faces) == len(open_box().faces) and m.is_winding_consistent
    assert np.all(m.face_normals[m.triangles_center[:, 2] < 1e-9] @ [0, 0, 1] < -0.99)  # bottom: -z


def test_repair_itself_stays_strict():
    cup = open_box()
    with pytest.raises(SceneError, match=r"not closed and could not be repaired \(16 open edges"):
        meshdir.repair(cup.vertices, cup.faces, "cup")
    v, f, closed = meshdir.repair_mesh(cup.vertices, cup.faces, "cup")
    assert not closed and len(f) == len(cup.faces)


def test_inward_wound_open_mesh_is_turned_outward():
    cup = open_box()
    v, f, closed = meshdir.repair_mesh(cup.vertices, cup.faces[:, ::-1], "cup")
    m = trimesh.Trimesh(v, f, process=False)
    bottom = m.triangles_center[:, 2] < 1e-9
    assert not closed and np.all(m.face_normals[bottom] @ [0, 0, 1] < -0.99)


# ------------------------------------------------------------------------------------ sp info


def test_info_names_the_approximation_per_part(cup_and_peg, capsys):
    code, out, _err = run_main(capsys, "info", cup_and_peg, "--json")
    assert code == 0
    doc = json.loads(out)
    parts = {p["name"]: p for p in doc["parts"]}
    assert parts["cup"]["surface"] is True and parts["peg"]["surface"] is False
    assert parts["cup"]["volume_from"] == "a copy with its 1 hole capped"
    assert parts["peg"]["volume_from"] == "the closed mesh"
    assert parts["cup"]["volume"] == pytest.approx(1.0, rel=1e-9)      # the box, lid capped
    assert parts["peg"]["volume"] == pytest.approx(0.4 * 0.4 * 1.2, rel=1e-6)
    assert parts["cup"]["envelope"] == {"min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]}
    assert doc["overlaps"] == []  # touching is not overlapping


def test_hull_where_the_holes_are_not_simple_loops():
    """An open box with a fin on one of its edges (an edge of three faces): its holes cannot be
    capped, so the volume comes from the convex hull."""
    from sp.mesh import approximate_solid
    cup = open_box(size=None)
    e = cup.edges_unique[np.argmax(cup.edges_unique_length)]
    v = np.vstack([cup.vertices, [[-0.5, -0.5, 0.5]]])
    f = np.vstack([cup.faces, [[e[0], e[1], len(v) - 1]]])
    vv, ff, closed = meshdir.repair_mesh(v, f, "fin")
    assert not closed
    man, how = approximate_solid(vv, ff)
    assert how == "its convex hull"
    assert man.volume() == pytest.approx(trimesh.Trimesh(v, f).convex_hull.volume, rel=1e-9)


def test_flat_sheet_has_volume_zero_and_says_so(tmp_path):
    from sp.info import scene_info
    sheet = box((0, 0, 0), (1, 1, 1), 0.5)
    keep = [i for i, n in enumerate(sheet.face_normals) if n[2] < -0.5]  # the bottom face alone
    trimesh.Trimesh(sheet.vertices, sheet.faces[keep]).export(str(tmp_path / "sheet.stl"))
    info = scene_info(load(tmp_path / "sheet.stl"))
    (p,) = info["parts"]
    assert p["surface"] and p["volume"] == 0.0 and p["volume_from"] == "nothing (a flat surface: volume 0)"


def test_overlapping_shells_are_a_self_intersecting_surface(tmp_path, caplog):
    a = box((0, 0, 0), (1, 1, 1))
    b = box((0.5, 0, 0), (1.5, 1, 1))
    trimesh.util.concatenate([a, b]).export(str(tmp_path / "two.stl"))
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = load(tmp_path / "two.stl")
    assert any("self-intersecting" in r.getMessage() for r in caplog.records)
    from sp.info import scene_info
    (p,) = scene_info(asm)["parts"]
    assert p["surface"] and p["volume_from"] == "the union of its 2 overlapping shells"
    assert p["volume"] == pytest.approx(1.5, rel=1e-9)  # not the sum, 2.0


# ------------------------------------------------------------------------------------ collision


def test_collisions_use_the_open_surface(cup_and_peg):
    """The peg stands on the cup's bottom (touching, valid); it can leave upward through the open
    top, and a move sideways or down meets the cup's walls or bottom."""
    from sp.world import World
    asm = load(cup_and_peg)
    w = World(asm)
    assert w.overlapping_pairs() == [] and w.allowances == {}
    assert w.is_valid("peg", g.IDENTITY)
    assert w.is_valid("peg", g.pose((0, 0, 0.5)))
    assert w.check_motion("peg", g.IDENTITY, g.pose((0, 0, 1.5))).valid
    for d in ((0.35, 0, 0), (0, -0.35, 0), (0, 0, -0.05)):
        assert not w.is_valid("peg", g.pose(d)), d
    assert not w.check_motion("peg", g.IDENTITY, g.pose((1.5, 0, 0))).valid


def test_open_surface_is_not_eroded_and_closed_shells_are():
    """An open surface keeps its triangles where they are (it has no inside to shrink toward); a
    closed part is eroded; erosion never gives NaN."""
    from sp import model as m
    from sp.mesh import part_mesh
    cup = open_box()
    v, f, closed = meshdir.repair_mesh(cup.vertices, cup.faces, "cup")
    part = m.Part("cup", mesh=m.MeshData(v, f, closed=closed))
    eroded = part_mesh(part, erosion=0.01)
    assert np.array_equal(np.asarray(eroded.vertices), v)
    peg = box((0, 0, 0), (1, 1, 1), 0.5)
    pv, pf, pclosed = meshdir.repair_mesh(peg.vertices, peg.faces, "peg")
    pe = part_mesh(m.Part("peg", mesh=m.MeshData(pv, pf, closed=pclosed)), erosion=0.01)
    assert np.all(np.isfinite(pe.vertices)) and pe.volume < 1.0


def test_shrink_along_normals_is_sane_on_surfaces():
    """No NaN: vertices of zero-area faces and of faces whose normals cancel (a sheet given from
    both sides) stay; a boundary vertex of an open sheet moves by exactly d along its normal."""
    from sp.mesh import shrink_along_normals
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [5, 5, 5], [5, 5, 5]], float)
    sheet = np.array([[0, 1, 2], [1, 3, 2]])
    out = shrink_along_normals(v, sheet, 0.1)
    assert np.allclose(out[:4], v[:4] - [0, 0, 0.1]) and np.allclose(out[4:], v[4:])
    both = np.vstack([sheet, sheet[:, ::-1]])
    assert np.array_equal(shrink_along_normals(v, both, 0.1), v)
    degenerate = np.vstack([sheet, [[4, 5, 4]]])  # a zero-area face
    out = shrink_along_normals(v, degenerate, 0.1)
    assert np.all(np.isfinite(out)) and np.allclose(out[4:], v[4:])
    assert np.array_equal(shrink_along_normals(v, sheet, 0.0), v)


def test_mesh_erosion_moves_every_face_in_by_d():
    """The mitred offset: a box's and a cylinder's faces all move in by d (vertices at edges and
    corners move by d / cos(phi / 2) and d * sqrt(3)), also where a face is cut into many
    triangles; a knife edge sharper than the mitre limit is not mitred along its bisector."""
    import trimesh
    from sp.mesh import shrink_along_normals
    from sp.mesh.surfaces import MITRE_LIMIT
    d = 0.01
    b = trimesh.creation.box((1.0, 2.0, 3.0))
    for mesh in (b, b.subdivide().subdivide()):
        out = shrink_along_normals(mesh.vertices, mesh.faces, d)
        assert np.allclose(out.min(axis=0), mesh.vertices.min(axis=0) + d, atol=1e-12)
        assert np.allclose(out.max(axis=0), mesh.vertices.max(axis=0) - d, atol=1e-12)
    c = trimesh.creation.cylinder(radius=0.5, height=1.0, sections=48)
    out = shrink_along_normals(c.vertices, c.faces, d)
    rim = (np.abs(c.vertices[:, 2]) > 0.49) & (np.hypot(c.vertices[:, 0], c.vertices[:, 1]) > 0.4)
    # the 48-gon's sides move in by d: its corners by d / cos(pi / 48)
    assert np.allclose(np.hypot(out[rim, 0], out[rim, 1]), 0.5 - d / math.cos(math.pi / 48), rtol=0, atol=1e-9)
    assert np.allclose(np.abs(out[rim, 2]), 0.5 - d, atol=1e-12)
    # a thin wedge (10 degrees): its edge's mitre (1 / sin 5 deg = 11.5) is over the limit
    h = math.tan(math.radians(5.0))
    v = np.array([[0, 0, 0], [0, 1, 0], [1, 0, h], [1, 1, h], [1, 0, -h], [1, 1, -h]], float)
    f = np.array([[0, 2, 1], [1, 2, 3], [0, 1, 4], [1, 5, 4], [2, 4, 3], [3, 4, 5], [0, 4, 2], [1, 3, 5]])
    wedge = trimesh.Trimesh(v, f, process=False)
    wedge.fix_normals()
    out = shrink_along_normals(wedge.vertices, wedge.faces, d)
    moved = np.linalg.norm(out - wedge.vertices, axis=1)
    assert np.all(moved <= MITRE_LIMIT * d + 1e-12)
    assert moved[0] == pytest.approx(d) and out[0, 1] == pytest.approx(d)   # by its end face only
    # at 40 degrees (a mitre of 1 / sin 20 deg = 2.9) the edge is mitred
    h = math.tan(math.radians(20.0))
    v[2:, 2] = [h, h, -h, -h]
    out = shrink_along_normals(v, wedge.faces, d)
    assert out[0, 0] == pytest.approx(d / math.sin(math.radians(20.0)), rel=1e-6)


# ------------------------------------------------------------------------------------ sp plan / check


def test_plan_and_check_a_cap_over_a_peg(tmp_path, capsys):
    """The open box upside down over a peg whose top touches the inside of the cap's top: the
    contact is not an overlap, and the plan lifts the cap off (or pulls the peg out below)."""
    folder = tmp_path / "cap_peg"
    folder.mkdir()
    cap = open_box()
    cap.apply_transform(trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0], point=[0.5, 0.5, 0.5]))
    assert np.allclose(cap.bounds, [[0, 0, 0], [1, 1, 1]])
    cap.export(str(folder / "cap.stl"))
    box((0.3, 0.3, -0.5), (0.7, 0.7, 1.0)).export(str(folder / "peg.stl"))
    out = tmp_path / "cap_peg.plan.json"
    code, _o, err = run_main(capsys, "plan", folder, "-o", out)
    assert code == 0, err
    plan = json.loads(out.read_text())
    assert plan["complete"] and plan["unresolved"] == []
    first = plan["steps"][0]
    assert (first["part"], first["approach"]) in (("cap", pytest.approx([0, 0, 1])),
                                                  ("peg", pytest.approx([0, 0, -1])))
    code, _o, err = run_main(capsys, "check", folder, out)
    assert code == 0, err


def test_plan_and_check_an_open_mesh_pair(cup_and_peg, tmp_path, capsys, caplog):
    out = tmp_path / "cup_peg.plan.json"
    with caplog.at_level(logging.WARNING, logger="sp"):
        code, _o, err = run_main(capsys, "plan", cup_and_peg, "-o", out)
    assert code == 0, err
    assert any("read as a surface" in r.getMessage() for r in caplog.records)
    plan = json.loads(out.read_text())
    first = plan["steps"][0]
    assert plan["complete"] and first["part"] == "peg" and first["action"] == "remove"
    assert first["approach"] == pytest.approx([0.0, 0.0, 1.0])  # the only way out is the open top
    code, _o, err = run_main(capsys, "check", cup_and_peg, out)
    assert code == 0, err
