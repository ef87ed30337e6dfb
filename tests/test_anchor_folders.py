"""The anchors' data sets, read as they are (issue 18, item 6): an Assemble-Them-All folder
(``0.obj``, ``1.obj``, ``properties.json``; or ``translation.json``) or an ASAP folder
(``config.json`` with ``final_state``) is placed by its own pose file, without an import step.

The tests on the real data read ``../shared/data`` and skip only where that folder is absent (a
fresh clone); a file missing inside it is a failure. The layout tests write small folders with
trimesh at test time.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest

from sp.errors import SceneError
from sp.formats import load
from sp.formats import meshdir
from conftest import run_main  # noqa: E402

import trimesh  # noqa: E402  (a hard dependency: imported, never skipped)

SHARED = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
needs_data = pytest.mark.skipif(not SHARED.is_dir(), reason=f"the shared data folder is not at {SHARED}")
BEAM = SHARED / "asap-beam"
ATA = SHARED / "ata-rotational"
CHAIN = "straight,follow,axis-path,hinge,ompl-se3"




def rot(axis: str, t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def raw_vertices(path: Path) -> np.ndarray:
    """The mesh file's vertices as the readers see them before placing (repaired, not posed)."""
    return np.asarray(meshdir.load_mesh(path).vertices)


def overlap_fraction(a, b) -> float:
    """The volume two closed meshes share, as a fraction of the smaller one's."""
    from sp.mesh import manifold_of
    ma, _ = manifold_of(a.vertices, a.faces)
    mb, _ = manifold_of(b.vertices, b.faces)
    return float((ma ^ mb).volume()) / min(float(ma.volume()), float(mb.volume()))


# ------------------------------------------------------------------------------------ ASAP


@needs_data
def test_asap_beam_is_placed_at_final_state(caplog):
    """Each part is R p + t with R from extrinsic x-y-z Euler angles (ASAP's scipy
    ``from_euler("xyz")``: R = Rz Ry Rx), the parts in config.json's order."""
    with caplog.at_level(logging.INFO, logger="sp"):
        asm = load(BEAM)
    assert any("read as an ASAP folder" in r.getMessage() for r in caplog.records)
    cfg = json.loads((BEAM / "config.json").read_text())
    assert asm.names == tuple(cfg)
    for name, entry in cfg.items():
        x, y, z, a, b, c = entry["final_state"]
        R = rot("z", c) @ rot("y", b) @ rot("x", a)
        want = raw_vertices(BEAM / f"{name}.obj") @ R.T + [x, y, z]
        mesh = asm.part(name).mesh
        assert np.allclose(mesh.vertices, want, atol=1e-9)
        assert mesh.placement == "'final_state' of config.json (ASAP)"


@needs_data
def test_asap_beam_parts_do_not_overlap_once_placed():
    """At final_state no two parts overlap (the World finds no pair); at the OBJ files' identity
    poses they all overlap grossly (how the folder read before)."""
    from sp.world import World
    asm = load(BEAM)
    w = World(asm)
    assert w.overlapping_pairs() == [] and w.allowances == {}
    raw = [meshdir.load_mesh(BEAM / f"{n}.obj") for n in asm.names]
    assert max(overlap_fraction(raw[i], raw[j]) for i in range(5) for j in range(i + 1, 5)) > 0.5


@needs_data
def test_sp_plan_asap_beam_as_it_is(tmp_path, capsys):
    out = tmp_path / "beam.json"
    code, _o, err = run_main(capsys, "plan", BEAM, "-o", out)
    assert code == 0, err
    plan = json.loads(out.read_text())
    assert plan["complete"] and plan["unresolved"] == []
    assert sorted(s["part"] for s in plan["steps"]) == ["0", "1", "2", "3", "6"]
    assert plan["steps"][-1]["part"] == "6"  # the base goes last
    code, _o, err = run_main(capsys, "check", BEAM, out)
    assert code == 0, err


# ------------------------------------------------------------------------------------ ATA


@needs_data
def test_ata_folder_is_placed_by_properties_json():
    folder = ATA / "general" / "11019"
    asm = load(folder)
    assert asm.names == ("1", "0")  # the moving part first
    props = json.loads((folder / "properties.json").read_text())
    for name, key in (("1", "q2_start"), ("0", "q1")):
        want = raw_vertices(folder / f"{name}.obj") + props[key][:3]  # no rotation in 11019
        assert np.allclose(asm.part(name).mesh.vertices, want, atol=1e-9)
        assert asm.part(name).mesh.placement == f"'{key}' of properties.json (Assemble-Them-All)"


