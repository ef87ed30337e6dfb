"""Hostile sizes (issue 8): a 200 MB file, a Boolean tree 100,000 deep, a polygon of a million
edges, a mesh of ten million triangles, a reference cycle. Each ends in a clear error or finishes,
within bounded memory, never a hang or a crash.

Each case runs the ``sp`` command in a process of its own under an address-space limit
(``RLIMIT_AS``) and a timeout, and looks at its exit status, wall time and peak memory.
The real sizes are too big for the default run: small stand-ins run here, the large ones are
``slow`` (and were run once by hand at full size; see the report of issue 8).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, SCENES

BLOCKS = SCENES / "blocks_model.sp"
MiB = 2 ** 20
GiB = 2 ** 30


_PEAK = r"""
import os, resource, sys, json, time, subprocess
mem, timeout, args = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3:]
def limit():
    resource.setrlimit(resource.RLIMIT_AS, (mem, mem))
t0 = time.monotonic()
p = subprocess.Popen([sys.executable, "-m", "sp.cli", *args], preexec_fn=limit,
                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
try:
    _, err = p.communicate(timeout=timeout)
    rc = p.returncode
except subprocess.TimeoutExpired:
    p.kill(); _, err = p.communicate(); rc = "timeout"
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(json.dumps({"rc": rc, "wall": time.monotonic() - t0, "peak_mib": peak, "err": err.decode(errors="replace")}))
"""


def measured(args, *, memory: int = 2 * GiB, timeout: float = 120) -> dict:
    """Run ``sp ARGS`` under an address-space limit of ``memory`` bytes and a timeout: its exit
    status (``"timeout"`` when killed), wall seconds, peak resident memory (MiB) and stderr. The
    ``sp`` process is the only child of a fresh helper, whose RUSAGE_CHILDREN is then its own."""
    r = subprocess.run([sys.executable, "-c", _PEAK, str(memory), str(timeout), *map(str, args)], cwd=REPO,
                       capture_output=True, text=True, timeout=timeout + 60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def clean_error(r: dict) -> str:
    """The one-line error of a run that ended in one (exit 1, no traceback, no internal error)."""
    assert r["rc"] == 1, r
    assert "Traceback" not in r["err"] and "internal error" not in r["err"], r["err"][-2000:]
    lines = [ln for ln in r["err"].splitlines() if ln.strip()]
    assert lines and lines[-1].startswith("sp: error: "), r["err"][-2000:]
    return lines[-1]


def _sparse(path: Path, size: int, head: bytes = b"") -> Path:
    """A file of ``size`` bytes: ``head``, then zeros that take no disk (a sparse file)."""
    path.write_bytes(head)
    with open(path, "r+b") as f:
        f.truncate(size)
    return path


# ============================================================================= a 200 MB file

def test_a_200_mb_sp_file_is_refused_before_it_is_read(tmp_path):
    f = _sparse(tmp_path / "big.sp", 200 * MiB)
    r = measured(["info", f], memory=1 * GiB, timeout=60)
    line = clean_error(r)
    assert "file is 200 MiB; .sp files are read up to 64 MiB" in line
    assert r["peak_mib"] < 400, r


def test_a_200_mb_iges_file_is_refused_by_the_command_in_bounded_memory(tmp_path):
    """A valid IGES file followed by 200 MB of padding: refused from its size (like .sp)."""
    f = _sparse(tmp_path / "big.igs", 200 * MiB, (REPO / "tests" / "data" / "iges" / "tree_180.igs").read_bytes())
    r = measured(["info", f, "--json"], memory=1 * GiB, timeout=60)
    line = clean_error(r)
    assert "big.igs" in line and "file is 200 MiB; IGES files are read up to 64 MiB" in line
    assert r["peak_mib"] < 400, r


@pytest.mark.slow
def test_a_200_mb_obj_file_of_padding_is_a_clean_error(tmp_path):
    f = _sparse(tmp_path / "big.obj", 200 * MiB, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    r = measured(["info", f], memory=2 * GiB, timeout=120)
    # the one triangle is read (a flat surface, since open meshes are accepted) or the file refused
    assert r["rc"] == 0 or "big.obj" in clean_error(r), r
    assert r["peak_mib"] < 1200, r


def test_an_iges_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    from sp.errors import SceneError
    from sp.formats import iges
    f = _sparse(tmp_path / "big.igs", 200 * MiB, (REPO / "tests" / "data" / "iges" / "tree_180.igs").read_bytes())

    def no_reading(self, *a, **k):
        raise AssertionError(f"{self} was read")

    monkeypatch.setattr(Path, "read_bytes", no_reading)
    monkeypatch.setattr(Path, "read_text", no_reading)
    with pytest.raises(SceneError, match="MiB"):
        iges.read(f)


# ============================================================================= deep Boolean trees

def _deep_row(n: int) -> str:
    """A Boolean tree ``n`` deep: ``n + 1`` distinct unit boxes in a row, united one by one."""
    items = [f"lexsolid(polygon([line(start({k},0,0),end({k + 1},0,0)),line(start({k + 1},0,0),end({k + 1},1,0)),"
             f"line(start({k + 1},1,0),end({k},1,0)),line(start({k},1,0),end({k},0,0))]),0,0,1)" for k in range(n + 1)]
    return "p(" + "union(" * n + items[0] + "".join("," + it + ")" for it in items[1:]) + ").\n"


def test_a_deep_boolean_tree_is_planned_in_bounded_memory(tmp_path):
    """A stand-in of the 100,000-deep tree: 1,000 deep, through the whole of ``sp plan`` (read,
    mesh, plan, check). ``test_kr.py`` reads and writes 100,000 deep."""
    f = tmp_path / "deep.sp"
    f.write_text(_deep_row(1000))
    r = measured(["-q", "plan", f, "-o", tmp_path / "deep.plan.json"], memory=2 * GiB, timeout=300)
    assert r["rc"] == 0, r["err"][-2000:]
    assert r["peak_mib"] < 1500, r


def test_a_100000_deep_boolean_tree_is_refused_with_the_stated_limit(tmp_path):
    """100,001 boxes united 100,000 deep: beyond MAX_CSG_DEPTH, refused before it is parsed (the
    timeout only guards against a hang; see benchmarks/ for timings)."""
    from sp.formats.kr import MAX_TERM_DEPTH
    f = tmp_path / "deep.sp"
    f.write_text(_deep_row(100_000))
    r = measured(["-q", "plan", f, "-o", tmp_path / "deep.plan.json"], memory=2 * GiB, timeout=120)
    line = clean_error(r)
    assert f"deep.sp:1:{len('p(') + len('union(') * (MAX_TERM_DEPTH - 1) + len('union(')}" in line
    assert f"terms nested more than {MAX_TERM_DEPTH} deep" in line


_SQUARE = ("lexsolid(polygon([line(start(0,0,0),end(1,0,0)),line(start(1,0,0),end(1,1,0)),"
           "line(start(1,1,0),end(0,1,0)),line(start(0,1,0),end(0,0,0))]),0,0,1)")


@pytest.mark.parametrize("depth", [5_000, 100_000])
def test_one_lexsolid_united_with_itself_deeply_is_one_solid_or_a_clear_error(tmp_path, depth):
    """The case of issue 17: ``p(union(s, union(s, ... s)))`` with ``s`` one lexsolid. 5,000 deep:
    within the limits, and the union of n copies of one solid is that solid (volume 1). 100,000
    deep: the stated error, and no RecursionError or crash."""
    f = tmp_path / "self.sp"
    f.write_text("partlist([p]).\np(" + "union(s," * depth + "s" + ")" * depth + ").\ns(" + _SQUARE + ").\n")
    r = measured(["info", f, "--json"], memory=2 * GiB, timeout=300)
    if depth == 5_000:
        assert r["rc"] == 0, r["err"][-2000:]
    else:
        assert "self.sp:2:" in clean_error(r) and "nested more than" in r["err"]


def test_a_union_chain_takes_each_operand_once():
    """Union and intersection are idempotent: a chain that names one solid 5,000 times is one
    operand to manifold3d (a batch of 5,000 copies costs about n^2), and a chain over shared
    subtrees (2^60 paths) is one operand, not an exponential walk."""
    from sp import mesh
    from sp import model as mm
    from sp.formats import kr
    s = kr.loads("s(" + _SQUARE + ").\n").parts[0].solid
    node = s
    for _ in range(5_000):
        node = mm.Union(s, node)
    assert mesh.operands(node) == ("add", None, [s])
    assert mesh.solid_manifold(node).volume() == pytest.approx(1.0)
    node = s
    for _ in range(60):
        node = mm.Intersection(node, node)
    assert mesh.operands(node) == ("intersect", None, [s])
    assert mesh.tree_depth(node) == 60 and len(mm.primitives(node)) == 1
    assert mesh.solid_manifold(node).volume() == pytest.approx(1.0)


def test_the_mesher_refuses_a_tree_beyond_its_limits():
    """A model built in Python (no reader in between): the mesher applies the same limits."""
    from sp import mesh
    from sp import model as mm
    from sp.errors import SceneError
    from sp.formats import kr
    s = kr.loads("s(" + _SQUARE + ").\n").parts[0].solid
    node = s
    for _ in range(mesh.MAX_CSG_DEPTH + 1):
        node = mm.Difference(node, s)
    with pytest.raises(SceneError, match=f"nests Boolean operations {mesh.MAX_CSG_DEPTH + 1} deep"):
        mesh.solid_manifold(node)
    part = mm.Part("plate", solid=node)
    with pytest.raises(SceneError, match="deep") as info:
        mesh.part_manifold(part)
    assert info.value.entity == "plate"
    boxes = [mm.Block(np.ones(3), np.array([2.0 * i, 0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
             for i in range(mesh.MAX_CSG_PRIMITIVES + 1)]
    while len(boxes) > 1:  # a balanced tree: shallow, but too many primitives
        boxes = [mm.Union(a, b) for a, b in zip(boxes[::2], boxes[1::2])] + boxes[len(boxes) // 2 * 2:]
    with pytest.raises(SceneError, match=f"has {mesh.MAX_CSG_PRIMITIVES + 1} primitives"):
        mesh.solid_manifold(boxes[0])


def _iges_chain(depth: int) -> str:
    """An IGES sphere (DE 1) united with itself ``depth`` deep in one 180 tree (postfix)."""
    sys.path.insert(0, str(REPO / "tests"))
    from test_iges import build
    items = ["-1"] + ["-1", "1"] * depth
    return build([(158, "1.", {"status": "00010000"}), (180, f"{len(items)}," + ",".join(items), {})])


def test_an_iges_tree_at_the_depth_limit_is_read_and_one_beyond_is_refused(tmp_path):
    from sp.errors import SceneError
    from sp.formats import iges
    from sp.mesh import MAX_CSG_DEPTH, tree_depth
    f = tmp_path / "deep.igs"
    f.write_text(_iges_chain(MAX_CSG_DEPTH))
    asm = iges.read(f)
    assert [tree_depth(p.solid) for p in asm.parts] == [MAX_CSG_DEPTH]
    f.write_text(_iges_chain(MAX_CSG_DEPTH + 1))
    with pytest.raises(SceneError, match=f"nest more than {MAX_CSG_DEPTH} deep") as info:
        iges.read(f)
    assert "deep.igs" in str(info.value) and info.value.entity is not None


def test_a_100000_deep_iges_tree_is_a_clean_error(tmp_path):
    f = tmp_path / "deep.igs"
    f.write_text(_iges_chain(100_000))
    r = measured(["info", f], memory=2 * GiB, timeout=300)
    assert "nest more than" in clean_error(r) and "deep.igs" in r["err"]


# ============================================================================= a polygon of many edges

def _staircase(n: int) -> list[tuple[int, int]]:
    """A simple polygon of ``2 n + 2`` edges: a staircase of ``n`` steps, closed by two long edges."""
    pts = []
    for k in range(n):
        pts += [(k, k), (k + 1, k)]
    return pts + [(n, n), (0, n)]


def _polygon_scene(pts) -> str:
    items = ",".join(f"line(start({a[0]!r},{a[1]!r},0),end({b[0]!r},{b[1]!r},0))"
                     for a, b in zip(pts, pts[1:] + pts[:1]))
    return f"partlist([p]).\np(lexsolid(c, 0, 0, 1)).\nc(polygon([{items}])).\n"


def test_a_polygon_of_many_edges_is_planned_in_bounded_memory(tmp_path):
    f = tmp_path / "poly.sp"
    f.write_text(_polygon_scene(_staircase(1000)))
    r = measured(["-q", "plan", f, "-o", tmp_path / "poly.plan.json"], memory=2 * GiB, timeout=300)
    assert r["rc"] == 0, r["err"][-2000:]


def _pairs_tested(pts) -> int:
    from sp.geometry import polygons as g  # the module whose edges_conflict the check calls
    calls = [0]
    real = g.edges_conflict

    def counting(*a):
        calls[0] += 1
        return real(*a)

    g.edges_conflict = counting
    try:
        assert g.polygon_self_intersection(np.array(pts, dtype=float)) is None
    finally:
        g.edges_conflict = real
    return calls[0]


@pytest.mark.parametrize("pts", [_staircase(2000),
                                 [(0.0, 0.0)] + [(k / 600, (k % 2) * 1e-3) for k in range(1, 600)] +
                                 [(1.0, 0.0), (1e6, 0.0), (1e6, 1e6), (0.0, 1e6)]],
                         ids=["staircase of 4002 edges", "604 edges packed in a corner"])
def test_the_self_intersection_check_tests_about_linearly_many_pairs(pts):
    n = len(pts)
    assert _pairs_tested(pts) <= 20 * n


@pytest.mark.slow
def test_a_polygon_of_a_million_edges_is_read_or_refused(tmp_path):
    f = tmp_path / "poly.sp"
    f.write_text(_polygon_scene(_staircase(500_000)))
    r = measured(["info", f], memory=8 * GiB, timeout=1800)
    assert r["rc"] == 0 or clean_error(r), r


# ============================================================================= many triangles

def sphere_obj(path: Path, triangles: int) -> Path:
    """A closed UV sphere of about ``triangles`` triangles, as OBJ."""
    s = int(np.sqrt(triangles / 2))
    th = np.linspace(0, np.pi, s + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, s, endpoint=False)
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    v = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1).reshape(-1, 3)
    v = np.vstack([v, [[0, 0, 1], [0, 0, -1]]])
    top, bot = len(v) - 2, len(v) - 1
    idx = np.arange((s - 1) * s).reshape(s - 1, s)
    a, b, c, d = idx[:-1], np.roll(idx[:-1], -1, 1), idx[1:], np.roll(idx[1:], -1, 1)
    f = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3),
                        np.stack([np.full(s, top), idx[0], np.roll(idx[0], -1)], -1),
                        np.stack([np.full(s, bot), np.roll(idx[-1], -1), idx[-1]], -1)])
    with open(path, "w") as fh:
        np.savetxt(fh, v, fmt="v %.7f %.7f %.7f")
        np.savetxt(fh, f + 1, fmt="f %d %d %d")
    return path


def test_a_mesh_of_many_triangles_is_planned_in_bounded_memory(tmp_path):
    """A stand-in of the ten-million-triangle mesh: 50,000 triangles through ``sp plan``."""
    f = sphere_obj(tmp_path / "ball.obj", 50_000)
    r = measured(["-q", "plan", f, "-o", tmp_path / "ball.plan.json"], memory=3 * GiB, timeout=300)
    assert r["rc"] == 0, r["err"][-2000:]
    assert r["peak_mib"] < 1500, r


@pytest.mark.slow
def test_a_mesh_of_two_million_triangles_is_planned_in_bounded_memory(tmp_path):
    """Measured by hand: 1 M triangles 24 s and 2.5 GiB, 2 M 56 s and 4.8 GiB (load, world, plan
    and check); 10 M: ``sp info`` 139 s, 6.9 GiB and FCL out of memory (see below)."""
    f = sphere_obj(tmp_path / "ball.obj", 2_000_000)
    r = measured(["-q", "plan", f, "-o", tmp_path / "ball.plan.json"], memory=8 * GiB, timeout=900)
    assert r["rc"] == 0 or clean_error(r), r


def test_a_collision_tree_that_fcl_cannot_build_is_an_error(monkeypatch):
    import fcl
    import sp
    from sp.errors import SpError
    from sp.world import World

    class Failing(fcl.BVHModel):
        def endModel(self):
            super().endModel()
            return -3   # BVH_ERR_BV_MEMORY: what FCL returns when it runs out of memory

    monkeypatch.setattr(fcl, "BVHModel", Failing)
    with pytest.raises(SpError):
        World(sp.load(SCENES / "l_slot.sp"))


# ============================================================================= reference cycles

def test_a_reference_cycle_in_an_sp_file_is_a_clean_error(tmp_path):
    f = tmp_path / "cycle.sp"
    f.write_text("p(union(q, r)).\nq(union(p, r)).\nr(lexsolid(c, 0, 0, 1)).\n"
                 "c(circarc(center(0, 0, 0), radius(1))).\n")
    r = measured(["info", f], memory=1 * GiB, timeout=60)
    assert "reference cycle" in clean_error(r) and "cycle.sp:" in r["err"]


def test_a_reference_cycle_in_an_iges_file_is_a_clean_error(tmp_path):
    sys.path.insert(0, str(REPO / "tests"))
    from test_iges import build
    f = tmp_path / "cycle.igs"
    f.write_text(build([(158, "1.", {"status": "00010000"}), (180, "3,-3,-1,1", {})]))
    r = measured(["info", f], memory=1 * GiB, timeout=60)
    assert "contains itself" in clean_error(r)


@pytest.mark.slow
def test_a_reference_cycle_in_a_urdf_is_a_clean_error(tmp_path):
    from importlib.util import module_from_spec, spec_from_file_location
    spec = spec_from_file_location("sp_robustness", REPO / "benchmarks" / "robustness.py")
    R = sys.modules.setdefault("sp_robustness", module_from_spec(spec))
    if not hasattr(R, "SMALL_URDF"):
        spec.loader.exec_module(R)
    cyc = R.SMALL_URDF.replace('<parent link="base_link"/><child link="upper"/>',
                               '<parent link="fore"/><child link="upper"/>')
    f = tmp_path / "cycle.urdf"
    f.write_text(cyc)
    r = measured(["plan", BLOCKS, "--robot", f, "-o", tmp_path / "p.json"], memory=2 * GiB, timeout=10)
    assert "cycle" in clean_error(r)


def test_a_mesh_over_the_triangle_limit_is_refused_naming_the_file(tmp_path, monkeypatch):
    """sp.formats.meshfile.MAX_MESH_TRIANGLES per part (4 million; lowered here so that the test
    is small): the error names the file and the count."""
    import sp
    from sp.errors import SceneError
    from sp.formats import meshfile
    f = sphere_obj(tmp_path / "ball.obj", 5_000)
    monkeypatch.setattr(meshfile, "MAX_MESH_TRIANGLES", 1_000)
    with pytest.raises(SceneError) as e:
        sp.load(f)
    msg = str(e.value)
    assert "ball.obj" in msg and "triangles" in msg and "1,000" in msg


def test_the_world_stops_building_at_its_triangle_limit(monkeypatch):
    """sp.world.MAX_WORLD_TRIANGLES for the whole scene, checked part by part as the meshes are
    built: the error names the part where the count went over."""
    import sp
    import sp.world as W
    from sp.errors import SceneError
    asm = sp.load(BLOCKS)
    monkeypatch.setattr(W, "MAX_WORLD_TRIANGLES", 500)
    with pytest.raises(SceneError) as e:
        W.World(asm)
    assert "more than 500 triangles" in str(e.value) and "reached at part" in str(e.value)
    monkeypatch.setattr(W, "MAX_WORLD_TRIANGLES", 10 ** 9)
    assert W.World(asm).names == asm.names


def test_a_mesh_accuracy_finer_than_the_floor_is_refused(capsys):
    """A relative deflection below 1e-5 would buy an unbounded tessellation: a clear error, exit 1."""
    from sp.cli import main
    assert main(["info", str(BLOCKS), "--mesh-accuracy", "1e-9"]) == 1
    assert "--mesh-accuracy must be a relative deflection from 1e-05 to 0.1" in capsys.readouterr().err
