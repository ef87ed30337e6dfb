"""Reliability (issue 8): bad input, degenerate geometry, limits.

- Every reader (``.sp``, IGES, mesh files, mesh folders, manifests, URDF robots, plan JSON for
  ``sp check``) rejects bad input with one :class:`sp.errors.SpError` that names the file and where,
  and the CLI prints it in one line without a traceback (exit 1).
- Property tests (hypothesis, derandomized) for the readers that ``test_kr.py`` and
  ``test_iges.py`` do not cover: mesh files, manifests, URDF and plan JSON, with random and mutated
  input, give nothing but SpError; and mutated ``.sp``/IGES scenes that do load also mesh and build
  a collision world, or fail with an SpError (the mesh layer sees what the readers let through).
  The mutations are those of ``benchmarks/robustness.py``, driven by hypothesis.
- Degenerate geometry is handled on purpose: coincident faces, zero-thickness walls, parts that
  overlap as assembled, tiny and huge scales, non-watertight meshes.
- Limits: ``--time-limit`` with every planner on a scene that cannot be solved; Ctrl-C writes the
  partial plan; plans are written atomically.

Known bugs are strict xfails whose reason names the function and what is wrong.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import logging
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import hypothesis
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import sp  # noqa: E402
from sp import generators as G  # noqa: E402
from sp import geometry as g  # noqa: E402
from sp import model as m  # noqa: E402
from sp.errors import PlanError, PlanInterrupted, PlanningError, SceneError, SpError  # noqa: E402
from sp.formats import kr  # noqa: E402
from sp.check import check  # noqa: E402
from sp.plan import Plan  # noqa: E402
from sp.search import plan  # noqa: E402

from conftest import REPO, SCENES, run_main  # noqa: E402

BLOCKS = SCENES / "blocks_model.sp"

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflow warnings of the hostile input


def _robustness():
    spec = importlib.util.spec_from_file_location("sp_robustness", REPO / "benchmarks" / "robustness.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["sp_robustness"] = mod
    spec.loader.exec_module(mod)
    return mod


R = _robustness()
"""``benchmarks/robustness.py``: the mutations, the small URDF, the box meshes, the deadline."""

PROPERTY = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
"""Settings shared by the property tests (every run tests the same cases)."""
NO_SHRINK = [Phase.explicit, Phase.reuse, Phase.generate]
"""Phases of the xfail property tests: a failure is expected, shrinking it only costs time."""




def sp_cmd(*args, timeout=300, env=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sp.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=REPO, timeout=timeout, env=env, **kw)


def one_error_line(code: int, out: str, err: str) -> str:
    """The CLI's error: exit 1, one line on stderr starting ``sp: error:``, no traceback."""
    assert "Traceback" not in out + err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 1, (code, err)
    assert len(lines) == 1 and lines[0].startswith("sp: error: "), err
    return lines[0]


def _box_folder(tmp_path: Path) -> Path:
    (tmp_path / "box.obj").write_text(R.box_mesh_texts()[".obj"])
    return tmp_path


# =========================================================== every reader: one clean error, with where

def _write(tmp_path: Path, name: str, data) -> Path:
    p = tmp_path / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return p


SHEET = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"

BAD_INPUT = {
    # id: (file name, content, command (SCENE / FILE are replaced), pattern the message must match)
    ".sp syntax": ("bad.sp", "partlist([a]).\na(lexsolid(c, 1, 1, 1)).\nc(polygon([l1 l2])).\n",
                   ("info", "FILE"), r"bad\.sp:3:\d+ 'c': expected"),
    ".sp undefined name": ("bad.sp", "partlist([a]).\na(lexsolid(c, 0, 0, 1)).\n", ("plan", "FILE"),
                           r"bad\.sp:2:\d+ 'a': undefined name 'c'"),
    "IGES layout": ("bad.igs", "this is not an IGES file\n", ("info", "FILE"), r"bad\.igs:1: .*section letter"),
    "OBJ no triangles": ("points.obj", "v 0 0 0\nv 1 0 0\n", ("info", "FILE"), r"points\.obj: the file holds no triangles"),
    "mesh folder without meshes": ("empty/readme.txt", "nothing here\n", ("info", "DIR"),
                                   r"empty: the folder holds no mesh file"),
    "manifest TOML syntax": ("m/scene.toml", "[[parts]]\nmesh = \n", ("info", "FILE"),
                             r"scene\.toml: bad TOML.*line 2"),
    "manifest JSON syntax": ("m/scene.json", '{"parts": [}', ("info", "FILE"), r"scene\.json:1:\d+: bad JSON"),
    "manifest unknown key": ("m/scene.toml", '[[parts]]\nmesh = "box.obj"\ncolour = "red"\n', ("info", "FILE"),
                             r"scene\.toml: part 1: unknown key\(s\) colour"),
    "manifest missing mesh": ("m/scene.toml", '[[parts]]\nmesh = "nope.obj"\n', ("info", "FILE"),
                              r"scene\.toml 'nope': mesh file 'nope.obj' not found"),
    "URDF not XML": ("bad.urdf", "<robot name='x'><link name='a'></robot>\n", ("plan", "BLOCKS", "--robot", "FILE"),
                     r"bad\.urdf: cannot read the URDF: mismatched tag: line 1, column \d+"),
    "URDF two roots": ("two.urdf", "<robot name='x'><link name='a'/><link name='b'/></robot>\n",
                       ("plan", "BLOCKS", "--robot", "FILE"), r"two\.urdf: a robot needs exactly one root link"),
    "plan not JSON": ("bad.json", "{", ("check", "BLOCKS", "FILE"), r"bad\.json:1:2: not JSON"),
    "plan bad step": ("bad.json", json.dumps({"format": "sp-plan", "version": 1, "scene": None,
                                              "operation": "disassembly", "target": None,
                                              "tolerance": 0.001, "complete": False,
                                              "boundary": {"min": [0, 0, 0], "max": [1, 1, 1]},
                                              "steps": [{"part": "lbolt_1", "action": "remove",
                                                         "planner": "straight", "approach": None,
                                                         "path": [[0, 0, 0]], "robot": None}],
                                              "unresolved": [], "stats": {"seconds": 0, "collision_checks": 0}}),
                      ("check", "BLOCKS", "FILE"), r"bad\.json: step 1: 'path' must be two or more poses"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT), ids=list(BAD_INPUT))
