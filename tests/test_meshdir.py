"""Mesh assemblies (sp.formats.meshdir): mesh folders, manifests, repair and rejection of bad meshes,
the ATA importer, and parts that overlap as assembled (the world's pairwise allowance).

The ATA tests read ``../shared/data/ata-rotational``; they skip only where ``../shared`` itself is
absent (a missing data folder inside it fails).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sp import geometry as g
from sp.errors import SceneError
from sp.formats import load
from sp.formats import meshdir

import trimesh

from conftest import needs_shared

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "ata-rotational"
needs_ata = needs_shared  # skipped only where ../shared is absent; a missing ATA folder fails


def cube(lo, hi) -> "trimesh.Trimesh":
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def write(mesh, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(str(path))
    return path


# ------------------------------------------------------------------------------------ folders


def test_folder_one_part_per_mesh_named_by_stem(tmp_path):
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "base.stl")
    write(cube((1, 0, 0), (2, 1, 1)), tmp_path / "lid.obj")
    write(cube((0, 1, 0), (1, 2, 1)), tmp_path / "cap.ply")
    asm = load(tmp_path)
    assert asm.names == ("base", "cap", "lid")
    lid = asm.part("lid").mesh
    assert np.allclose(lid.vertices.min(axis=0), [1, 0, 0]) and np.allclose(lid.vertices.max(axis=0), [2, 1, 1])
    assert asm.part("cap").mesh.source.endswith("cap.ply")


def test_glb_scene_one_part_per_node(tmp_path):
    scene = trimesh.Scene()
    scene.add_geometry(cube((0, 0, 0), (1, 1, 1)), node_name="a", geom_name="a")
    scene.add_geometry(cube((2, 0, 0), (3, 1, 1)), node_name="b", geom_name="b")
    path = tmp_path / "two.glb"
    path.write_bytes(scene.export(file_type="glb"))
    asm = load(path)
    assert set(asm.names) == {"a", "b"}
    assert np.allclose(asm.part("b").mesh.vertices.min(axis=0), [2, 0, 0], atol=1e-6)


def test_empty_folder_is_an_error(tmp_path):
    with pytest.raises(SceneError, match="no mesh file"):
        load(tmp_path)


def test_two_files_with_one_stem_is_an_error(tmp_path):
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "a.stl")
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "a.obj")
    with pytest.raises(SceneError, match="two mesh files give part 'a'"):
        load(tmp_path)


# ------------------------------------------------------------------------------------ manifests


def test_toml_manifest_poses_scale_attributes(tmp_path):
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "m" / "unit.stl")
    (tmp_path / "scene.toml").write_text("""
units = "mm"
[[parts]]
name = "turned"
mesh = "m/unit.stl"
translation = [10.0, 0.0, 0.0]
euler_xyz = [0.0, 0.0, 1.5707963267948966]
attributes = ["fastener", "tool(socket_10)", "mass(0.2)"]

[[parts]]
name = "quat"
mesh = "m/unit.stl"
quaternion = [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]