@needs_data
def test_ata_rotation_is_tr_rrt_roll_pitch_yaw():
    """puzzle/az is the one assembly whose pose rotates. tr-rrt (where the files come from) places
    it with spatialmath's ``SE3.RPY(q[3:], order="xyz")``: R = Rx(c) Ry(b) Rz(a). Read that way the
    two parts share 0.00 % of their volume; read as extrinsic x-y-z Euler angles (R = Rz(c) Ry(b)
    Rx(a), the data README's wording) 1.obj has 4.4 % of its volume inside 0.obj."""
    from sp import model as m
    folder = ATA / "puzzle" / "az"
    asm = load(folder)
    q = json.loads((folder / "properties.json").read_text())["q2_start"]
    a, b, c = q[3:]
    v1 = raw_vertices(folder / "1.obj")
    rpy = rot("x", c) @ rot("y", b) @ rot("z", a)
    assert np.allclose(asm.part("1").mesh.vertices, v1 @ rpy.T + q[:3], atol=1e-9)
    fixed, moving = asm.part("0").mesh, asm.part("1").mesh
    assert overlap_fraction(fixed, moving) < 1e-4
    euler = rot("z", c) @ rot("y", b) @ rot("x", a)
    other = m.MeshData(v1 @ euler.T + q[:3], moving.faces)
    assert overlap_fraction(fixed, other) > 0.02


@needs_data
@pytest.mark.parametrize("problem", sorted(f"{p.parent.name}/{p.name}" for p in ATA.glob("*/*"))
                         if ATA.is_dir() else ["general/11019"])
def test_ata_parts_do_not_overlap_grossly_once_placed(problem):
    """Placed by properties.json, the two parts share at most 2 % of the smaller one's volume (the
    data README names doublealpha as overlapping as assembled: 1.4 %; the others are under 0.01 %)."""
    asm = load(ATA / problem)
    frac = overlap_fraction(asm.part("0").mesh, asm.part("1").mesh)
    assert frac < (0.02 if problem == "puzzle/doublealpha" else 1e-4)


@needs_data
def test_sp_plan_ata_11019_as_it_is(tmp_path, capsys):
    out = tmp_path / "11019.json"
    folder = ATA / "general" / "11019"
    code, _o, err = run_main(capsys, "plan", folder, "--planner", CHAIN, "-o", out)
    assert code == 0, err
    plan = json.loads(out.read_text())
    assert plan["complete"] and [s["part"] for s in plan["steps"]] == ["1", "0"]
    code, _o, err = run_main(capsys, "check", folder, out)
    assert code == 0, err