def test_every_reader_rejects_bad_input_in_one_line_that_says_where(case, tmp_path, capsys):
    """Exit 1, one line 'sp: error: FILE[:LINE[:COLUMN]] [ENTITY]: what', nothing written."""
    name, content, cmd, pattern = BAD_INPUT[case]
    f = _write(tmp_path, name, content)
    if "m/" in name:
        _box_folder(f.parent)
    args = [{"FILE": f, "DIR": f.parent, "BLOCKS": BLOCKS}.get(a, a) for a in cmd]
    if args[0] == "plan":
        args += ["-o", tmp_path / "out.json"]
    line = one_error_line(*run_main(capsys, *args))
    assert re.search(pattern, line), line
    assert not (tmp_path / "out.json").exists()


def test_the_command_itself_prints_reader_errors_without_a_traceback(tmp_path):
    """The same through ``python -m sp.cli`` (a real process, its exit status and stderr)."""
    f = _write(tmp_path, "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    r = sp_cmd("info", f)
    assert r.returncode == 1 and "Traceback" not in r.stderr + r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sp: error: {f}: the mesh has non-finite vertex coordinates"), \
        r.stderr


# ---------------------------------------------------------------------------- known reader bugs

_MANIFEST_BUGS = {
    "attributes = 5": ('[[parts]]\nmesh = "box.obj"\nattributes = 5\n', "scene.toml"),
    "units a list": ('units = ["mm"]\n[[parts]]\nmesh = "box.obj"\n', "scene.toml"),
    "TOML arrays 50,000 deep": ("x = " + "[" * 50_000 + "]" * 50_000 + "\n", "scene.toml"),
    "JSON arrays 100,000 deep": ("[" * 100_000 + "]" * 100_000, "scene.json"),
    "JSON not UTF-8": (b'{"parts": "\xff"}', "scene.json"),
    "quaternion of 1e300": ('[[parts]]\nmesh = "box.obj"\nquaternion = [1e300, 1.0, 0.0, 0.0]\n', "scene.toml"),
}


@pytest.mark.parametrize("case", list(_MANIFEST_BUGS), ids=list(_MANIFEST_BUGS))
def test_manifest_bugs_are_scene_errors(case, tmp_path):
    text, name = _MANIFEST_BUGS[case]
    _box_folder(tmp_path)
    f = _write(tmp_path, name, text)
    with pytest.raises(SceneError, match=name.replace(".", r"\.")):
        sp.load(f)


def test_manifest_attributes_string_is_not_split_into_letters(tmp_path):
    _box_folder(tmp_path)
    f = _write(tmp_path, "scene.toml", '[[parts]]\nmesh = "box.obj"\nattributes = "fastener"\n')
    try:
        asm = sp.load(f)
    except SceneError:
        return
    assert [a.name for a in asm.parts[0].attributes] == ["fastener"]


@pytest.mark.parametrize("scale", [1e150, 1e200], ids=["1e150", "1e200"])
def test_mesh_with_huge_coordinates_is_a_scene_error(scale, tmp_path):
    v = R._BOX_V
    text = "".join(f"v {x * scale!r} {y * scale!r} {z * scale!r}\n" for x, y, z in v) + \
        "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in R._BOX_F)
    f = _write(tmp_path, "huge.obj", text)
    try:
        asm = sp.load(f)
    except SceneError as e:
        assert "huge.obj" in str(e)
        return
    assert np.all(np.isfinite(asm.parts[0].mesh.vertices))


TRUNCATED_PLY = ("ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 12\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                 "0 1 0\n0 0 11 0 1\n1 1 1\n0 1 1\n3 0 2 1\n3 0 3 2\n3 4 5 ")
"""A cube's PLY cut short (7 vertex lines for 8, two of them run together; 2.5 faces for 12), as
the benchmark's mutations made it."""


def test_a_truncated_ply_is_a_scene_error(tmp_path):
    f = _write(tmp_path, "cut.ply", TRUNCATED_PLY)
    with pytest.raises(SceneError, match=r"cut\.ply"):
        sp.load(f)


def test_manifest_scale_is_checked_before_it_is_applied(tmp_path):
    """A scale that makes the coordinates infinite must not load as a mesh of infinities."""
    _box_folder(tmp_path)
    f = _write(tmp_path, "scene.toml", '[[parts]]\nmesh = "box.obj"\nscale = 1e308\ntranslation = [1e308, 0, 0]\n')
    try:
        asm = sp.load(f)
    except SceneError:
        return
    assert np.all(np.isfinite(asm.parts[0].mesh.vertices))


def test_urdf_joint_cycle_is_an_error_not_a_hang(tmp_path):
    from sp.errors import RobotError
    from sp.robot import Robot
    cyc = R.SMALL_URDF.replace('<parent link="base_link"/><child link="upper"/>',
                               '<parent link="fore"/><child link="upper"/>')
    f = _write(tmp_path, "cycle.urdf", cyc)
    with R.deadline(1.5):
        with pytest.raises(RobotError, match="cycle"):
            Robot.from_urdf(f)


_URDF_BUGS = {
    "a joint's child is not a link": lambda t: re.sub(r'<link name="upper">.*?</link>', "", t, flags=re.S),
    "a link without a name": lambda t: t.replace('<link name="base_link">', "<link>"),
}


@pytest.mark.parametrize("case", list(_URDF_BUGS), ids=list(_URDF_BUGS))
def test_urdf_with_undefined_links_is_a_robot_error(case, tmp_path):
    from sp.errors import RobotError
    from sp.robot import Robot
    f = _write(tmp_path, "bad.urdf", _URDF_BUGS[case](R.SMALL_URDF))
    with pytest.raises(RobotError, match=r"bad\.urdf"):
        Robot.from_urdf(f)


_PLAN_BUGS = {
    "blocked_by a number": lambda d: d.update(unresolved=[{"part": "base", "reason": "blocked", "blocked_by": 5}]),
    "tried a number": lambda d: d.update(unresolved=[{"part": "base", "reason": "blocked", "tried": 5}]),
    "target a list of lists": lambda d: d.update(operation="repair", target=[["base"]]),
    "a pose at 1e308": lambda d: d["steps"][0]["path"].__setitem__(-1, [1e308, 1e308, 0.0, 1.0, 0.0, 0.0, 0.0]),
    "poses at -1e300 and 1e300": lambda d: d["steps"][0]["path"].insert(1, [-1e300, 0.0, 1e300, 1.0, 0.0, 0.0, 0.0]),
}


@pytest.fixture(scope="module")
def small_plan():
    """A small scene (a bolted assembly) and the plan sp writes for it, as JSON."""
    return R._plan_scene()


@pytest.mark.parametrize("case", list(_PLAN_BUGS), ids=list(_PLAN_BUGS))
def test_plan_bugs_are_plan_errors_or_problems(case, small_plan):
    asm, valid = small_plan
    d = json.loads(json.dumps(valid))
    _PLAN_BUGS[case](d)
    try:
        p = Plan.loads(json.dumps(d), "bad.json")
    except PlanError:
        return
    assert not check(asm, p).ok


def test_check_of_a_plan_with_an_absurdly_long_segment_ends(small_plan):
    asm, valid = small_plan
    d = json.loads(json.dumps(valid))
    d["steps"][0]["path"] = d["steps"][0]["path"][:1] + [[0.0, 0.0, 50.0, 1, 0, 0, 0], [1e12, -1e9, 0.0, 1, 0, 0, 0]]
    p = Plan.from_json(d)
    with R.deadline(60):  # a guard against a hang, not a timing: the check's work is bounded by counts
        rep = check(asm, p)
    assert not rep.ok and rep.problems


@pytest.mark.parametrize("opt", [("--tolerance", "-1"), ("--resolution", "-1")], ids=["tolerance", "resolution"])
def test_check_refuses_bad_options_in_one_line(opt, tmp_path, capsys, small_plan):
    asm, valid = small_plan
    scene = tmp_path / "s.sp"
    scene.write_text(kr.dumps(asm))
    pf = tmp_path / "p.json"
    pf.write_text(json.dumps(valid))
    one_error_line(*run_main(capsys, "check", scene, pf, *opt))


# =========================================================== property tests: nothing but SpError

def _only_scene_errors(path: Path, *, world: bool = True) -> None:
    """Load ``path``; when it loads, build its collision world. Only SpError may come out, and a
    SceneError must name the file."""
    try:
        asm = sp.load(path)
    except SpError as e:
        assert path.name in str(e), str(e)
        return
    if world:
        from sp.world import World
        try:
            World(asm)
        except SpError:
            pass


@settings(max_examples=160, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), suffix=st.sampled_from([".obj", ".off", ".ply", ".stl"]),
       how=st.sampled_from(["tokens", "lines"]))
def test_mutated_mesh_files_give_only_scene_errors(rng, suffix, how, tmp_path_factory):
    text = R.box_mesh_texts()[suffix]
    text = R.mutate_text(text, rng, extreme=False) if how == "tokens" else R.mutate_lines(text, rng)
    f = tmp_path_factory.mktemp("mesh") / f"m{suffix}"
    f.write_bytes(text.encode("utf-8", "replace"))
    with R.deadline(30):
        _only_scene_errors(f)


@settings(max_examples=80, **PROPERTY)
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".obj", ".off", ".ply", ".stl", ".glb"]))
def test_random_bytes_as_mesh_files_give_only_scene_errors(data, suffix, tmp_path_factory):
    f = tmp_path_factory.mktemp("mesh") / f"r{suffix}"
    f.write_bytes(data)
    with R.deadline(30):
        _only_scene_errors(f, world=False)


