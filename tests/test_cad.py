"""Real CAD in and out through OpenCASCADE (the extra ``sp[cad]``): STEP assemblies, B-rep IGES,
tessellation with a stated accuracy, STEP out; and the one-line error without the extra.

STEP files are written at test time with OpenCASCADE's own writer (``STEPCAFControl_Writer``) from
an XCAF document built here (products, instances, placements, a sub-assembly, a colour), so the
reader is tested on a real writer's product structure, not on sp's. A few of them are kept in
``tests/data/step/`` (regenerate with ``python tests/test_cad.py``) so that a change of reader
or writer shows in a diff.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sp
from sp import model as m
from sp.errors import IgesError, SceneError
from sp.formats import iges, occ

from conftest import REPO, SCENES

SHARED = REPO.parent / "shared"
IGES = SHARED / "data" / "iges" / "occt"
STEP_DATA = REPO / "tests" / "data" / "step"
SP = [sys.executable, "-m", "sp.cli"] if not (REPO / ".venv" / "bin" / "sp").exists() else [str(REPO / ".venv" / "bin" / "sp")]

# the extra is optional for a user; CI installs it (.ci/run), so there a missing OpenCASCADE fails
needs_occ = pytest.mark.skipif(not occ.available() and not os.environ.get("CI"),
                               reason="the extra sp[cad] (cadquery-ocp) is not installed")


def need_shared():
    if not SHARED.exists():
        pytest.skip("../shared is absent")


# ------------------------------------------------------------------------------ STEP written by OCC


def _xcaf_step(path: Path, top_name: str, products: dict, instances: list, *, units: str = "mm",
               colours: dict | None = None) -> Path:
    """Write a STEP assembly with OpenCASCADE's XCAF writer: ``products`` name -> shape (in its own
    frame), ``instances`` (product, (tx, ty, tz), sub-assembly name or None)."""
    occ.require(path, "the test")
    from OCP.Interface import Interface_Static
    from OCP.Quantity import Quantity_Color, Quantity_TOC_RGB
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_ColorGen, XCAFDoc_DocumentTool
    from OCP.gp import gp_Trsf, gp_Vec

    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, occ.MM_OF_UNIT[units] / 1000)
    st = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    ct = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    top = st.NewShape()
    TDataStd_Name.Set_s(top, TCollection_ExtendedString(top_name))
    labels = {}
    for name, shape in products.items():
        lab = st.AddShape(shape, False)
        TDataStd_Name.Set_s(lab, TCollection_ExtendedString(name))
        if colours and name in colours:
            ct.SetColor(lab, Quantity_Color(*colours[name], Quantity_TOC_RGB), XCAFDoc_ColorGen)
        labels[name] = lab
    subs = {}
    for prod, (x, y, z), sub in instances:
        parent = top
        if sub is not None:
            if sub not in subs:
                subs[sub] = st.NewShape()
                TDataStd_Name.Set_s(subs[sub], TCollection_ExtendedString(sub))
            parent = subs[sub]
        t = gp_Trsf()
        t.SetTranslation(gp_Vec(float(x), float(y), float(z)))
        st.AddComponent(parent, labels[prod], TopLoc_Location(t))
    for lab in subs.values():
        st.AddComponent(top, lab, TopLoc_Location())
    st.UpdateAssemblies()
    w = STEPCAFControl_Writer()
    Interface_Static.SetCVal_s("write.step.unit", occ.STEP_UNIT_NAME[units])
    w.SetNameMode(True)
    w.SetColorMode(True)
    w.ChangeWriter().Model().SetWriteLengthUnit(occ.MM_OF_UNIT[units])
    assert w.Transfer(doc, STEPControl_AsIs)
    path.parent.mkdir(parents=True, exist_ok=True)
    w.Write(str(path))
    return path


def _box(x0, y0, z0, x1, y1, z1):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt
    return BRepPrimAPI_MakeBox(gp_Pnt(x0, y0, z0), gp_Pnt(x1, y1, z1)).Shape()


def _cyl(p, d, r, h):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*p), gp_Dir(*d)), r, h).Shape()


def _cut(a, *tools):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    for t in tools:
        a = BRepAlgoAPI_Cut(a, t).Shape()
    return a


def _fuse(a, b):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    return BRepAlgoAPI_Fuse(a, b).Shape()


BOLT_XY = [(15.0, 15.0), (85.0, 15.0), (15.0, 45.0), (85.0, 45.0)]
R_SHANK = 4.0


def bolted_plate(path: Path) -> Path:
    """Two plates (100 x 60, 10 and 8 thick) held by four instances of one bolt (shank radius 4 in
    holes of radius 4, head resting on the top plate); mm."""
    holes = [_cyl((x, y, -1.0), (0, 0, 1), R_SHANK, 30.0) for x, y in BOLT_XY]
    base = _cut(_box(0, 0, 0, 100, 60, 10), *holes)
    top = _cut(_box(0, 0, 10, 100, 60, 18), *holes)
    bolt = _fuse(_cyl((0, 0, 0), (0, 0, 1), R_SHANK, 18.0), _cyl((0, 0, 18.0), (0, 0, 1), 7.0, 5.0))
    inst = [("base_plate", (0, 0, 0), None), ("top_plate", (0, 0, 0), None)]
    inst += [("bolt", (x, y, 0), None) for x, y in BOLT_XY]
    return _xcaf_step(path, "bolted_plate", {"base_plate": base, "top_plate": top, "bolt": bolt}, inst,
                      colours={"bolt": (0.8, 0.1, 0.1)})


R_PIN = 5.0


def pin_bracket(path: Path) -> Path:
    """A U-bracket (two uprights with coaxial holes of radius 5) and a pin of radius 5 through both
    holes, in a sub-assembly 'clevis' on a base plate; mm."""
    u = _fuse(_fuse(_box(0, 0, 0, 60, 30, 5), _box(0, 0, 5, 8, 30, 40)), _box(52, 0, 5, 60, 30, 40))
    bracket = _cut(u, _cyl((-1, 15, 25), (1, 0, 0), R_PIN, 62))
    pin = _cyl((-10, 15, 25), (1, 0, 0), R_PIN, 80)
    plate = _box(-20, -10, -6, 80, 40, 0)
    inst = [("Base plate", (0, 0, 0), None), ("u_bracket", (0, 0, 0), "clevis"), ("pin", (0, 0, 0), "clevis")]
    return _xcaf_step(path, "pin_bracket", {"Base plate": plate, "u_bracket": bracket, "pin": pin}, inst)


# ------------------------------------------------------------------------------ without the extra


def test_without_the_extra_a_step_file_says_what_to_install(tmp_path, monkeypatch):
    f = tmp_path / "part.step"
    f.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    monkeypatch.setattr(occ.kernel, "available", lambda: False)
    with pytest.raises(SceneError) as e:
        sp.load(f)
    msg = str(e.value)
    assert "pip install 'sp-planner[cad]'" in msg and "OpenCASCADE" in msg and "STEP" in msg
    assert "\n" not in msg and e.value.path == str(f)


def test_without_the_extra_the_cli_prints_one_line(tmp_path):
    """The CLI, in a process where importing OCP fails: one error line, exit 2 or 1, no traceback."""
    f = tmp_path / "part.stp"
    f.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    code = ("import sys, builtins\n"
            "real = builtins.__import__\n"
            "def imp(name, *a, **k):\n"
            "    if name == 'OCP' or name.startswith('OCP.'):\n"
            "        raise ImportError('No module named ' + repr(name))\n"
            "    return real(name, *a, **k)\n"
            "builtins.__import__ = imp\n"
            "from sp.cli import main\n"
            f"sys.exit(main(['info', {str(f)!r}]))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "pip install 'sp-planner[cad]'" in lines[0], r.stderr


def test_without_the_extra_brep_iges_keeps_the_old_error_and_adds_the_hint(monkeypatch):
    need_shared()
    monkeypatch.setattr(occ.kernel, "available", lambda: False)
    with pytest.raises(IgesError, match=r"manifold solid B-rep object \(186\)") as e:
        iges.read(IGES / "OCC8842_cone_Ideas.igs")
    assert "pip install 'sp-planner[cad]'" in str(e.value)


def test_writing_step_without_the_extra_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setattr(occ.kernel, "available", lambda: False)
    with pytest.raises(SceneError, match=r"pip install 'sp-planner\[cad\]'"):
        sp.save(sp.load(SCENES / "blocks_model.sp"), tmp_path / "b.step")


# ------------------------------------------------------------------------------ B-rep IGES


def _occ_solids(path):
    """What OpenCASCADE itself reports of a file: its solids and their volumes (BRepGProp)."""
    from OCP.IGESControl import IGESControl_Reader
    occ.silence()
    r = IGESControl_Reader()
    r.ReadFile(str(path))
    r.TransferRoots()
    shape = r.OneShape()
    solids = occ.solids_of(shape)
    return solids, shape


@needs_occ
@pytest.mark.parametrize("name, n_solids, n_parts, known", [
    ("OCC8842_cylinder_Ideas.igs", 1, 1, math.pi * 25 ** 2 * 150),   # r 25, length 150 (its box)
    ("OCC8842_cone_Ideas.igs", 1, 1, math.pi * 35 ** 2 * 100 / 3),   # r 35, height 100
    ("bug33327.igs", 40, 4, None)])
def test_brep_iges_reads_the_solids_opencascade_reports(name, n_solids, n_parts, known):
    need_shared()
    solids, shape = _occ_solids(IGES / name)
    assert len(solids) == n_solids  # what OpenCASCADE's reader itself makes of the file
    asm = iges.read(IGES / name)
    assert len(asm.parts) == n_parts and asm.units == "mm"
    total = 0.0
    for p in asm.parts:
        assert p.mesh is not None and p.mesh.closed
        brep_v, bound = p.attribute("brep_volume").args
        from sp.mesh import mesh_volume
        vol = mesh_volume(p)
        assert abs(vol - brep_v) <= bound, (p.name, vol, brep_v, bound)
        assert bound < 0.02 * brep_v  # the stated accuracy is a real one
        assert vol <= brep_v * (1 + 1e-9)  # the mesh lies inside the solid
        total += brep_v
    if known is not None:
        assert total == pytest.approx(known, rel=1e-6)
    if n_solids == n_parts:  # closed solids: BRepGProp of OpenCASCADE's own solids agrees
        occ_v = sum(occ.brep_volume(s)[0] for s in solids)
        assert total == pytest.approx(occ_v, rel=1e-6)
    else:
        # bug33327: the writer put each of a plate's 10 faces in a 186 of its own; OpenCASCADE makes
        # 40 one-face solids that enclose nothing, sp sews each instance's faces into one plate
        assert all(abs(occ.brep_volume(s)[0]) < 1e-3 for s in solids)
        assert [p.name for p in asm.parts] == ["bann", "bann_2", "bann_3", "bann_4"]
        for p in asm.parts:
            assert p.attribute("brep_volume").args[0] == pytest.approx(2.0 * 1.45e7, rel=1e-3)


@needs_occ
def test_catia_trimmed_surfaces_are_sewn_into_a_solid():
    """The CATIA cylinder is four trimmed surfaces (144) and no solid: sewn, one closed solid of
    radius 50 and length 100."""
    need_shared()
    asm = iges.read(IGES / "OCC8842_cylinder_CATIA.igs")
    assert asm.names == ("occ8842_cylinder_catia",) and asm.units == "mm"
    p = asm.parts[0]
    v, bound = p.attribute("brep_volume").args
    assert v == pytest.approx(math.pi * 50 ** 2 * 100, rel=1e-6)
    from sp.mesh import mesh_volume
    assert abs(mesh_volume(p) - v) <= bound


def test_without_the_extra_surfaces_keep_the_old_error_and_add_the_hint(monkeypatch):
    need_shared()
    monkeypatch.setattr(occ.kernel, "available", lambda: False)
    with pytest.raises(IgesError, match="no solids.*144 trimmed surface") as e:
        iges.read(IGES / "OCC8842_cylinder_CATIA.igs")
    assert "pip install 'sp-planner[cad]'" in str(e.value)


@needs_occ
def test_mesh_accuracy_changes_the_tessellation():
    need_shared()
    from sp.mesh import mesh_volume
    coarse = sp.load(IGES / "OCC8842_cylinder_Ideas.igs", mesh_accuracy=1e-2).parts[0]
    fine = sp.load(IGES / "OCC8842_cylinder_Ideas.igs", mesh_accuracy=1e-3).parts[0]
    v = math.pi * 25 ** 2 * 150
    assert len(fine.mesh.faces) > len(coarse.mesh.faces)
    assert abs(mesh_volume(fine) - v) < abs(mesh_volume(coarse) - v)
    for p in (coarse, fine):
        assert abs(mesh_volume(p) - v) <= p.attribute("brep_volume").args[1]
    with pytest.raises(SceneError, match="mesh accuracy"):
        sp.load(IGES / "OCC8842_cylinder_Ideas.igs", mesh_accuracy=-1.0)


@needs_occ
def test_a_file_with_csg_and_brep_gives_both_in_one_assembly(tmp_path):
    """The I-DEAS cone (a 186 B-rep) with a CSG block (150) and a ball (158) appended: one
    assembly of the two CSG parts (sp's reader) and the B-rep part (OpenCASCADE)."""
    need_shared()
    f = tmp_path / "both.igs"
    f.write_text(_with_csg(IGES / "OCC8842_cone_Ideas.igs",
                           [(150, "10.,20.,30.,100.,0.,0.", "BLOCK"), (158, "5.,-50.,0.,0.", "BALL")]))
    asm = iges.read(f)
    assert asm.units == "mm"
    assert set(asm.names) == {"block", "ball", "brep_31"}
    assert asm.part("block").solid is not None and asm.part("ball").solid is not None
    cone = asm.part("brep_31")
    assert cone.mesh is not None
    assert cone.attribute("brep_volume").args[0] == pytest.approx(math.pi * 35 ** 2 * 100 / 3, rel=1e-6)
    from sp.info import scene_info
    d = scene_info(asm)
    by = {p["name"]: p for p in d["parts"]}
    assert by["block"]["brep_volume"] is None and by["brep_31"]["brep_mismatch"] is False


def _with_csg(path: Path, records) -> str:
    """IGES text of ``path`` with pointer-free CSG records ``(type, params, label)`` appended."""
    lines = path.read_text().splitlines()
    sec = {k: [ln for ln in lines if len(ln) >= 73 and ln[72] == k] for k in "SGDP"}
    d, p = list(sec["D"]), list(sec["P"])
    for t, params, label in records:
        de = len(d) + 1
        ptr = len(p) + 1
        p.append(f"{f'{t},{params};':<64}{de:>8}P{len(p) + 1:>7}")
        d.append(f"{t:>8}{ptr:>8}{0:>8}{0:>8}{0:>8}{0:>8}{0:>8}{0:>8}{'00000000':>8}D{de:>7}")
        d.append(f"{t:>8}{0:>8}{0:>8}{1:>8}{0:>8}{'':>8}{'':>8}{label:>8}{0:>8}D{de + 1:>7}")
    term = f"S{len(sec['S']):>7}G{len(sec['G']):>7}D{len(d):>7}P{len(p):>7}"
    return "\n".join(sec["S"] + sec["G"] + d + p + [f"{term:<72}T{1:>7}"]) + "\n"


# ------------------------------------------------------------------------------ STEP in


@needs_occ
def test_bolted_plate_step_names_instances_colour_and_plan(tmp_path):
    f = bolted_plate(tmp_path / "bolted_plate.step")
    asm = sp.load(f)
    assert asm.units == "mm"
    assert asm.names == ("base_plate", "top_plate", "bolt_1", "bolt_2", "bolt_3", "bolt_4")
    # placements: each bolt instance at its own hole
    for name, (x, y) in zip(asm.names[2:], BOLT_XY):
        v = np.asarray(asm.part(name).mesh.vertices)
        c = (v.min(axis=0) + v.max(axis=0)) / 2
        assert c[:2] == pytest.approx((x, y), abs=1e-6)
    assert str(asm.part("bolt_1").attribute("color")) == "color(0.8, 0.1, 0.1)"
    from sp.mesh import mesh_volume
    for p in asm.parts:
        v, bound = p.attribute("brep_volume").args
        assert abs(mesh_volume(p) - v) <= bound and abs(mesh_volume(p) - v) < 5e-3 * v
    plan = sp.plan(asm)
    assert plan.complete
    order = [s.part for s in plan.steps]
    assert order.index("top_plate") > max(order.index(f"bolt_{k}") for k in range(1, 5))
    report = sp.check(asm, plan)
    assert report.ok, report.problems


@needs_occ
def test_pin_in_a_u_bracket_is_contact_not_interference(tmp_path):
    """A pin of radius 5 in holes of radius 5, tessellated at the same accuracy: no overlap in the
    world (no allowance needed), and the pin slides out along its axis."""
    f = pin_bracket(tmp_path / "pin_bracket.step")
    asm = sp.load(f)
    assert asm.names == ("Base plate", "u_bracket", "pin")  # product names as the CAD system wrote them
    assert str(asm.part("pin").attribute("group")) == "group(clevis)"
    assert asm.part("Base plate").attribute("group") is None
    from sp.mesh import part_manifold
    from sp.world import World
    w = World(asm)
    assert w.overlapping_pairs() == [] or list(w.overlapping_pairs()) == []
    assert w.allowances == {}
    # the meshes themselves do not overlap: the bracket's hole mesh lies outside the true hole
    inter = (part_manifold(asm.part("pin")) ^ part_manifold(asm.part("u_bracket"))).volume()
    assert inter < 1e-9 * math.pi * R_PIN ** 2 * 80
    bv = np.asarray(asm.part("u_bracket").mesh.vertices)
    hole = bv[(bv[:, 0] > -0.5) & (bv[:, 0] < 8.5)]
    r = np.hypot(hole[:, 1] - 15, hole[:, 2] - 25)
    assert r[r < 6].min() >= R_PIN - 1e-9
    plan = sp.plan(asm)
    assert plan.complete
    order = [st.part for st in plan.steps]
    assert order.index("pin") < order.index("u_bracket")
    path = np.asarray(plan.steps[order.index("pin")].path)
    move = path[-1, :3] - path[0, :3]
    assert abs(move[0]) > 0.99 * np.linalg.norm(move)  # out along its axis
    assert sp.check(asm, plan).ok
    # pushed into the bracket by twice the tolerance plus the hole's growth (at most 2.25 x the
    # chordal deflection of the bracket), the pin collides; slid along its axis it does not
    lo, hi = bv.min(axis=0), bv.max(axis=0)
    deflection = occ.DEFAULT_ACCURACY * float(np.linalg.norm(hi - lo))
    down = np.array([0.0, 0.0, -(2 * w.tolerance + 2.25 * deflection), 1.0, 0.0, 0.0, 0.0])
    assert not w.is_valid("pin", down)
    assert w.is_valid("pin", np.array([3.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))


@needs_occ
def test_blocks_model_round_trips_through_step(tmp_path):
    src = sp.load(SCENES / "blocks_model.sp")
    f = tmp_path / "blocks_model.step"
    sp.save(src, f)
    back = sp.load(f)
    assert back.names == src.names and back.units == src.units == "inch"
    from sp.mesh import mesh_volume
    for a, b in zip(src.parts, back.parts):
        assert mesh_volume(b) == pytest.approx(mesh_volume(a), rel=5e-3), a.name
        assert b.attribute("brep_volume").args[0] == pytest.approx(mesh_volume(a), rel=5e-3)
    p1, p2 = sp.plan(src), sp.plan(back)
    assert p1.complete and p2.complete
    assert [s.part for s in p2.steps] == [s.part for s in p1.steps]
    assert sp.check(back, p2).ok


@needs_occ
def test_a_plan_as_one_step_file_per_state(tmp_path):
    """Each file holds every part where the plan has it: moved parts at the end of their path."""
    asm = sp.load(SCENES / "blocks_model.sp")  # CSG: exact B-rep, made once for all the files
    plan = sp.plan(asm)
    assert plan.complete
    files = occ.write_plan_steps(asm, plan, tmp_path / "frames")
    assert [p.name for p in files] == [f"step_{k:03d}.step" for k in range(len(plan.steps) + 1)]

    def centre(a, name):  # the centre of the part's mesh box (CSG parts: of their tessellation)
        p = a.part(name)
        if p.mesh is not None:
            v = np.asarray(p.mesh.vertices)
            return (v.min(axis=0) + v.max(axis=0)) / 2
        from sp.mesh import part_mesh
        v = np.asarray(part_mesh(p).vertices)
        return (v.min(axis=0) + v.max(axis=0)) / 2

    first = sp.load(files[0])
    assert first.names == asm.names
    for nm in asm.names:
        assert centre(first, nm) == pytest.approx(centre(asm, nm), abs=1e-3)
    one = sp.load(files[1])
    moved = plan.steps[0].part
    expect = centre(asm, moved) + np.asarray(plan.steps[0].path[-1][:3])
    assert centre(one, moved) == pytest.approx(expect, abs=1e-3)
    for nm in asm.names:
        if nm != moved:
            assert centre(one, nm) == pytest.approx(centre(asm, nm), abs=1e-3)


@needs_occ
def test_write_step_places_a_part_by_a_rotating_pose(tmp_path):
    from sp.generators import box
    asm = m.Assembly((m.Part("bar", solid=box((0.0, 0.0, 0.0), (2.0, 1.0, 1.0))),), "mm")
    h = math.sqrt(0.5)
    occ.write_step(asm, tmp_path / "r.step", poses={"bar": [5.0, 0.0, 0.0, h, 0.0, 0.0, h]})  # 90 deg about z
    v = np.asarray(sp.load(tmp_path / "r.step").part("bar").mesh.vertices)
    assert v.min(axis=0) == pytest.approx([4.0, 0.0, 0.0], abs=1e-9)
    assert v.max(axis=0) == pytest.approx([5.0, 2.0, 1.0], abs=1e-9)


@needs_occ
def test_step_out_of_a_mesh_input_and_back(tmp_path):
    """A mesh part (no CSG) is written as a faceted solid and reads back with its volume."""
    import trimesh
    box = trimesh.creation.box((2.0, 3.0, 4.0))
    ico = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    ico.apply_translation((5, 0, 0))
    asm = m.Assembly((m.Part("box", mesh=m.MeshData(box.vertices, box.faces)),
                      m.Part("ball", mesh=m.MeshData(ico.vertices, ico.faces))), "cm")
    f = tmp_path / "meshes.stp"
    sp.save(asm, f)
    back = sp.load(f)
    assert back.names == ("box", "ball") and back.units == "cm"
    from sp.mesh import mesh_volume
    assert mesh_volume(back.part("box")) == pytest.approx(24.0, rel=1e-9)
    assert mesh_volume(back.part("ball")) == pytest.approx(ico.volume, rel=1e-6)


@needs_occ
def test_a_damaged_step_file_is_one_clear_error(tmp_path):
    f = tmp_path / "bad.step"
    f.write_text("ISO-10303-21;\nHEADER;\nthis is not step\n")
    with pytest.raises(SceneError) as e:
        sp.load(f)
    assert e.value.path == str(f)
    f2 = tmp_path / "empty.step"
    f2.write_text("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('','',(''),(''),'','','');\n"
                  "FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\nENDSEC;\nEND-ISO-10303-21;\n")
    with pytest.raises(SceneError, match="no shape|no solid|cannot|not a readable"):
        sp.load(f2)


@needs_occ
@pytest.mark.slow
def test_info_shows_brep_volume_and_the_cli_plans_a_step_file(tmp_path):
    f = bolted_plate(tmp_path / "bolted_plate.step")
    r = subprocess.run(SP + ["info", "--json", str(f)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for p in d["parts"]:
        assert p["brep_volume"] > 0 and p["brep_mismatch"] is False
    assert d["overlaps"] == []
    out = tmp_path / "plan.json"
    r = subprocess.run(SP + ["plan", str(f), "-o", str(out), "--mesh-accuracy", "0.002"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(SP + ["check", str(f), str(out), "--mesh-accuracy", "0.002"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


# ------------------------------------------------------------------------------ kept files


KEPT = {"bolted_plate.step": bolted_plate, "pin_bracket.step": pin_bracket}


@needs_occ
@pytest.mark.parametrize("name", sorted(KEPT))
def test_kept_step_files_read_as_a_fresh_one(name, tmp_path):
    kept = STEP_DATA / name
    assert kept.is_file(), "regenerate with: python tests/test_cad.py"
    fresh = KEPT[name](tmp_path / name)
    a, b = sp.load(kept), sp.load(fresh)
    assert a.names == b.names
    from sp.mesh import mesh_volume
    for p, q in zip(a.parts, b.parts):
        assert mesh_volume(p) == pytest.approx(mesh_volume(q), rel=1e-9)
        assert p.attributes == q.attributes


if __name__ == "__main__":  # regenerate tests/data/step/
    for n, fn in KEPT.items():
        print(fn(STEP_DATA / n))
    sp.save(sp.load(SCENES / "blocks_model.sp"), STEP_DATA / "blocks_model.step")
    print(STEP_DATA / "blocks_model.step")