@needs_data
@pytest.mark.parametrize("problem", ["general/11019", "puzzle/az"])
def test_import_ata_tool_gives_the_same_scene_as_the_folder(problem, tmp_path):
    """tools/import_ata.py still writes a manifest, which reads as the folder does."""
    import subprocess
    import sys
    repo = Path(__file__).resolve().parent.parent
    r = subprocess.run([sys.executable, str(repo / "tools" / "import_ata.py"), str(ATA / problem),
                        "-o", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()) == tmp_path / "scene.toml"
    a, b = load(tmp_path / "scene.toml"), load(ATA / problem)
    assert a.names == b.names
    for n in a.names:
        assert np.allclose(a.part(n).mesh.vertices, b.part(n).mesh.vertices, atol=1e-12)


# ------------------------------------------------------------------------------------ layouts


def cube(lo, hi) -> "trimesh.Trimesh":
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def unit_cubes(folder: Path, names) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for n in names:
        cube((0, 0, 0), (1, 1, 1)).export(str(folder / f"{n}.obj"))


def test_translation_json_places_parts_in_numeric_order(tmp_path):
    unit_cubes(tmp_path, ["0", "2", "10"])
    doc = {"10": [4, 0, 0], "0": [0, 0, 0], "2": [2, 0, 0]}
    (tmp_path / "translation.json").write_text(json.dumps(doc))
    asm = load(tmp_path)
    assert asm.names == ("0", "2", "10")
    assert np.allclose(asm.part("10").mesh.vertices.min(axis=0), [4, 0, 0])
    assert asm.part("2").mesh.placement == "translation.json (Assemble-Them-All)"


def test_properties_and_translation_json_both_present_is_said(tmp_path, caplog):
    """tr-rrt's own folders hold both: properties.json is used (its poses are the ones that fit
    its meshes), and the warning says so."""
    unit_cubes(tmp_path, ["0", "1"])
    (tmp_path / "properties.json").write_text(json.dumps(
        {"q1": [0, 0, 0, 0, 0, 0], "q2_start": [0, 0, 1, 0, 0, 0], "q2_end": [2, 2, 2, 0, 0, 0]}))
    (tmp_path / "translation.json").write_text(json.dumps({"0": [5, 0, 0], "1": [9, 0, 0]}))
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = load(tmp_path)
    (msg,) = [r.getMessage() for r in caplog.records if "holds" in r.getMessage()]
    assert "read by properties.json" in msg and "translation.json ignored" in msg
    assert asm.names == ("1", "0")
    assert np.allclose(asm.part("1").mesh.vertices.min(axis=0), [0, 0, 1])


def test_config_json_that_is_not_asap_is_ignored(tmp_path, caplog):
    unit_cubes(tmp_path, ["a", "b"])
    (tmp_path / "config.json").write_text(json.dumps({"colour": "red"}))
    with caplog.at_level(logging.INFO, logger="sp"):
        asm = load(tmp_path)
    assert asm.names == ("a", "b")
    assert any("config.json is not ASAP's pose file" in r.getMessage() for r in caplog.records)
    assert asm.part("a").mesh.placement == "as stored (a plain mesh folder)"


def test_asap_mesh_without_an_entry_is_left_out_with_a_warning(tmp_path, caplog):
    unit_cubes(tmp_path, ["0", "1", "extra"])
    (tmp_path / "config.json").write_text(json.dumps({
        "1": {"final_state": [3, 0, 0, 0, 0, 0]},
        "0": {"initial_state": [0, 0, 0], "final_state": [0, 0, 0]}}))
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = load(tmp_path)
    assert asm.names == ("1", "0")  # the file's order
    assert np.allclose(asm.part("1").mesh.vertices.min(axis=0), [3, 0, 0])
    assert any("extra.obj: left out" in r.getMessage() for r in caplog.records)


def test_the_pose_file_itself_can_be_given(tmp_path):
    unit_cubes(tmp_path, ["0"])
    (tmp_path / "config.json").write_text(json.dumps({"0": {"final_state": [0, 0, 7]}}))
    asm = load(tmp_path / "config.json")
    assert np.allclose(asm.part("0").mesh.vertices.min(axis=0), [0, 0, 7])


def test_manifest_wins_over_a_pose_file_and_says_so(tmp_path, caplog):
    unit_cubes(tmp_path, ["0", "1"])
    (tmp_path / "properties.json").write_text(json.dumps({"q1": [0, 0, 0, 0, 0, 0],
                                                          "q2_start": [0, 0, 1, 0, 0, 0]}))
    (tmp_path / "scene.toml").write_text('[[parts]]\nmesh = "0.obj"\n')
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = load(tmp_path)
    assert asm.names == ("0",)
    msgs = [r.getMessage() for r in caplog.records]
    assert any("read through its scene.toml; properties.json ignored" in m for m in msgs)


@pytest.mark.parametrize("files, doc, message", [
    (["0", "1"], {"q1": [0, 0, 0, 0, 0, 0]}, r"'q2_start' \(the assembled pose of 1.obj\) is missing"),
    (["0", "1"], {"q1": [0, 0, 0, 0, 0, 0], "q2_start": [0, 0, "up", 0, 0, 0]}, r"'q2_start' must be"),
    (["0"], {"q1": [0, 0, 0, 0, 0, 0], "q2_start": [0, 0, 1, 0, 0, 0]}, r"no 1.obj"),
])
def test_bad_properties_json_names_the_file_and_the_part(tmp_path, files, doc, message):
    unit_cubes(tmp_path, files)
    (tmp_path / "properties.json").write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=message) as e:
        load(tmp_path)
    assert "properties.json" in str(e.value)


def test_bad_json_in_a_pose_file_is_a_clear_error(tmp_path):
    unit_cubes(tmp_path, ["0"])
    (tmp_path / "config.json").write_text('{"0": {"final_state": [0, 0, 0]')
    with pytest.raises(SceneError, match="bad JSON") as e:
        load(tmp_path)
    assert "config.json" in str(e.value)


def test_asap_entry_without_final_state_is_an_error(tmp_path):
    unit_cubes(tmp_path, ["0", "1"])
    (tmp_path / "config.json").write_text(json.dumps({"0": {"final_state": [0, 0, 0]},
                                                      "1": {"initial_state": [0, 0, 0]}}))
    with pytest.raises(SceneError, match="part '1' has no 'final_state'"):
        load(tmp_path)