@pytest.mark.slow
@settings(max_examples=200, phases=NO_SHRINK, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), suffix=st.sampled_from([".obj", ".off", ".ply", ".stl"]))
def test_mesh_files_with_extreme_numbers_give_only_scene_errors(rng, suffix, tmp_path_factory):
    text = R.mutate_text(R.box_mesh_texts()[suffix], rng, extreme=True)
    f = tmp_path_factory.mktemp("mesh") / f"m{suffix}"
    f.write_bytes(text.encode("utf-8", "replace"))
    with R.deadline(30):
        _only_scene_errors(f, world=False)


def _manifest_case(tmp: Path, rng, *, typed: bool, as_json: bool) -> Path:
    _box_folder(tmp)
    doc = R.mutate_tree(R.MANIFEST_VALID, rng, typed=typed, extreme=False, no_none=not as_json,
                        keys=R._MANIFEST_KEYS)
    if as_json:
        return _write(tmp, "scene.json", json.dumps(doc))
    return _write(tmp, "scene.toml", R.toml_dumps(doc))


@settings(max_examples=120, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), as_json=st.booleans())
def test_mutated_manifests_of_the_right_types_give_only_scene_errors(rng, as_json, tmp_path_factory):
    """Every value keeps its JSON type (numbers stay numbers, lists keep their length)."""
    f = _manifest_case(tmp_path_factory.mktemp("man"), rng, typed=True, as_json=as_json)
    with R.deadline(30):
        _only_scene_errors(f)


