"""The exact oracle (sp/oracle.py, ``sp check --oracle exact|both``): its own interpolation, the
contact rule on touching and overlapping blocks, the tampers of benchmarks/oracle.py rejected by
both oracles, and the CLI's exit codes."""

from __future__ import annotations

import ast
import importlib.util
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import sp
from sp import geometry as g
from sp import oracle as eo
from sp import oracle_measure as om
from sp.cli import main
from sp.errors import PlanningError
from sp.model import Assembly, MeshData, Part
from sp.check import check
from sp.plan import Plan, Step

ROOT = Path(__file__).resolve().parent.parent


def _bench():
    spec = importlib.util.spec_from_file_location("bench_oracle", ROOT / "benchmarks" / "oracle.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _tamper(name, plan, asm):
    """A tamper of benchmarks/oracle.py applied: ``(tampered plan or None, what was done)``."""
    return _bench().TAMPERS[name](plan, asm)


def _box(lo, hi) -> MeshData:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    # outward-wound faces of the box (vertex k = 4*ix + 2*iy + iz)
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return MeshData(v, np.array(f))


TOL = 0.01


def _blocks(gap_y: float = 0.0) -> Assembly:
    """``a`` (1 x 1 x 1) on top of ``b``; ``gap_y`` < 0 sinks it into ``b`` by that much."""
    return Assembly((Part("a", mesh=_box([0, 1 + gap_y, 0], [1, 2 + gap_y, 1])),
                     Part("b", mesh=_box([0, 0, 0], [1, 1, 1]))))


def _pose(t=(0, 0, 0), q=(1, 0, 0, 0)):
    return [*t, *q]


def _plan(a_path) -> Plan:
    steps = (Step("a", "remove", np.array(a_path, float), "test"),
             Step("b", "remove", np.array([_pose(), _pose((0, -5, 0))], float), "test"))
    return Plan("disassembly", steps, TOL, g.Box(np.array([-0.1] * 3), np.array([1.1, 2.1, 1.1])), True,
                stats={"seconds": 0, "collision_checks": 0})


def _both(asm, plan):
    return check(asm, plan).ok, eo.check_exact(asm, plan).ok


# ------------------------------------------------------------------------------------- independence


def test_imports_nothing_of_the_world_the_mesh_or_the_planners():
    for module in ("oracle.py", "oracle_measure.py", "oracle_solids.py"):
        tree = ast.parse((ROOT / "sp" / module).read_text())
        imported = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                imported.add(("." * node.level) + (node.module or ""))
                imported.update(f"{'.' * node.level}{node.module or ''}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                imported.update(a.name for a in node.names)
        for bad in ("sp.world", ".world", "sp.mesh", ".mesh", "planners", "sp.search", ".search",
                    "sp.geometry", ".geometry"):
            assert not any(m == bad or m.startswith(bad + ".") for m in imported), (module, bad, imported)
    # CSG parts are meshed by the oracle's own mesher
    assert "part_solid(part, tol / 8)" in (ROOT / "sp" / "oracle.py").read_text()


def test_interpolation_is_the_plan_formats_rule():
    a = np.array(_pose((0, 0, 0)))
    q = g.quat_from_axis_angle([0, 0, 1], 2.0)
    b = np.array([2.0, 4.0, -6.0, *q])
    for s in (0.0, 0.25, 0.5, 0.9, 1.0):
        mine = eo.interpolate(a, b, [s])[0]
        assert np.allclose(mine[:3], s * b[:3])
        # the rotation is s of the way along the turn of 2 rad about z
        assert np.allclose(eo.quat_rotation(mine[3:7]), g.quat_matrix(g.quat_from_axis_angle([0, 0, 1], 2.0 * s)))
    # the shorter arc: q and -q are one rotation
    c = np.array([0, 0, 0, *(-np.asarray(q))])
    assert np.allclose(eo.quat_rotation(eo.interpolate(a, c, [0.5])[0][3:7]),
                       g.quat_matrix(g.quat_from_axis_angle([0, 0, 1], 1.0)))
    # the quaternion is [w, x, y, z]: [0, 0, 0, 1] is a half turn about z
    assert np.allclose(eo.quat_rotation([0, 0, 0, 1]), np.diag([-1, -1, 1]))


def test_a_turn_moves_no_point_farther_than_its_lever_allows():
    # a rod along z (radius ~0.2, length 10) standing on its side (turned 90 deg about x), then
    # turned 1 rad about its own axis: its points keep within 0.3 of that axis, a tenth of its reach
    body = eo._body(Part("rod", mesh=_box([-0.2, -0.2, -5], [0.2, 0.2, 5])), TOL)
    qa = np.asarray(g.quat_from_axis_angle([1, 0, 0], math.pi / 2))
    w1, x1, y1, z1 = qa
    w2, z2 = math.cos(0.5), math.sin(0.5)  # qa * (1 rad about the rod's own z)
    qb = np.array([w1 * w2 - z1 * z2, x1 * w2 + y1 * z2, y1 * w2 - x1 * z2, z1 * w2 + w1 * z2])
    assert body.reach > 5
    assert body.lever(qa, qb) == pytest.approx(0.2 * math.sqrt(2), rel=1e-6)
    # and on random turns the bound holds for every vertex between close parameters
    rng = np.random.default_rng(3)
    for _ in range(20):
        qa, qb = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
        a, b = np.r_[rng.normal(size=3), qa], np.r_[rng.normal(size=3), qb]
        theta = eo._rotation_angle(qa, qb)
        lever = body.lever(qa, qb)
        assert lever <= body.reach + 1e-12
        ss = np.linspace(0, 1, 201)
        poses = eo.interpolate(a, b, ss)
        pts = np.stack([body.verts @ eo.quat_rotation(p[3:7]).T + p[:3] for p in poses])
        moved = np.linalg.norm(np.diff(pts, axis=0), axis=2).max()
        assert moved <= (ss[1] - ss[0]) * (np.linalg.norm(b[:3] - a[:3]) + theta * lever) * (1 + 1e-9) + 1e-12


def _graze(depth: float, tol: float):
    """A bar (x 0.5..2, assembled turned -0.3 rad about z) turned 0.6 rad about z past a block
    whose face is ``depth`` inside the circle its far end sweeps: it reaches in only mid-turn."""
    R = float(np.hypot(2.0, 0.05))
    bar = _box([0.5, -0.05, -0.05], [2.0, 0.05, 0.05])
    turned = MeshData(np.asarray(bar.vertices) @ g.quat_matrix(g.quat_from_axis_angle([0, 0, 1], -0.3)).T,
                      bar.faces)
    asm = Assembly((Part("bar", mesh=turned),
                    Part("block", mesh=_box([R - depth, -0.5, -0.5], [R + 1, 0.5, 0.5]))))
    q = g.quat_from_axis_angle([0, 0, 1], 0.6)
    steps = (Step("bar", "remove", np.array([_pose(), _pose((0, 0, 0), q), _pose((0, 0, 9), q)], float),
                  "test"),
             Step("block", "remove", np.array([_pose(), _pose((9, 0, 0))], float), "test"))
    plan = Plan("disassembly", steps, tol, g.Box(np.array([-2.5, -2.5, -1.0]), np.array([4.0, 2.5, 1.0])), True,
                stats={"seconds": 0, "collision_checks": 0})
    return asm, plan


def test_sampling_density_is_stated_and_a_graze_between_far_poses_is_found():
    tol = 0.002
    asm, plan = _graze(-0.01, tol)      # the block 0.01 beyond the swept circle: free
    rep = eo.check_exact(asm, plan)
    assert rep.ok, rep.problems
    assert rep.step == pytest.approx(0.5 * tol) and rep.step_fraction == 0.5
    coarse = eo.check_exact(asm, plan, step_fraction=4.0)
    assert coarse.step == pytest.approx(4 * tol) and coarse.poses <= rep.poses
    asm, plan = _graze(2 * tol, tol)    # the far end reaches 2 x tol into the block mid-turn
    rep = eo.check_exact(asm, plan)
    assert not rep.ok and any("bar overlaps block" in p for p in rep.problems), rep.problems
    bad = max(rep.worst, key=lambda o: o.measured)
    assert bad.segment == 1 and 0.3 < bad.s < 0.7 and bad.measured > tol
    assert not eo.check_exact(asm, plan, step_fraction=4.0).ok


# ------------------------------------------------------------------------------------ contact rule


def test_touching_blocks_slide_along_the_contact():
    asm = _blocks()
    plan = _plan([_pose(), _pose((0.5, 0, 0)), _pose((0.5, 5, 0))])
    assert _both(asm, plan) == (True, True)


def test_touching_blocks_pushed_in_by_twice_the_tolerance():
    asm = _blocks()
    plan = _plan([_pose(), _pose((0, -2 * TOL, 0)), _pose((0, 5, 0))])
    w, e = _both(asm, plan)
    assert (w, e) == (False, False)
    rep = eo.check_exact(asm, plan)
    assert any("a overlaps b" in p for p in rep.problems)
    deepest = max(rep.worst, key=lambda o: o.measured)
    assert deepest.measured == pytest.approx(2 * TOL, rel=0.05) and deepest.allowed == pytest.approx(TOL)


def test_touching_blocks_slid_while_pressed_in_by_twice_the_tolerance():
    # a turn-free slide that stays 2 x tol deep: the sweep finds the overlap, the samples measure it
    asm = _blocks()
    plan = _plan([_pose(), _pose((0, -2 * TOL, 0)), _pose((0.5, -2 * TOL, 0)), _pose((0.5, 5, 0))])
    assert _both(asm, plan) == (False, False)


def test_a_preexisting_overlap_kept_is_valid_deepened_is_not():
    asm = _blocks(gap_y=-0.03)
    slide = _plan([_pose(), _pose((0.1, 0, 0)), _pose((0.1, 5, 0))])
    ex = eo.check_exact(asm, slide)
    assert ex.ok, ex.problems
    assert ex.assembled[("a", "b")] == pytest.approx(0.03, rel=0.1)
    # straight out of the overlap: kept (then left), valid for both
    away = _plan([_pose(), _pose((0, 5, 0))])
    assert _both(asm, away) == (True, True)
    deeper = _plan([_pose(), _pose((0, -2 * TOL, 0)), _pose((0.5, 5, 0))])
    assert _both(asm, deeper) == (False, False)
    rep = eo.check_exact(asm, deeper)
    assert any("a overlaps b" in p for p in rep.problems), rep.problems
    deepest = max(rep.worst, key=lambda o: o.measured)
    assert deepest.allowed == pytest.approx(rep.assembled[("a", "b")] + TOL)
    assert deepest.measured > deepest.allowed


def test_a_kept_overlap_is_walked_in_strides_of_its_slack():
    # a block sunk 0.2 into the other (allowed: 0.18 + a quarter of it), slid 0.5 along the contact:
    # every pose intersects, and a uniform walk at the step (tol / 2) would intersect 100 of them;
    # where no ball reaching into the slack fits, the walk strides up to half the slack more
    asm = _blocks(gap_y=-0.2)
    rep = eo.check_exact(asm, _plan([_pose(), _pose((0.5, 0, 0)), _pose((0.5, 5, 0))]))
    assert rep.ok, rep.problems
    assert rep.step == pytest.approx(TOL / 2)
    assert rep.intersections < 0.5 / rep.step, rep.intersections


def test_the_strides_along_a_kept_overlap_do_not_step_over_a_bump():
    # a narrow block sunk 0.2 into a long one slides 2.4 along it, over a bump 0.052 high and 0.2
    # wide: the ball of the allowed diameter fits only while the block is within about 0.01 of
    # the bump's middle, between two of the coarse pass's poses (0.08 apart); the walk must find
    # it (a clearance ten times too large steps over it)
    import manifold3d as mf
    man = mf.Manifold.cube((3.5, 1, 1)).translate((-0.5, 0, 0)) + \
        mf.Manifold.cube((0.2, 0.052, 1)).translate((1.595, 1, 0))
    m = man.to_mesh64()
    b = MeshData(np.asarray(m.vert_properties)[:, :3].copy(), np.asarray(m.tri_verts).astype(np.int64))
    asm = Assembly((Part("a", mesh=_box([0, 0.8, 0], [0.27, 1.8, 1])), Part("b", mesh=b)))
    steps = (Step("a", "remove", np.array([_pose(), _pose((2.4, 0, 0)), _pose((2.4, 5, 0))], float), "test"),
             Step("b", "remove", np.array([_pose(), _pose((0, -9, 0))], float), "test"))
    plan = Plan("disassembly", steps, TOL, g.Box(np.array([-0.6, -0.1, -0.1]), np.array([3.1, 2.1, 1.1])), True,
                stats={"seconds": 0, "collision_checks": 0})
    rep = eo.check_exact(asm, plan)
    assert not rep.ok and any("a overlaps b in a region that holds a ball" in p for p in rep.problems), rep.problems
    bad = max(rep.worst, key=lambda o: o.measured)
    assert 1.53 < bad.pose[0] < 1.59 and bad.pose[0] not in (1.52, 1.6), bad.pose


def test_world_passes_a_slide_along_a_kept_overlap():
    asm = _blocks(gap_y=-0.03)
    assert check(asm, _plan([_pose(), _pose((0.5, 0, 0)), _pose((0.5, 5, 0))])).ok


def test_the_far_end_must_leave_the_boundary():
    asm = _blocks()
    plan = _plan([_pose(), _pose((0, 0.5, 0))])
    rep = eo.check_exact(asm, plan)
    assert not rep.ok and any("inside the boundary" in p for p in rep.problems)


# -------------------------------------------------------------------------------- real scenes, tampers


@pytest.fixture(scope="module")
def l_slot():
    asm = sp.load(ROOT / "scenes" / "l_slot.sp")
    plan = sp.plan(asm, planners=("straight", "axis-path"))
    assert plan.complete
    return asm, plan


ROTATION_KEY_PLAN = (
    '{"format": "sp-plan", "version": 1, "scene": "/work/main/scenes/rotation_key.sp", "operation": "'
    'disassembly", "target": null, "tolerance": 0.0016248076809271923, "boundary": {"min": [-0.1, -0.'
    '1, -0.1], "max": [10.1, 8.1, 10.1]}, "complete": true, "steps": [{"part": "key_1", "action": "re'
    'move", "planner": "hinge", "approach": [0.0, 1.0, 0.0], "path": [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, '
    '0.0], [-1.450591609356299, 1.875, 2.1034731333367342, 0.9835425378706191, 0.0, 0.180676717368402'
    '96, 0.0], [-2.0176686066680256, 1.875, 5.867368045864064, 0.8986183995669119, 0.0, 0.43873109299'
    '410473, 0.0], [-1.1270482617635205, 1.875, 8.52977047384396, 0.7936396470665877, 0.0, 0.60838812'
    '4969597, 0.0], [-0.551238405777057, 1.875, 9.379926045291839, 0.7473724760949262, 0.0, 0.6644052'
    '844279152, 0.0], [-0.551238405777057, 7.125, 9.379926045291839, 0.7473724760949262, 0.0, 0.66440'
    '52844279152, 0.0]], "robot": null}, {"part": "base_1", "action": "remove", "planner": "straight"'
    ', "approach": [0.0, 1.0, 0.0], "path": [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 8.2, 0.0, 1.0'
    ', 0.0, 0.0, 0.0]], "robot": null}], "unresolved": [], "stats": {"seconds": 0, "collision_checks"'
    ': 0}, "units": "cm"}'
)
"""The plan ``sp plan scenes/rotation_key.sp --planner straight,hinge`` wrote (2026-12-21): the key
turned about its stem, then out. Kept as text: the hinge planner has a time cap, and on a loaded
machine a fresh plan may not be found in time."""


@pytest.fixture(scope="module")
def rotation_key():
    return sp.load(ROOT / "scenes" / "rotation_key.sp"), Plan.loads(ROTATION_KEY_PLAN)


def test_valid_plans_accepted_by_both(l_slot, rotation_key):
    for asm, plan in (l_slot, rotation_key):
        w, e = check(asm, plan), eo.check_exact(asm, plan)
        assert w.ok and e.ok, (w.problems, e.problems)
        assert eo.compare(w.problems, e) == []


@pytest.mark.parametrize("tamper", ["shortcut", "quat-order", "swap", "push"])
def test_each_tamper_rejected_by_both_on_the_l_slot(l_slot, tamper):
    asm, plan = l_slot
    bad, what = _tamper(tamper, plan, asm)
    assert bad is not None, what
    w, e = check(asm, bad), eo.check_exact(asm, bad)
    assert not w.ok and not e.ok, (what, w.problems, e.problems)


@pytest.mark.parametrize("tamper", ["quat-order", "wrong-hand", "push"])
def test_turning_tampers_rejected_by_both_on_the_rotation_key(rotation_key, tamper):
    asm, plan = rotation_key
    bad, what = _tamper(tamper, plan, asm)
    assert bad is not None, what
    e = eo.check_exact(asm, bad)
    assert not check(asm, bad).ok and not e.ok, (what, e.problems)
    if tamper in ("quat-order", "wrong-hand"):
        # rejected for an overlap along the path, not for a bookkeeping slip
        assert any("overlaps" in p for p in e.problems), e.problems


# --------------------------------------------------------------------------------------------- CLI


def _write(tmp_path, asm_plan, name):
    p = tmp_path / name
    asm_plan.save(p)
    return str(p)


def test_cli_oracle_both_exit_codes(tmp_path, l_slot, capsys):
    asm, plan = l_slot
    scene = str(ROOT / "scenes" / "l_slot.sp")
    good = _write(tmp_path, plan, "good.json")
    bad_plan, _ = _tamper("push", plan, asm)
    bad = _write(tmp_path, bad_plan, "bad.json")
    assert main(["check", scene, good, "--oracle", "both"]) == 0
    err = capsys.readouterr().err
    assert "exact:" in err and "poses sampled" in err
    assert main(["check", scene, bad, "--oracle", "both"]) == 1
    out = capsys.readouterr().out
    assert "world: " in out and "exact: " in out
    assert main(["check", scene, bad, "--oracle", "exact"]) == 1
    out = capsys.readouterr().out
    assert "overlaps" in out and "world:" not in out
    assert main(["check", scene, good, "--oracle", "exact", "--step-fraction", "0"]) == 1
    assert "--step-fraction must be a positive number" in capsys.readouterr().err


def test_exact_oracle_within_a_time_limit(tmp_path, l_slot, capsys):
    """The exact oracle runs in a child given its seconds: a report when it finishes, else no
    verdict (where it stopped), exit 2 at the CLI, never a verdict made up; errors come back."""
    from sp.check import NoVerdict, check_exact_within
    asm, plan = l_slot
    rep = check_exact_within(asm, plan, 600)
    assert rep.ok and rep.intersections > 0
    late = check_exact_within(asm, plan, 1e-4)   # the child's meshing alone takes longer
    assert isinstance(late, NoVerdict) and "no verdict within 0.0001 s" in late.line()
    with pytest.raises(PlanningError, match="step fraction"):
        check_exact_within(asm, plan, 600, step_fraction=-1.0)
    scene, pf = str(ROOT / "scenes" / "l_slot.sp"), _write(tmp_path, plan, "p.json")
    assert main(["check", scene, pf, "--oracle", "exact", "--time-limit", "0.0001"]) == 2
    assert "exact: no verdict within 0.0001 s" in capsys.readouterr().out
    assert main(["check", scene, pf, "--oracle", "both", "--time-limit", "0.0001"]) == 2
    assert "world: ok" in capsys.readouterr().err
    bad_plan, _ = _tamper("push", plan, asm)
    bad = _write(tmp_path, bad_plan, "bad.json")
    assert main(["check", scene, bad, "--oracle", "both", "--time-limit", "0.0001"]) == 1  # the world's verdict
    assert main(["check", scene, pf, "--oracle", "exact", "--time-limit", "0"]) == 1
    assert "--time-limit must be a positive number" in capsys.readouterr().err


def test_cli_both_shows_a_disagreement_with_the_pose_and_both_measures(tmp_path, capsys):
    # the two measures differ on a knife edge sharper than the world's mitre limit: the world's
    # erosion leaves its edge where it is, so the edge pushed 2 tolerances into a block collides
    # there; the exact oracle measures the sliver of overlap, a ball far under a tolerance across
    import trimesh
    h = math.tan(math.radians(5.0))   # a wedge of 10 degrees, its edge along y at x = 0
    wv = np.array([[0, 0, 0], [0, 1, 0], [1, 0, h], [1, 1, h], [1, 0, -h], [1, 1, -h]], float)
    wf = np.array([[0, 2, 1], [1, 2, 3], [0, 1, 4], [1, 5, 4], [2, 4, 3], [3, 4, 5], [0, 4, 2], [1, 3, 5]])
    wedge = trimesh.Trimesh(wv, wf, process=False)
    wedge.fix_normals()
    block = _box([-1.0, -0.5, -0.5], [-TOL, 1.5, 0.5])
    trimesh.Trimesh(wedge.vertices, wedge.faces, process=False).export(tmp_path / "a.stl")
    trimesh.Trimesh(np.asarray(block.vertices), np.asarray(block.faces), process=False).export(tmp_path / "b.stl")
    steps = (Step("a", "remove", np.array([_pose(), _pose((-3 * TOL, 0, 0)), _pose((3, 0, 0))], float), "test"),
             Step("b", "remove", np.array([_pose(), _pose((-5, 0, 0))], float), "test"))
    plan = Plan("disassembly", steps, TOL, g.Box(np.array([-1.1, -0.6, -0.6]), np.array([1.1, 1.6, 0.6])), True,
                stats={"seconds": 0, "collision_checks": 0})
    pf = _write(tmp_path, plan, "edge.json")
    w, e = check(sp.load(tmp_path), plan), eo.check_exact(sp.load(tmp_path), plan)
    if w.ok == e.ok:
        pytest.fail(f"expected the rules to differ here: world {w.problems}, exact {e.problems}")
    code = main(["check", str(tmp_path), pf, "--oracle", "both"])
    assert code == 1
    out = capsys.readouterr().out
    assert "disagreement at step 1: world fails, exact passes" in out
    assert "exact's deepest" in out and "world at that pose" in out and "pose [" in out
    assert "world's first collision" in out and "exact there" in out


# ------------------------------------------------------------------------------------- ATA meshes


def _ata(tmp_path, problem):
    from conftest import shared_file
    from sp.formats.meshdir import import_ata
    folder = shared_file("data", "ata-rotational", *problem.split("/"))
    return sp.load(import_ata(folder, tmp_path / "ata"))


def test_ata_meshes_not_closed_as_stored_are_checked(tmp_path):
    # general/11019 as stored is not closed; the loader repairs it and the oracle makes solids of it
    asm = _ata(tmp_path, "general/11019")
    diag = float(np.linalg.norm(np.ptp(np.vstack([p.mesh.vertices for p in asm.parts]), axis=0)))
    box = g.Box(np.min([p.mesh.vertices.min(axis=0) for p in asm.parts], axis=0) - 0.01 * diag,
                np.max([p.mesh.vertices.max(axis=0) for p in asm.parts], axis=0) + 0.01 * diag)
    c1 = asm.part("1").mesh.vertices.mean(axis=0)
    c0 = asm.part("0").mesh.vertices.mean(axis=0)
    far = np.array([0, 0, 5 * diag])
    into = _pose(tuple(c0 - c1))   # part 1's centre moved onto part 0's: deep inside it
    plan = Plan("disassembly", (Step("1", "remove", np.array([_pose(), into, _pose(tuple(far))], float), "test"),
                                Step("0", "remove", np.array([_pose(), _pose(tuple(-far))], float), "test")),
                0.006, box, True, stats={"seconds": 0, "collision_checks": 0})
    rep = eo.check_exact(asm, plan)
    assert not rep.ok and any("1 overlaps 0" in p for p in rep.problems), rep.problems


@pytest.mark.slow
def test_an_ata_plan_of_sp_is_accepted_by_both(tmp_path):
    asm = _ata(tmp_path, "general/11019")
    plan = sp.plan(asm, planners=("straight", "axis-path", "follow", "hinge", "ompl-se3"), tolerance=0.006, seed=1)
    assert plan.complete
    w, e = check(asm, plan), eo.check_exact(asm, plan)
    assert w.ok and e.ok, (w.problems, e.problems)



def test_the_ball_test_shortcut_answers_as_the_minkowski_difference():
    # _holds_ball skips the Minkowski difference only where no ball fits: the same answer as it on
    # tilted slabs thinner and thicker than the ball, and on crescents (a shaft pressed into its bore)
    import manifold3d as mf
    d = 0.006
    shapes = [mf.Manifold.cube((0.1, 0.1, t)).rotate((20, 35, 0)) for t in (0.3 * d, 0.9 * d, 1.1 * d, 3 * d)]
    outside_bore = mf.Manifold.cube((1, 1, 1), True) - mf.Manifold.cylinder(1, 0.05, 0.05, 96, True)
    for push in (0.4 * d, 1.5 * d, 3 * d):
        shapes.append(mf.Manifold.cylinder(0.1, 0.05, 0.05, 96, True).translate((push, 0, 0)) ^ outside_bore)
    answers = []
    for inter in shapes:
        want = not inter.minkowski_difference(om.ball(mf, d)).is_empty()
        assert om.holds_ball(mf, inter, d) == want
        answers.append(want)
    assert answers == [False, False, True, True, False, True, True]


def test_a_pose_that_the_slack_calls_clear_holds_no_ball_for_the_distance_it_gives():
    # a shaft pressed into its bore by `push` (kept: 0.3 of the allowed): where the parts eroded
    # below the allowed diameter do not meet, the shaft may be pressed in by the clearance given
    # and the intersection still holds no ball of the allowed diameter; the slack's verdict is the
    # ball test's at every push, with the test asked only where the erosions at the allowed meet
    import manifold3d as mf
    allowed = 0.006
    bore = mf.Manifold.cube((1, 1, 1), True) - mf.Manifold.cylinder(1, 0.05, 0.05, 96, True)
    shaft = mf.Manifold.cylinder(0.1, 0.05, 0.05, 96, True)
    sl = om.Slack(mf, shaft, bore, allowed, 0.3 * allowed)
    sl.price = 0  # eroded from the first pose (a check erodes a pair once its ball tests have cost enough)
    assert sl.levels == pytest.approx([allowed - 0.35 * allowed, allowed - 0.175 * allowed])
    seen = set()
    for push in np.linspace(0.1, 1.5, 15) * allowed:
        M = np.array([[1, 0, 0, push], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
        inter = shaft.translate((push, 0, 0)) ^ bore
        d, c = sl.judge(inter, M)
        assert (d > allowed) == om.holds_ball(mf, inter, allowed), push / allowed
        if not sl.centres(M, allowed).is_empty():
            seen.add("may fit")
            assert c == 0
        if c > 0:
            seen.add(c)
            assert min(abs(c - f * allowed) for f in (0.35, 0.175)) < 1e-12, c  # allowed - D
            assert not om.holds_ball(mf, shaft.translate((push + c, 0, 0)) ^ bore, allowed)
    assert "may fit" in seen and len(seen) >= 3, seen  # both clearances given, and pushes left to the test
    # and the clearance is about as large as it may be: pressed in by 2.5 times it, a ball fits
    tight = [push for push in np.linspace(0.1, 1.5, 15) * allowed
             if 0 < (c := sl.judge(shaft.translate((push, 0, 0)) ^ bore,
                                   np.array([[1, 0, 0, push], [0, 1, 0, 0], [0, 0, 1, 0]], float))[1])
             and om.holds_ball(mf, shaft.translate((push + 2.5 * c, 0, 0)) ^ bore, allowed)]
    assert tight, "no push where 2.5 times the clearance lets a ball in"
    assert om.holds_ball(mf, shaft.translate((1.2 * allowed, 0, 0)) ^ bore, allowed)