[[parts]]
mesh = "m/unit.stl"
pose = [0, 5, 0, 1, 0, 0, 0]
scale = 2.0
""")
    asm = load(tmp_path)  # a folder with a scene.toml reads the manifest
    assert asm.names == ("turned", "quat", "unit") and asm.units == "mm"
    v = asm.part("turned").mesh.vertices
    # a quarter turn about z takes x in [0, 1] to y in [0, 1] and y to -x; then +10 in x
    assert np.allclose(v.min(axis=0), [9, 0, 0], atol=1e-9) and np.allclose(v.max(axis=0), [10, 1, 1], atol=1e-9)
    v = asm.part("quat").mesh.vertices
    assert np.allclose(v.min(axis=0), [0, -1, 0], atol=1e-9) and np.allclose(v.max(axis=0), [1, 0, 1], atol=1e-9)
    v = asm.part("unit").mesh.vertices
    assert np.allclose(v.min(axis=0), [0, 5, 0]) and np.allclose(v.max(axis=0), [2, 7, 2])
    attrs = [str(a) for a in asm.part("turned").attributes]
    assert attrs == ["fastener", "tool(socket_10)", "mass(0.2)"]
    assert asm.part("turned").attribute("mass").args == (0.2,)


def test_json_manifest_and_write_manifest_round_trip(tmp_path):
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "a.stl")
    doc = {"parts": [{"name": "a", "mesh": "a.stl", "translation": [1, 2, 3]}]}
    (tmp_path / "scene.json").write_text(json.dumps(doc))
    a = load(tmp_path / "scene.json")
    out = meshdir.write_manifest(tmp_path / "copy" / "scene.toml",
                                 [{"name": "a", "mesh": str(tmp_path / "a.stl"), "translation": [1, 2, 3],
                                   "attributes": ["fragile"]}], units="cm")
    b = load(out)
    assert np.allclose(a.part("a").mesh.vertices, b.part("a").mesh.vertices)
    assert b.units == "cm" and str(b.part("a").attributes[0]) == "fragile"


@pytest.mark.parametrize("body, message", [
    ('[[parts]]\nmesh = "a.stl"\ncolour = "red"\n', "unknown key"),
    ('[[parts]]\nname = "x"\n', "'mesh'"),
    ('[[parts]]\nmesh = "nope.stl"\n', "not found"),
    ('[[parts]]\nmesh = "a.stl"\ntranslation = [1, 2]\n', "'translation' must be 3"),
    ('[[parts]]\nmesh = "a.stl"\npose = [0, 0, 0, 0, 0, 0, 0]\n', "quaternion is zero"),
    ('[[parts]]\nmesh = "a.stl"\neuler_xyz = [0, 0, 0]\nquaternion = [1, 0, 0, 0]\n', "not both"),
    ('[[parts]]\nmesh = "a.stl"\n[[parts]]\nmesh = "a.stl"\n', "used twice"),
    ('units = "furlong"\n[[parts]]\nmesh = "a.stl"\n', "unknown unit"),
    ('parts = [\n', "bad TOML"),
])
def test_manifest_errors_name_the_file(tmp_path, body, message):
    write(cube((0, 0, 0), (1, 1, 1)), tmp_path / "a.stl")
    path = tmp_path / "scene.toml"
    path.write_text(body)
    with pytest.raises(SceneError, match=message) as e:
        load(path)
    assert str(path) in str(e.value)


# ------------------------------------------------------------------------------------ repair


def test_unmerged_and_inside_out_cube_is_repaired(tmp_path):
    c = cube((0, 0, 0), (1, 1, 1))
    tri = np.asarray(c.vertices)[np.asarray(c.faces)]  # every face with its own three vertices
    faces = np.arange(len(tri) * 3).reshape(-1, 3)[:, ::-1]  # and every face turned inward
    v, f = meshdir.repair(tri.reshape(-1, 3), faces, "cube")
    m = trimesh.Trimesh(v, f, process=False)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume == pytest.approx(1.0)


def test_small_hole_is_filled(tmp_path):
    c = cube((0, 0, 0), (1, 1, 1))
    v, f = meshdir.repair(np.asarray(c.vertices), np.asarray(c.faces)[1:], "holed")  # one triangle gone
    m = trimesh.Trimesh(v, f, process=False)
    assert m.is_watertight and m.volume == pytest.approx(1.0)


def test_sliver_glued_to_a_body_is_dropped():
    """A flat tetrahedron sharing an edge with a cube makes that edge non-manifold (the ATA
    puzzle mobius_light has four); it is dropped and the cube kept."""
    c = cube((0, 0, 0), (1, 1, 1))
    v = np.asarray(c.vertices)
    f = np.asarray(c.faces)
    a, b = f[0][0], f[0][1]
    extra = np.array([v[a] + [0, 0, 0], v[b], v[a] + [0.01, 0.01, -0.001], v[a] + [0.005, 0.02, -0.002]])
    n = len(v)
    tet = np.array([[a, b, n + 2], [a, n + 2, n + 3], [b, n + 3, n + 2], [a, n + 3, b]])
    vv = np.vstack([v, extra])
    vv, ff = meshdir.repair(vv, np.vstack([f, tet]), "sliver")
    m = trimesh.Trimesh(vv, ff, process=False)
    assert m.is_watertight and m.volume == pytest.approx(1.0, rel=1e-6)


def test_open_surface_is_read_as_a_surface_with_a_warning(tmp_path, caplog):
    """An open mesh is accepted with a warning that names the file (tests/test_open_mesh.py has the
    rest); repair() itself stays strict."""
    import logging
    c = cube((0, 0, 0), (1, 1, 1))
    keep = [i for i, n in enumerate(c.face_normals) if n[2] < 0.5 and n[0] < 0.5]  # two faces of the box gone
    path = tmp_path / "open.stl"
    trimesh.Trimesh(c.vertices, c.faces[keep], process=False).export(str(path))
    with caplog.at_level(logging.WARNING, logger="sp"):
        mesh = load(path).part("open").mesh
    assert not mesh.closed and len(mesh.faces) == len(keep)
    (msg,) = [r.getMessage() for r in caplog.records if "open.stl" in r.getMessage()]
    assert "not closed and could not be repaired" in msg and "read as a surface" in msg
    with pytest.raises(SceneError, match="not closed and could not be repaired") as e:
        meshdir.repair(mesh.vertices, mesh.faces, str(path))
    assert "open.stl" in str(e.value)


def test_flat_mesh_is_rejected(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    f = np.array([[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]])
    with pytest.raises(SceneError, match="no volume|not closed"):
        meshdir.repair(v, f, "flat")


def test_unreadable_file_is_rejected(tmp_path):
    path = tmp_path / "junk.stl"
    path.write_bytes(b"solid junk\nthis is not an stl\n")
    with pytest.raises(SceneError) as e:
        load(path)
    assert "junk.stl" in str(e.value)


# ------------------------------------------------------------------------------------ overlap as assembled


def test_overlap_as_assembled_allows_motions_that_do_not_deepen_it(tmp_path):
    """A block b that overlaps block a by 0.01 as assembled (a tolerance of 0.001), its face inside
    a's face: the world gives the pair an allowance, so the assembled pose is valid, sliding along the
    overlap and pulling apart are valid; pushing further in is valid within the plan's margin (the
    larger of the tolerance and ALLOWANCE_MARGIN of the overlap) and not beyond it."""
    from sp.world import ALLOWANCE_MARGIN, World
    # finely triangulated blocks, edges that do not line up
    for name, lo, hi in (("a", (0, 0, 0), (1, 1, 1)), ("b", (0.99, 0.2, 0.2), (2, 0.8, 0.8))):
        v, f = trimesh.remesh.subdivide_to_size(cube(lo, hi).vertices, cube(lo, hi).faces, 0.05)
        write(trimesh.Trimesh(v, f), tmp_path / f"{name}.stl")
    asm = load(tmp_path)
    w = World(asm, tolerance=1e-3)
    assert ("a", "b") in w.allowances and w.allowances[("a", "b")] >= 0.01
    allowance = w.allowances[("a", "b")]
    assert w.is_valid("b", g.IDENTITY)
    assert w.is_valid("b", g.pose((0, 0.1, 0))) and w.is_valid("b", g.pose((0, -0.1, 0.1)))  # sliding
    assert w.is_valid("b", g.pose((0.05, 0, 0)))                                              # apart
    margin = max(1e-3, ALLOWANCE_MARGIN * allowance)
    assert w.is_valid("b", g.pose((-(allowance - 0.01) - 0.5 * margin, 0, 0)))         # within the margin
    assert not w.is_valid("b", g.pose((-(allowance - 0.01) - margin - 2e-3, 0, 0)))    # deeper
    assert w.check_motion("b", g.IDENTITY, g.pose((0, 0.1, 0.1))).valid
    assert not w.check_motion("b", g.IDENTITY, g.pose((-0.05, 0.1, 0))).valid
    # without the allowance the assembled pose itself is invalid (the planners report it)
    w0 = World(asm, tolerance=1e-3, allow_initial_overlap=False)
    assert not w0.is_valid("b", g.IDENTITY)


# ------------------------------------------------------------------------------------ the ATA importer


@needs_ata
def test_import_ata_writes_a_manifest_that_points_at_the_data(tmp_path):
    man = meshdir.import_ata(DATA / "general" / "11019", tmp_path)
    assert man == tmp_path / "scene.toml"
    text = man.read_text()
    # the importer writes the data's real path (a link to the shared folder is resolved)
    assert str((DATA / "general" / "11019" / "1.obj").resolve()) in text
    assert not list(tmp_path.glob("*.obj"))  # the meshes are not copied
    asm = load(man)
    assert asm.names == ("1", "0")  # the moving part first
    props = json.loads((DATA / "general" / "11019" / "properties.json").read_text())
    raw = trimesh.load(str(DATA / "general" / "11019" / "1.obj"), force="mesh")
    assert np.allclose(asm.part("1").mesh.vertices.min(axis=0),
                       np.asarray(raw.vertices).min(axis=0) + props["q2_start"][:3], atol=1e-9)


@needs_ata
def test_import_ata_rotated_pose_uses_tr_rrt_roll_pitch_yaw(tmp_path):
    """puzzle/az places 1.obj with a rotation: the vertices are R p + t with R from tr-rrt's
    roll-pitch-yaw (spatialmath's SE3.RPY(order="xyz"): R = Rx(c) Ry(b) Rz(a), scipy's 'zyx';
    tests/test_anchor_folders.py shows that this reading fits and the x-y-z Euler one does not)."""
    from scipy.spatial.transform import Rotation
    asm = load(meshdir.import_ata(DATA / "puzzle" / "az", tmp_path))
    props = json.loads((DATA / "puzzle" / "az" / "properties.json").read_text())
    q = props["q2_start"]
    R = Rotation.from_euler("zyx", q[3:]).as_matrix()
    v0 = np.asarray(meshdir.load_mesh(DATA / "puzzle" / "az" / "1.obj").vertices)
    assert np.allclose(asm.part("1").mesh.vertices, v0 @ R.T + q[:3], atol=1e-9)


@needs_ata
@pytest.mark.parametrize("problem", ["general/06397", "general/07631", "puzzle/doublealpha"])
def test_ata_overlapping_pairs_start_valid_and_cannot_deepen(tmp_path, problem):
    """These assemblies overlap as assembled (06397 and 07631 by about 5e-4 and 3e-4, doublealpha by
    about 0.04): the world's pairwise allowance makes the assembled pose valid; a push of the moving
    part into the fixed one, along the direction that separates it least, by a little more than the
    allowance, is not."""
    from sp.world import World
    asm = load(meshdir.import_ata(DATA / problem, tmp_path))
    w = World(asm)
    assert ("1", "0") in w.allowances or ("0", "1") in w.allowances
    allowance = max(w.allowances.values())
    assert w.is_valid("1", g.IDENTITY)
    c = w.part_box("1").center - w.part_box("0").center
    pushed = [g.pose(-s * (allowance + 4 * w.tolerance) * g.unit(d)) for d in np.eye(3) for s in (1, -1)
              if s * float(np.dot(d, c)) > 0] + [g.pose(-(allowance + 4 * w.tolerance) * g.unit(c))]
    assert any(not w.is_valid("1", p) for p in pushed)


@needs_ata
def test_ata_az_placed_by_its_convention_does_not_overlap(tmp_path):
    """puzzle/az, placed with tr-rrt's roll-pitch-yaw, does not overlap as assembled (it did, by
    about 0.02, when read as x-y-z Euler angles): its assembled pose is valid without an allowance,
    and a straight pull is blocked by the other part, not refused at the start."""
    from planners.straight import StraightPlanner
    from sp.query import RemovalQuery, Status
    from sp.world import World
    asm = load(meshdir.import_ata(DATA / "puzzle" / "az", tmp_path))
    w = World(asm)
    assert w.overlapping_pairs() == [] and w.allowances == {}
    assert w.is_valid("1", g.IDENTITY)
    r = StraightPlanner().plan(RemovalQuery("1", w, (np.array([0.0, 0.0, 1.0]),)))
    assert r.status is Status.BLOCKED and r.blockers == {"0"}