@settings(max_examples=120, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), as_json=st.booleans())
def test_manifest_text_mutations_give_only_scene_errors(rng, as_json, tmp_path_factory):
    tmp = _box_folder(tmp_path_factory.mktemp("man"))
    text = json.dumps(R.MANIFEST_VALID) if as_json else R.toml_dumps(R.MANIFEST_VALID)
    f = _write(tmp, "scene.json" if as_json else "scene.toml", R.mutate_text(text, rng, extreme=False))
    with R.deadline(30):
        _only_scene_errors(f)


@pytest.mark.slow
@settings(max_examples=150, phases=NO_SHRINK, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), as_json=st.booleans())
def test_mutated_manifests_of_any_types_give_only_scene_errors(rng, as_json, tmp_path_factory):
    f = _manifest_case(tmp_path_factory.mktemp("man"), rng, typed=False, as_json=as_json)
    with R.deadline(30):
        _only_scene_errors(f)


def _only_robot_errors(path: Path) -> None:
    from sp.errors import RobotError
    from sp.robot import Robot
    try:
        with R.deadline(20):
            Robot.from_urdf(path)
    except RobotError as e:
        assert path.name in str(e), str(e)


@settings(max_examples=8, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_urdf_with_mutated_numbers_gives_only_robot_errors(rng, tmp_path_factory):
    """Numbers in the URDF's numeric attributes replaced (edges of float64, nan, inf, too few or
    too many); Robot.from_urdf is slow (FK of 4096 configurations), so few examples here."""
    f = _write(tmp_path_factory.mktemp("urdf"), "r.urdf", R.mutate_xml(R.SMALL_URDF, rng, numeric_only=True))
    _only_robot_errors(f)


@settings(max_examples=25, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_urdf_text_mutations_give_only_robot_errors(rng, tmp_path_factory):
    f = _write(tmp_path_factory.mktemp("urdf"), "r.urdf", R.mutate_text(R.SMALL_URDF, rng))
    _only_robot_errors(f)


@pytest.mark.slow
@settings(max_examples=150, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_urdf_structure_mutations_give_only_robot_errors(rng, tmp_path_factory):
    """Elements and attributes deleted, duplicated, link names swapped. Slow; and it can make a
    joint cycle, which hangs (test_urdf_joint_cycle_is_an_error_not_a_hang): that shows here as a
    failed deadline."""
    f = _write(tmp_path_factory.mktemp("urdf"), "r.urdf", R.mutate_xml(R.SMALL_URDF, rng))
    _only_robot_errors(f)


def _only_plan_errors(asm, path: Path) -> None:
    """Read the plan; when it reads, check it: a PlanError naming the file, or a report."""
    try:
        p = Plan.load(path)
    except PlanError as e:
        assert path.name in str(e), str(e)
        return
    with R.deadline(60):
        rep = check(asm, p)
    assert isinstance(rep.ok, bool) and (rep.ok or rep.problems), rep  # a rejection says why


@settings(max_examples=60, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_mutated_plans_of_the_right_types_give_only_plan_errors_or_reports(rng, small_plan, tmp_path_factory):
    asm, valid = small_plan
    doc = R.mutate_tree(valid, rng, typed=True, extreme=False)
    f = _write(tmp_path_factory.mktemp("plan"), "p.json", json.dumps(doc))
    _only_plan_errors(asm, f)


@settings(max_examples=80, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_plan_text_mutations_give_only_plan_errors_or_reports(rng, small_plan, tmp_path_factory):
    asm, valid = small_plan
    f = _write(tmp_path_factory.mktemp("plan"), "p.json",
               R.mutate_text(json.dumps(valid, indent=1), rng, extreme=False).encode("utf-8", "replace"))
    _only_plan_errors(asm, f)


@pytest.mark.slow
@settings(max_examples=150, phases=NO_SHRINK, **PROPERTY)
@given(rng=st.randoms(use_true_random=False))
def test_mutated_plans_of_any_types_give_only_plan_errors_or_reports(rng, small_plan, tmp_path_factory):
    """From an incomplete plan (the last step cut, its part unresolved): its unresolved entries
    mutated, then any value of the whole plan, by values of any type."""
    asm, valid = small_plan
    base = json.loads(json.dumps(valid))
    last = base["steps"].pop()
    base["complete"] = False
    base["unresolved"] = [{"part": last["part"], "reason": "blocked", "blocked_by": [base["steps"][0]["part"]],
                           "tried": ["straight +x"]}]
    keys = ("part", "parts", "reason", "blocked_by", "tried")
    base["unresolved"] = R.mutate_tree(base["unresolved"], rng, keys=keys)   # where the bugs are
    doc = R.mutate_tree(base, rng, keys=keys + ("target", "robot", "joints", "units"))
    f = _write(tmp_path_factory.mktemp("plan"), "p.json", json.dumps(doc))
    _only_plan_errors(asm, f)


_SP_CORPUS = [p.read_text() for p in sorted((REPO / "tests" / "data" / "sp").rglob("*.sp"))
              if p.stat().st_size < 6000]
_IGES_CORPUS = [p.read_text() for p in sorted((REPO / "tests" / "data" / "iges").glob("*.igs"))
                if p.stat().st_size < 6000]


@settings(max_examples=40, **PROPERTY)
@given(rng=st.randoms(use_true_random=False), kind=st.sampled_from(["sp", "iges"]))
def test_mutated_scenes_that_load_also_mesh_or_fail_with_a_scene_error(rng, kind, tmp_path_factory):
    """test_kr.py and test_iges.py fuzz the readers; this goes on to the mesh layer and the world
    (erosion, FCL, the overlap allowances) with what the readers let through."""
    base = rng.choice(_SP_CORPUS if kind == "sp" else _IGES_CORPUS)
    text = R.mutate_text(base, rng, extreme=False)
    f = tmp_path_factory.mktemp("scene") / ("s.sp" if kind == "sp" else "s.igs")
    f.write_bytes(text.encode("latin-1", "replace"))
    with R.deadline(60):
        _only_scene_errors(f)


# =========================================================== geometry: degenerate and unlucky input

def _plan_and_check(asm, **opts):
    p = plan(asm, check=True, reproducible=True, **opts)
    rep = check(asm, p)
    assert rep.ok, rep.problems
    return p


def test_coincident_faces_touch_and_do_not_overlap():
    """Two blocks sharing a face, a third on top sharing another: touching is not interference;
    each leaves by a move that slides along the shared face or away from it."""
    asm = m.Assembly((m.Part("a", G.box([0, 0, 0], [1, 1, 1])), m.Part("b", G.box([1, 0, 0], [2, 1, 1])),
                      m.Part("c", G.box([0, 0, 1], [2, 1, 1.5]))))
    from sp.world import World
    w = World(asm)
    assert w.overlapping_pairs() == [] and w.allowances == {}
    assert w.is_valid("b", g.pose([0, 0.3, 0]))            # sliding along the shared face
    assert not w.is_valid("b", g.pose([-2 * w.tolerance, 0, 0]))  # pushed into it
    p = _plan_and_check(asm)
    assert p.complete


def test_zero_thickness_walls_vanish_as_regularised_csg_says():
    """A pocket whose top is the block's top face (a wall of zero thickness over it) is open, and two
    pockets that share a face are one: the mesher follows regularised CSG (no zero-thickness skin
    or wall is left), nominal and eroded meshes are closed, and the parts in the pockets leave."""
    from sp.mesh import part_mesh
    from sp.world import World
    blk = G.box([0, 0, 0], [2, 1, 1])
    c1, c2 = G.box([0.25, 0.25, 0.25], [1.0, 0.75, 1.0]), G.box([1.0, 0.25, 0.25], [1.75, 0.75, 1.0])
    base = m.Part("base", m.Difference(m.Difference(blk, c1), c2))
    for e in (0.0, 1e-4):
        mesh = part_mesh(base, erosion=e)
        assert mesh.is_watertight and mesh.is_winding_consistent
    assert part_mesh(base).volume == pytest.approx(2 - 2 * 0.75 * 0.5 * 0.75, rel=1e-9)
    asm = m.Assembly((base, m.Part("p1", c1), m.Part("p2", c2)))
    w = World(asm)
    assert w.overlapping_pairs() == []
    w.remove("p2")
    assert w.check_motion("p1", g.IDENTITY, g.pose([0.5, 0, 0])).valid  # no wall between the pockets
    p = _plan_and_check(asm)
    assert p.complete and [s.part for s in p.steps][-1] == "base"


def test_the_blocks_model_base_with_its_zero_thickness_wall_meshes_closed():
    """The blocks model's base has a wall of zero thickness between a bolt hole and the inblock
    pocket; its nominal and eroded meshes are closed manifolds."""
    from sp.mesh import part_mesh
    from sp.world import World
    asm = sp.load(BLOCKS)
    base = asm.part("base_1")
    tol = 1e-4 * World(asm).bounds.diagonal
    for e in (0.0, tol / 2):
        mesh = part_mesh(base, erosion=e)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0


def _two_blocks(overlap: float) -> m.Assembly:
    return m.Assembly((m.Part("a", G.box([0, 0, 0], [1, 1, 1])),
                       m.Part("b", G.box([1 - overlap, 0, 0], [2 - overlap, 1, 1]))))


def test_parts_that_overlap_as_assembled_get_an_allowance_and_a_warning(caplog):
    from sp.world import World
    asm = _two_blocks(0.02)
    with caplog.at_level(logging.WARNING, logger="sp"):
        w = World(asm)
    assert any("overlap in the assembled state" in r.getMessage() for r in caplog.records)
    assert list(w.allowances) == [("a", "b")] and 0.015 < w.allowances[("a", "b")] < 0.03
    assert w.is_valid("b", g.IDENTITY)                                    # as assembled: allowed
    assert w.check_motion("b", g.IDENTITY, g.pose([0.5, 0, 0])).valid      # leaving: allowed
    assert w.check_motion("b", g.IDENTITY, g.pose([0, 0.5, 0])).valid      # keeping the overlap
    assert not w.check_motion("b", g.IDENTITY, g.pose([-0.05, 0, 0])).valid  # deepening: refused
    p = _plan_and_check(asm)
    assert p.complete


def test_parts_that_overlap_grossly_are_refused_with_the_pair_and_the_depth(caplog):
    """An overlap deeper than a tenth of the smaller part (0.5 of 1): a fault of the model, not of
    its tessellation. The world gives it no allowance and says so; sp plan refuses the scene with
    one message naming the pair and the measured depth."""
    from sp.world import World
    asm = _two_blocks(0.5)
    with caplog.at_level(logging.WARNING, logger="sp"):
        w = World(asm)
    assert any(re.search(r"overlap by about 0\.[45]\d*", r.getMessage()) and "no allowance" in r.getMessage()
               for r in caplog.records)
    assert w.allowances == {} and not w.is_valid("b", g.IDENTITY)
    assert list(w.gross_overlaps) == [("a", "b")] and w.gross_overlaps[("a", "b")] == pytest.approx(0.5, rel=0.06)
    with pytest.raises(PlanningError, match=r"parts a and b overlap by about 0\.[45]"):
        plan(asm)


def _scaled(asm: m.Assembly, s: float) -> m.Assembly:
    T = np.diag([s, s, s, 1.0])
    return dataclasses.replace(asm, parts=tuple(dataclasses.replace(p, solid=g.transformed(p.solid, T))
                                                for p in asm.parts))


def _small_bolted() -> m.Assembly:
    return G.bolted_assembly(1, faces=1, max_plates=1, max_bolts=1)


@pytest.mark.parametrize("s", [1e-6, 1e6], ids=["1e-6", "1e6"])
def test_tiny_and_huge_scales_plan_and_check(s):
    """The same plan at any scale: a small bolted assembly scaled by 1e-6 and 1e6 (the blocks model
    at both scales is the slow test below)."""
    asm = _small_bolted()
    ref = _plan_and_check(asm)
    p = _plan_and_check(_scaled(asm, s))
    assert p.complete and [st_.part for st_ in p.steps] == [st_.part for st_ in ref.steps]
    assert p.tolerance == pytest.approx(ref.tolerance * s, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("s", [1e-6, 1e6], ids=["1e-6", "1e6"])
def test_the_blocks_model_at_tiny_and_huge_scales_plans_and_checks(s):
    asm = sp.load(BLOCKS)
    ref = plan(asm, reproducible=True)
    p = _plan_and_check(_scaled(asm, s))
    assert p.complete and [x.part for x in p.steps] == [x.part for x in ref.steps]


def test_tiny_scale_does_not_create_false_interference():
    from sp.world import World
    w = World(_scaled(sp.load(BLOCKS), 1e-6), allow_initial_overlap=False)
    assert w.overlapping_pairs() == []


@pytest.mark.parametrize("s", [1e-9, 1e10], ids=["1e-9", "1e10"])
def test_mesh_volume_is_right_at_extreme_scales(s):
    from sp.mesh import mesh_volume
    base = sp.load(BLOCKS).part("base_1")
    v0 = mesh_volume(base)
    try:
        v = mesh_volume(dataclasses.replace(base, solid=g.transformed(base.solid, np.diag([s, s, s, 1.0]))))
    except SceneError:
        return
    assert v == pytest.approx(v0 * s ** 3, rel=1e-3, abs=0)


def test_a_mesh_with_a_missing_face_is_repaired_and_says_so(tmp_path, caplog):
    lines = R.box_mesh_texts()[".obj"].splitlines()
    f = _write(tmp_path, "open.obj", "\n".join(lines[:-1]) + "\n")
    with caplog.at_level(logging.INFO, logger="sp"):
        asm = sp.load(f)
    assert any("repaired the mesh" in r.getMessage() and "filled holes" in r.getMessage() for r in caplog.records)
    mesh = asm.parts[0].mesh
    import trimesh
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    assert tm.is_watertight and tm.volume == pytest.approx(1.0)


@pytest.mark.parametrize("text,what", [
    (SHEET, "4 open edges"),
    ("\n".join(R.box_mesh_texts()[".obj"].splitlines()[:-6]) + "\n", "8 open edges"),
    (R.box_mesh_texts()[".obj"] + "v 0.5 0.5 2\nf 5 6 9\n", "1 edges shared by more than two faces"),
], ids=["open sheet", "half a cube", "a fin on a cube"])
def test_a_mesh_that_cannot_be_closed_is_read_as_a_surface_with_a_warning_that_says_why(text, what, tmp_path,
                                                                                          caplog):
    f = _write(tmp_path, "bad.obj", text)
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = sp.load(f)
    assert not asm.parts[0].mesh.closed
    assert any(re.search(rf"bad\.obj: the mesh is not closed.*{what}.*read as a surface", r.getMessage())
               for r in caplog.records)


# =========================================================== limits: time limit, Ctrl-C, atomic writes

def _ring(tmp_path: Path, **kw) -> Path:
    f = tmp_path / "ring.sp"
    f.write_text(kr.dumps(G.ring_on_closed_bar(**kw)))
    return f


TIME_LIMIT = 1.0
PLANNER_CHAINS = ["straight", "straight,axis-path", "straight,rrtconnect", "straight,ompl-r3",
                  "straight,kpiece1", "straight,rrtstar", "straight,bitstar", "straight,axis-path,rrtconnect"]
"""In-process chains (every OMPL planner but PRM was measured by hand; sp refuses PRM: below)."""


@pytest.mark.parametrize("chain", PLANNER_CHAINS)
def test_time_limit_is_honoured_by_every_planner_on_an_unsolvable_scene(chain):
    """A ring on a closed bar cannot come apart: with a time limit of 1 s every planner chain
    returns an incomplete plan that passes the check, the ring and the bar unresolved, within the
    limit plus a margin (the search's own seconds; the collision world and the check come on top:
    see the command's test below)."""
    asm = G.ring_on_closed_bar()
    p = plan(asm, planners=tuple(chain.split(",")), time_limit=TIME_LIMIT, check=True)
    assert not p.complete and {x for u in p.unresolved for x in u.parts} == {"bar", "ring"}
    # the feature under test is a time limit: sp's own account of its seconds must keep to it (the
    # machine's speed is not measured here: no wall-clock bound on imports, the world or the check)
    assert p.stats["seconds"] < TIME_LIMIT + 1.0, p.stats["seconds"]
    if chain != "straight":   # straight alone finishes (blocked) long before the limit
        assert p.stats["seconds"] >= TIME_LIMIT * 0.9 and {u.reason for u in p.unresolved} == {"timeout"}


def test_time_limit_from_the_command_writes_an_incomplete_plan_and_exits_2(tmp_path):
    scene = _ring(tmp_path)
    out = tmp_path / "ring.plan.json"
    # on the work clock (--reproducible): the limit is collision work, so what is asserted is sp's
    # keeping to it, not the machine's speed (a wall-clock run of this once took 2.6 s under a load
    # that made every test three times slower)
    r = sp_cmd("-q", "plan", scene, "-o", out, "--planner", "straight,axis-path,rrtconnect",
               "--plan-time-limit", TIME_LIMIT, "--reproducible")
    assert r.returncode == 2, r.stderr
    d = json.loads(out.read_text())
    assert not d["complete"] and {u["reason"] for u in d["unresolved"]} == {"timeout"}
    assert d["stats"]["reproducible"] is True
    assert TIME_LIMIT * 0.9 <= d["stats"]["work_seconds"] < TIME_LIMIT + 0.1, d["stats"]["work_seconds"]
    assert sp_cmd("check", scene, out).returncode == 0


def test_prm_honours_the_time_limit(tmp_path):
    scene = _ring(tmp_path)
    try:
        r = sp_cmd("-q", "plan", scene, "-o", tmp_path / "p.json", "--planner", "straight,prm",
                   "--plan-time-limit", "1", timeout=7)
    except subprocess.TimeoutExpired:
        pytest.fail("sp plan --planner prm hangs")
    assert r.returncode in (1, 2), r.stderr


def test_a_time_out_is_reported_as_timeout_not_as_blocked(monkeypatch):
    """The time limit running out inside the choice of an approach (a regression: the parts were
    reported 'blocked', with the blockers of half-made tries)."""
    from sp import search
    calls = {"n": 0}

    def time_up(self):
        calls["n"] += 1
        return calls["n"] > 1   # the limit runs out just after the search starts

    monkeypatch.setattr(search.Search, "time_up", time_up)
    p = plan(sp.load(BLOCKS), time_limit=1.0)
    assert not p.complete and {u.reason for u in p.unresolved} == {"timeout"}


def test_an_ompl_time_out_is_reported_as_timeout():
    """OMPL spending the whole time limit: the parts are 'timeout', not 'inseparable' (a
    regression: the straight blocking graph's verdict was reported)."""
    p = plan(G.ring_on_closed_bar(), planners=("straight", "rrtconnect"), time_limit=1.5)
    assert not p.complete and {u.reason for u in p.unresolved} == {"timeout"}


def test_ctrl_c_writes_the_partial_plan_marked_incomplete(tmp_path):
    """SIGINT to ``sp plan`` while OMPL works on two rings on closed bars, after the three free
    blocks have left: exit 2, and the output file is the partial plan (incomplete, the blocks'
    steps, the rest unresolved as 'timeout') that ``sp check`` accepts."""
    scene = tmp_path / "rings.sp"
    scene.write_text(kr.dumps(G.ring_on_closed_bar(pairs=2, free_blocks=3)))
    out = tmp_path / "rings.plan.json"
    p = subprocess.Popen([sys.executable, "-m", "sp.cli", "plan", scene, "-o", out, "--planner",
                          "straight,rrtconnect", "--time-limit", "120"], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        # the free blocks leave in the first seconds; OMPL then works up to 10 s on each of the
        # four parts of the rings
        time.sleep(6.0)
        assert p.poll() is None, "finished before the interrupt"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)  # a guard against a hang (sp stops within a second or so)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 2, err
    assert "interrupted: wrote the partial plan" in err and "Traceback" not in err
    d = json.loads(out.read_text())
    assert not d["complete"]
    assert {s["part"] for s in d["steps"]} <= {"free_1", "free_2", "free_3"}
    assert {u["reason"] for u in d["unresolved"]} == {"timeout"}
    r = sp_cmd("check", scene, out)
    assert r.returncode == 0 and "incomplete" in r.stderr


class _Interrupt:
    """A progress callback that raises KeyboardInterrupt (as Ctrl-C does) at the n-th event of a
    kind."""

    def __init__(self, kind: str, n: int):
        self.kind, self.n, self.seen = kind, n, 0

    def __call__(self, e):
        if e.kind == self.kind:
            self.seen += 1
            if self.seen == self.n:
                raise KeyboardInterrupt


@pytest.mark.parametrize("op", ["disassembly", "assembly", "repair"])
def test_an_interruption_gives_a_checked_partial_plan(op):
    asm = sp.load(BLOCKS)
    opts = {"target": "inblock_1"} if op == "repair" else {}
    with pytest.raises(PlanInterrupted) as ei:
        plan(asm, operation=op, check=True, progress=_Interrupt("step", 2), **opts)
    p = ei.value.plan
    assert not p.complete and p.operation == op
    removed = [x for s in p.steps for x in s.parts]
    assert len(removed) == 2
    left = {x for u in p.unresolved for x in u.parts}
    assert all(u.reason == "timeout" for u in p.unresolved)
    if op == "disassembly":
        assert left == set(asm.names) - set(removed)
    rep = check(asm, Plan.loads(p.dumps()))
    assert rep.ok, rep.problems


def test_an_interruption_during_the_final_check_still_gives_the_partial_plan(monkeypatch):
    import sp.check as P
    real = P.check
    calls = {"n": 0}

    def check_once_interrupted(*a, **k):
        calls["n"] += 1
        if calls["n"] == 1:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(P, "check", check_once_interrupted)
    try:
        with pytest.raises(PlanInterrupted):
            plan(_small_bolted(), check=True)
    except KeyboardInterrupt:  # what happens now: pytest must not take it for the user's Ctrl-C
        pytest.fail("a bare KeyboardInterrupt came out of sp.search.plan")


def test_an_interruption_after_some_steps_were_checked_keeps_the_checked_prefix(monkeypatch):
    """Ctrl-C during the self-check once 3 steps are verified: the partial plan is those 3 steps,
    marked incomplete, and it passes an independent check."""
    import sp.check as P
    real = P.check
    calls = {"n": 0}

    def check_interrupted_after_three(*a, **k):
        calls["n"] += 1
        if calls["n"] > 1:
            return real(*a, **k)
        inner = k.get("on_verified")

        def on_verified(n):
            if inner is not None:
                inner(n)
            if n >= 3:
                raise KeyboardInterrupt
        return real(*a, **{**k, "on_verified": on_verified})

    monkeypatch.setattr(P, "check", check_interrupted_after_three)
    asm = _small_bolted()
    with pytest.raises(PlanInterrupted) as e:
        plan(asm, check=True)
    partial = e.value.plan
    assert not partial.complete and len(partial.steps) == 3
    assert real(asm, Plan.loads(partial.dumps())).ok


def test_a_failed_write_never_leaves_half_a_plan(tmp_path, monkeypatch):
    """The write fails half-way (disk full): the previous plan file is untouched and no temporary
    file is left behind."""
    p = plan(_small_bolted(), reproducible=True)
    out = tmp_path / "plan.json"
    out.write_text("previous good plan\n")
    real = os.fdopen

    class Half:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()
            return False

        def write(self, data):
            self.f.write(data[: len(data) // 2])
            raise OSError(28, "No space left on device")

        def __getattr__(self, k):
            return getattr(self.f, k)

    monkeypatch.setattr(os, "fdopen", lambda fd, *a, **k: Half(real(fd, *a, **k)))
    with pytest.raises(OSError):
        p.save(out)
    monkeypatch.undo()
    assert out.read_text() == "previous good plan\n"
    assert [x.name for x in tmp_path.iterdir()] == ["plan.json"]
    # and a failed rename leaves it too
    monkeypatch.setattr(os, "replace", lambda *a: (_ for _ in ()).throw(OSError(5, "I/O error")))
    with pytest.raises(OSError):
        p.save(out)
    monkeypatch.undo()
    assert out.read_text() == "previous good plan\n" and [x.name for x in tmp_path.iterdir()] == ["plan.json"]
    p.save(out)
    assert Plan.load(out).dumps() == p.dumps()


def test_written_files_have_the_usual_mode(tmp_path):
    """The temporary file of an atomic write is made 0600; the plan keeps the mode a new file gets."""
    p = plan(_small_bolted(), reproducible=True)
    out = tmp_path / "plan.json"
    p.save(out)
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_plan_written_to_a_pipe_or_device_is_written_in_place(tmp_path):
    """``-o`` may name a named pipe or a device (``/dev/stdout``, ``/dev/null``): the plan goes
    through it, and it stays what it was (an atomic rename would put a plain file in its place)."""
    import stat
    import threading
    p = plan(_small_bolted(), reproducible=True)
    fifo = tmp_path / "plan.pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    p.save(fifo)
    reader.join(timeout=30)
    assert got and got[0].decode() == p.dumps()
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert [x.name for x in tmp_path.iterdir()] == ["plan.pipe"]


_KILL_WRITER = r"""
import sys, time
from pathlib import Path
from sp.io import atomic_write
out, n = Path(sys.argv[1]), int(sys.argv[2])
for k in range(n):
    atomic_write(out, (f'{k:08d}\n' * 200_000).encode())   # 1.8 MB, each write one complete version
"""


def test_a_killed_writer_never_leaves_half_a_file(tmp_path):
    """SIGKILL a process that rewrites a 1.8 MB file in a loop, at several moments: the file is
    always one complete version (all its lines the same), never a mix or a truncated one."""
    out = tmp_path / "f.txt"
    out.write_text("00000000\n" * 200_000)
    script = tmp_path / "w.py"
    script.write_text(_KILL_WRITER)
    for wait in (0.3, 0.5, 0.8, 1.1):
        p = subprocess.Popen([sys.executable, str(script), str(out), "100000"], cwd=REPO)
        time.sleep(wait)
        p.send_signal(signal.SIGKILL)
        p.wait()
        lines = out.read_text().splitlines()
        assert len(lines) == 200_000 and len(set(lines)) == 1
    # what a kill leaves is at most the temporary files, which never replace the real one
    left = [x.name for x in tmp_path.iterdir() if x.name not in ("f.txt", "w.py")]
    assert all(x.startswith(".f.txt.") and x.endswith(".tmp") for x in left)
