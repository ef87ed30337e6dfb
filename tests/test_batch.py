"""``sp batch``: many scenes in parallel, locally (a pool of 2 workers) and on a local Ray.

The scenes are 20 seeded bolted assemblies (:func:`sp.generators.bolted_assembly`) written as
``.sp`` files in two folders with the same file names, so that result names must tell them apart.
Every plan the batch writes is re-validated with ``sp check``.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from sp import batch as b
from sp.cli import main as sp_main
from sp.formats import kr
from sp.generators import bolted_assembly, ring_on_closed_bar

N_SCENES = 20


def _write(path: Path, asm) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(kr.dumps(asm))
    return path


@pytest.fixture(scope="module")
def scene_dir(tmp_path_factory) -> Path:
    """20 small bolted assemblies: ``even/bolted_KK.sp`` and ``odd/bolted_KK.sp`` (K = seed // 2)."""
    d = tmp_path_factory.mktemp("scenes")
    for seed in range(N_SCENES):
        sub = "even" if seed % 2 == 0 else "odd"
        _write(d / sub / f"bolted_{seed // 2:02d}.sp",
               bolted_assembly(seed, faces=1, max_plates=1 + seed % 2, max_bolts=2))
    return d


@pytest.fixture(scope="module")
def big_scene(tmp_path_factory) -> Path:
    """One scene that takes a couple of seconds to plan (a worker can be killed while it runs)."""
    return _write(tmp_path_factory.mktemp("big") / "big.sp", bolted_assembly(6))


def _rows(out: Path) -> list[dict]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def _check_all_plans(out: Path, rows: list[dict]) -> None:
    """``sp check SCENE PLAN`` on every row's plan."""
    for r in rows:
        plan = out / r["plan"]
        assert json.loads(plan.read_text())["scene"] == r["scene"]
        assert sp_main(["-q", "check", r["scene"], str(plan)]) == 0, r["scene"]


def _assert_all_complete(out: Path, n: int) -> list[dict]:
    rows = _rows(out)
    assert len(rows) == n
    assert [r["status"] for r in rows] == ["complete"] * n, [(r["scene"], r["reason"]) for r in rows]
    assert len({r["name"] for r in rows}) == n
    assert sorted(p.name for p in (out / "plans").iterdir()) == sorted(f"{r['name']}.plan.json" for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["format"] == "sp-batch-summary" and summary["finished"] is True
    assert summary["counts"]["complete"] == n and len(summary["scenes"]) == n
    return rows


# ----------------------------------------------------------------------------------- local pool


@pytest.fixture(scope="module")
def local_run(scene_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("batch") / "results"
    assert sp_main(["-q", "batch", str(scene_dir), "-o", str(out), "--workers", "2"]) == 0
    return out


def test_local_pool_plans_every_scene_and_every_plan_checks(local_run, scene_dir):
    rows = _assert_all_complete(local_run, N_SCENES)
    names = {r["name"] for r in rows}
    assert {"even__bolted_00", "odd__bolted_00", "even__bolted_09", "odd__bolted_09"} <= names
    for r in rows:
        assert int(r["parts"]) >= 3 and r["planners"] == "straight" and r["attempts"] == "1"
        assert r["resumed"] == "false" and float(r["seconds"]) > 0
    _check_all_plans(local_run, rows)


def test_second_run_resumes_and_replans_only_what_changed(local_run, scene_dir, tmp_path):
    out = tmp_path / "results"
    shutil.copytree(local_run, out)
    scenes = b.expand_scenes([str(scene_dir)])
    started: list[str] = []

    def on_event(e: b.Event) -> None:
        if e.kind == "start":
            started.append(e.scene.name)

    rep = b.run_batch(scenes, out, workers=2, on_event=on_event)
    assert started == [] and rep.complete and rep.counts()["resumed"] == N_SCENES
    assert json.loads((out / "summary.json").read_text())["counts"]["resumed"] == N_SCENES

    # a damaged plan, a changed scene, a plan of other options: those three are planned again
    (out / "plans" / "even__bolted_03.plan.json").write_text('{"format": "sp-plan", "vers')
    changed = scene_dir / "odd" / "bolted_04.sp"
    text = changed.read_text()
    other = b.run_batch([s for s in scenes if s.name == "even__bolted_05"], tmp_path / "other",
                        b.PlanOptions(seed=7), workers=1)
    assert other.complete
    shutil.copy(tmp_path / "other" / "plans" / "even__bolted_05.plan.json", out / "plans")
    try:
        changed.write_text(text + "% a comment changes the bytes, so the key\n")
        rep = b.run_batch(scenes, out, workers=2, on_event=on_event)
    finally:
        changed.write_text(text)
    assert sorted(started) == ["even__bolted_03", "even__bolted_05", "odd__bolted_04"]
    assert rep.complete and rep.counts()["resumed"] == N_SCENES - 3
    replanned = {r.name for r in rep.results if not r.resumed}
    assert replanned == set(started)


def test_scene_key_follows_bytes_and_options(scene_dir):
    s = scene_dir / "even" / "bolted_00.sp"
    o = b.PlanOptions()
    assert b.scene_key(s, o) == b.scene_key(s, b.PlanOptions())
    assert b.scene_key(s, o) != b.scene_key(s, b.PlanOptions(seed=1))
    assert b.scene_key(s, o) != b.scene_key(s, b.PlanOptions(planners=("straight", "axis-path")))
    assert b.scene_key(s, o) != b.scene_key(scene_dir / "odd" / "bolted_00.sp", o)


@pytest.mark.parametrize("retries", [0, 1])
def test_worker_killed_mid_run_does_not_lose_the_batch(scene_dir, big_scene, tmp_path, retries):
    scenes = b.expand_scenes([str(big_scene)] + [str(p) for p in sorted((scene_dir / "even").iterdir())[:5]])
    killed: list[int] = []
    timers: list[threading.Timer] = []

    def kill(pid: int) -> None:
        os.kill(pid, signal.SIGKILL)  # raises if the child had already finished
        killed.append(pid)

    def on_event(e: b.Event) -> None:
        if e.kind == "start" and e.scene.name == "big" and e.attempt == 1:
            t = threading.Timer(0.5, kill, (e.pid,))  # mid-run: it takes seconds to plan
            timers.append(t)
            t.start()

    rep = b.run_batch(scenes, tmp_path / "out", workers=2, retries=retries, on_event=on_event)
    for t in timers:
        t.join()
    assert len(killed) == 1
    big = next(r for r in rep.results if r.name == "big")
    others = [r for r in rep.results if r.name != "big"]
    assert len(others) == 5 and all(r.complete for r in others)
    for r in others:
        assert (tmp_path / "out" / "plans" / f"{r.name}.plan.json").is_file()
    if retries:
        assert big.complete and big.attempts == 2
    else:
        assert big.status is b.Status.CRASHED and "SIGKILL" in big.reason
        assert not (tmp_path / "out" / "plans" / "big.plan.json").exists()
    rows = {r["name"]: r for r in json.loads((tmp_path / "out" / "summary.json").read_text())["scenes"]}
    assert rows["big"]["status"] == ("complete" if retries else "crashed")
    assert sum(r["status"] == "complete" for r in rows.values()) == 5 + bool(retries)


def test_hard_time_limit_kills_a_long_attempt(big_scene, tmp_path):
    rep = b.run_batch(b.expand_scenes([str(big_scene)]), tmp_path, kill_after=0.3, workers=1)
    (r,) = rep.results
    assert r.status is b.Status.TIMEOUT and "0.3 s" in r.reason and r.seconds < 5
    assert not (tmp_path / "plans" / "big.plan.json").exists()


def test_failures_are_reported_with_reasons(tmp_path, capsys):
    good = _write(tmp_path / "good.sp", bolted_assembly(1, faces=1, max_bolts=1, max_plates=1))
    ring = _write(tmp_path / "ring.sp", ring_on_closed_bar())
    bad = tmp_path / "bad.sp"
    bad.write_text("partlist([a]).\na(lexsolid(oops.\n")
    lst = tmp_path / "list.txt"
    lst.write_text("# the scenes\ngood.sp\nring.sp\n\nbad.sp\nmissing.sp\n")
    out = tmp_path / "out"
    # straight moves only: the ring on its bar would otherwise get the default chain's budget
    assert sp_main(["-q", "batch", f"@{lst}", "-o", str(out), "--workers", "2", "--planner", "straight"]) == 2
    rows = {r["name"]: r for r in _rows(out)}
    assert list(rows) == ["good", "ring", "bad", "missing"]
    assert rows["good"]["status"] == "complete" and rows["good"]["complete"] == "true"
    assert rows["ring"]["status"] == "incomplete" and rows["ring"]["complete"] == "false"
    assert "bar" in rows["ring"]["reason"] and "ring" in rows["ring"]["reason"]
    assert rows["ring"]["plan"] == "plans/ring.plan.json" and (out / rows["ring"]["plan"]).is_file()
    assert rows["bad"]["status"] == "error" and rows["bad"]["reason"].startswith("SceneError: ")
    assert str(bad) in rows["bad"]["reason"]
    assert rows["missing"]["status"] == "error" and "no such file" in rows["missing"]["reason"]
    assert rows["bad"]["plan"] == "" and not (out / "plans" / "bad.plan.json").exists()
    # again: the good and the incomplete plan are kept, the failures are tried again
    straight = b.PlanOptions(planners=("straight",))
    rep = b.run_batch(b.expand_scenes([f"@{lst}"]), out, straight, workers=2)
    assert [r.resumed for r in rep.results] == [True, True, False, False]
    rep = b.run_batch(b.expand_scenes([f"@{lst}"]), out, straight, workers=2, redo_incomplete=True)
    assert [r.resumed for r in rep.results] == [True, False, False, False]
    assert rep.results[1].status is b.Status.INCOMPLETE


def test_scene_names_and_expansion(tmp_path):
    a = _write(tmp_path / "a" / "x.sp", bolted_assembly(1))
    _write(tmp_path / "b" / "x.sp", bolted_assembly(1))
    _write(tmp_path / "b" / "deep" / "x.sp", bolted_assembly(1))
    (tmp_path / "b" / "x.igs").write_text("")
    mesh = tmp_path / "meshes" / "m1"
    mesh.mkdir(parents=True)
    (mesh / "0.obj").write_text("")
    (mesh / "notes.txt").write_text("")
    manifest = tmp_path / "meshes" / "m2"
    manifest.mkdir()
    (manifest / "scene.toml").write_text("")
    (tmp_path / ".hidden").mkdir()
    _write(tmp_path / ".hidden" / "y.sp", bolted_assembly(1))
    lst = tmp_path / "list.txt"
    lst.write_text("a/x.sp\n  # comment\nmeshes/m1\n")
    got = b.expand_scenes([str(tmp_path / "a"), str(tmp_path / "b"), str(a), f"@{lst}",
                           str(tmp_path / "meshes")])
    assert [s.name for s in got] == ["a__x", "x-igs", "x-sp", "deep__x", "m1", "m2"]
    assert got[4].path == str(mesh) and got[5].path == str(manifest)
    with pytest.raises(b.SpError, match="no such file"):
        b.expand_scenes([str(tmp_path / "nope.sp")])


def test_bad_arguments_exit_1(tmp_path, scene_dir, monkeypatch, capsys):
    s = str(scene_dir / "even" / "bolted_00.sp")
    out = str(tmp_path / "o")
    assert sp_main(["batch", "-o", out]) == 1
    assert sp_main(["batch", s, "-o", out, "--planner", "nonesuch"]) == 1
    assert "unknown planner" in capsys.readouterr().err
    assert sp_main(["batch", s, "-o", out, "--workers", "0"]) == 1
    assert sp_main(["batch", str(tmp_path / "missing.sp"), "-o", out]) == 1
    assert sp_main(["batch", s, "-o", out, "--tool", "socket"]) == 1
    with pytest.raises(SystemExit) as e:
        sp_main(["batch", s, "-o", out, "--workers", "two"])
    assert e.value.code == 1
    capsys.readouterr()
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    assert sp_main(["batch", "--ray", s, "-o", out]) == 1  # "--ray SCENE": a local Ray, the scene kept
    assert "pip install 'sp-planner[ray]'" in capsys.readouterr().err


# ----------------------------------------------------------------------------------- Ray


_RAY_HEAD = """
import sys, ray
ctx = ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
print(ctx.address_info["gcs_address"], flush=True)
sys.stdin.read()  # until the test closes stdin
ray.shutdown()
"""


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray (2 CPUs) started for these tests in a helper process (so that this process never
    runs Ray): ``(address, helper pid)``, stopped at the end."""
    import importlib.util
    if importlib.util.find_spec("ray") is None:
        if os.environ.get("CI"):  # .ci/run installs the ray extra: missing there, it is a failure
            pytest.fail("CI installs the ray extra, but Ray is not importable")
        pytest.skip("Ray is not installed (pip install 'sp-planner[ray]')")
    head = subprocess.Popen([sys.executable, "-c", _RAY_HEAD], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        address = head.stdout.readline().strip()
        assert address, "the local Ray did not start"
        yield address, head.pid
    finally:
        head.stdin.close()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()


def _sp_batch(*args, timeout=600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sp.cli", "-q", "batch", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_ray_plans_every_scene_and_every_plan_checks(ray_cluster, scene_dir, tmp_path):
    out = tmp_path / "results"
    address, _ = ray_cluster
    p = _sp_batch(str(scene_dir), "-o", str(out), "--ray", address)
    assert p.returncode == 0, p.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["backend"] == "ray"
    _check_all_plans(out, _assert_all_complete(out, N_SCENES))


def test_ray_worker_killed_mid_run_is_retried(ray_cluster, scene_dir, big_scene, tmp_path):
    out = tmp_path / "results"
    address, head = ray_cluster
    few = [str(p) for p in sorted((scene_dir / "odd").iterdir())[:3]]
    proc = subprocess.Popen([sys.executable, "-m", "sp.cli", "-q", "batch", str(big_scene), *few,
                             "-o", str(out), "--ray", address, "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = _kill_first_ray_worker_running(head, "_ray_attempt", timeout=120)
    _, err = proc.communicate(timeout=600)
    assert killed, "no Ray worker was seen running a scene"
    assert proc.returncode == 0, err
    _assert_all_complete(out, 4)


def _processes() -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, first word of the command line), from /proc."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmd = (d / "cmdline").read_bytes().split(b"\0")[0].decode(errors="replace")
        except (OSError, IndexError, ValueError):
            continue
        out[int(d.name)] = (ppid, cmd)
    return out


def _kill_first_ray_worker_running(head: int, task: str, timeout: float) -> bool:
    """SIGKILL the first worker of *this test's* Ray (a child of the raylet that process ``head``
    started) whose title says it runs ``task``, once it has run for half a second. Other Ray
    clusters on the machine are left alone."""
    import time
    if not Path("/proc").is_dir():
        pytest.skip("needs /proc to find the Ray worker")
    t_end = time.monotonic() + timeout
    seen: dict[int, float] = {}
    while time.monotonic() < t_end:
        procs = _processes()
        raylets = {pid for pid, (ppid, cmd) in procs.items() if ppid == head and "raylet" in cmd}
        for pid, (ppid, cmd) in procs.items():
            if ppid in raylets and cmd.startswith(f"ray::{task}"):
                first = seen.setdefault(pid, time.monotonic())
                if time.monotonic() - first > 0.5:
                    os.kill(pid, signal.SIGKILL)
                    return True
        time.sleep(0.05)
    return False
