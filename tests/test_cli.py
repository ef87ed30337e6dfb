"""The ``sp`` command, run as a user runs it (a subprocess): exit codes as docs/plan-format.md
says (``sp plan``: 0 complete, 2 incomplete, 1 bad input; ``sp check``: 0 or 1), one-line errors
without a traceback, the Appendix C text, the summary table and the progress bar."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, SCENES, run_main

BLOCKS = str(SCENES / "blocks_model.sp")


def sp_cmd(*args, cwd=None, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sp.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd or REPO, env=env, timeout=300)


def one_line_error(r: subprocess.CompletedProcess) -> str:
    """The error message (the last line on stderr); no traceback anywhere."""
    assert "Traceback" not in r.stderr + r.stdout, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines, "no message"
    return lines[-1]


_PIPED_STDERR: list[str] = []


@pytest.fixture(scope="module")
def blocks_plan(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "blocks.plan.json"
    r = sp_cmd("plan", BLOCKS, "-o", out, "--reproducible")
    assert r.returncode == 0, r.stderr
    assert "disassembly plan: 12 steps" in r.stderr and "complete" in r.stderr  # the summary table
    _PIPED_STDERR.append(r.stderr)
    return out


def test_plan_and_check_the_blocks_model(blocks_plan):
    d = json.loads(blocks_plan.read_text())
    assert d["complete"] and len(d["steps"]) == 12 and d["scene"] == BLOCKS
    r = sp_cmd("check", BLOCKS, blocks_plan)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout == "" and "ok: 12 steps hold" in r.stderr


def test_assembly_text(tmp_path):
    r = sp_cmd("-q", "plan", BLOCKS, "--op", "assembly", "--text", "-o", tmp_path / "a.json")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == f"% sp plan: assembly of {BLOCKS}"
    assert lines[1] == "(-(0.54E+01), 0.00E+00, 0.00E+00)"
    assert lines[2] == "base_1(difference(subpart_8, ninblock_1))."
    blocks = r.stdout.split("\n\n")
    assert len(blocks) == 12
    # each block: the motion vector, then the part's facts, the part's own fact first
    assert all(b.strip().splitlines()[1 if k == 0 else 0].startswith("(") for k, b in enumerate(blocks))
    names = [b.strip().splitlines()[2 if k == 0 else 1].split("(")[0] for k, b in enumerate(blocks)]
    assert names == ["base_1", "inblock_1", "sbolt_5", "sblock_1", "sbolt_4", "sbolt_3", "topblock_1",
                     "sbolt_2", "sbolt_1", "overhang_1", "lbolt_2", "lbolt_1"]
    from sp.plan import Plan
    import sp
    assert r.stdout == Plan.load(tmp_path / "a.json").to_text(sp.load(BLOCKS))


def test_repair_of_inblock(tmp_path):
    out = tmp_path / "r.json"
    r = sp_cmd("plan", BLOCKS, "--op", "repair", "--target", "inblock_1", "-o", out)
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["operation"] == "repair" and d["target"] == "inblock_1" and d["complete"]
    assert [(s["part"], s["action"]) for s in d["steps"]] == [
        ("sbolt_5", "remove"), ("inblock_1", "remove"), ("inblock_1", "insert"), ("sbolt_5", "insert")]
    assert sp_cmd("check", BLOCKS, out).returncode == 0


def test_an_incomplete_plan_exits_2_and_is_still_written(tmp_path):
    """Plain ``sp plan`` on a ring caged on a bar: the whole default chain runs on it within its
    budget (a short one here), and the report says "not found within budget", never
    "inseparable": nothing proved it."""
    from sp.formats import kr
    from sp.generators import ring_on_closed_bar
    from sp.query import DEFAULT_CHAIN
    scene = tmp_path / "ring.sp"
    scene.write_text(kr.dumps(ring_on_closed_bar(free_blocks=1)))
    out = tmp_path / "ring.plan.json"
    r = sp_cmd("plan", scene, "-o", out, "--time-limit", "4")
    assert r.returncode == 2, r.stderr
    assert "unresolved" in r.stderr and "bar" in r.stderr and "ring" in r.stderr
    assert "not found within budget" in r.stderr and "inseparable" not in r.stderr
    d = json.loads(out.read_text())
    assert not d["complete"] and [s["part"] for s in d["steps"]] == ["free_1"]
    got = {u["part"]: u for u in d["unresolved"]}
    assert set(got) == {"bar", "ring"}
    assert got["bar"]["blocked_by"] == ["ring"] and got["ring"]["blocked_by"] == ["bar"]
    for u in got.values():
        assert u["reason"] == "not-found" and u["tried"] and u["checks"] > 0
    # every planner of the default chain ran on the first part, the sampling one too
    ran = set().union(*(u["planners"] for u in got.values()))
    assert ran == set(DEFAULT_CHAIN), ran
    assert sp_cmd("check", scene, out).returncode == 0


def test_reproducible_plans_from_the_command(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        r = sp_cmd("-q", "plan", BLOCKS, "-o", out, "--reproducible")
        assert r.returncode == 0, r.stderr
    assert a.read_bytes() == b.read_bytes()


def test_options_reach_the_plan(tmp_path):
    a = tmp_path / "a.json"
    for out in (a,):
        r = sp_cmd("-q", "plan", BLOCKS, "-o", out, "--tolerance", "0.002", "--seed", "7",
                   "--time-limit", "120", "--planner", "straight", "--reproducible")
        assert r.returncode == 0, r.stderr
    d = json.loads(a.read_text())
    assert d["tolerance"] == 0.002 and d["stats"]["seed"] == 7 and d["stats"]["planners"] == ["straight"]


@pytest.mark.slow
def test_default_output_name(tmp_path):
    r = sp_cmd("-q", "plan", BLOCKS, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "blocks_model.plan.json").is_file()


BAD_INPUT = {
    "missing scene": ("plan", "nosuch.sp"),
    "unknown repair target": ("plan", BLOCKS, "--op", "repair", "--target", "nosuch"),
    "repair without a target": ("plan", BLOCKS, "--op", "repair"),
    "target without repair": ("plan", BLOCKS, "--target", "inblock_1"),
    "unknown planner": ("plan", BLOCKS, "--planner", "nosuch"),
    "negative tolerance": ("plan", BLOCKS, "--tolerance", "-1"),
    "zero time limit": ("plan", BLOCKS, "--time-limit", "0"),
    "check: plan is not JSON": ("check", BLOCKS, BLOCKS),
    "check: missing plan": ("check", BLOCKS, "nosuch.json"),
}




def test_bad_input_exits_1_with_one_line_from_the_command(tmp_path):
    r = sp_cmd("plan", "nosuch.sp", "-o", tmp_path / "x.json")
    assert r.returncode == 1
    assert one_line_error(r) == "sp: error: nosuch.sp: no such file or folder"
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("args", list(BAD_INPUT.values()), ids=list(BAD_INPUT))
def test_bad_input_exits_1_with_one_line(args, tmp_path, capsys):
    extra = ("-o", tmp_path / "x.json") if args[0] == "plan" else ()
    code, out, err = run_main(capsys, *args, *extra)
    assert code == 1, (code, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("sp: error: "), err
    assert "Traceback" not in out + err
    assert not (tmp_path / "x.json").exists()


def test_a_malformed_scene_names_the_file_and_line(tmp_path):
    bad = tmp_path / "bad.sp"
    bad.write_text("partlist([a]).\na(lexsolid(curve_1, 0.0, 0.0)).\n")
    r = sp_cmd("plan", bad, "-o", tmp_path / "x.json")
    assert r.returncode == 1
    msg = one_line_error(r)
    assert str(bad) in msg and ":2" in msg, msg


BAD_OPTIONS = {
    "unknown operation": ("plan", BLOCKS, "--op", "explode"),
    "time limit not a number": ("plan", BLOCKS, "--time-limit", "soon"),
    "time limit negative": ("plan", BLOCKS, "--time-limit=-1"),
    "plan time limit zero": ("plan", BLOCKS, "--plan-time-limit", "0"),
    "empty planner chain": ("plan", BLOCKS, "--planner", ","),
    "unknown option": ("plan", BLOCKS, "--frobnicate"),
}


@pytest.mark.parametrize("args", list(BAD_OPTIONS.values()), ids=list(BAD_OPTIONS))
def test_bad_options_exit_1(args, tmp_path, capsys):
    code, out, err = run_main(capsys, *args, "-o", tmp_path / "x.json")
    assert "Traceback" not in err
    assert err.splitlines()[-1].startswith(("sp plan: error: ", "sp: error: ")), err
    assert code == 1


def test_check_rejects_a_tampered_plan_one_line_per_problem(blocks_plan, tmp_path):
    d = json.loads(blocks_plan.read_text())
    d["steps"] = d["steps"][::-1][:3]  # the base first, then the inblock and its bolt
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(d))
    r = sp_cmd("check", BLOCKS, bad)
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert lines and all(ln.startswith(f"{bad}: ") for ln in lines)
    assert any("base_1 passes through" in ln for ln in lines)
    assert any("not removed" in ln for ln in lines)


def test_progress_bar_only_on_a_terminal(tmp_path, blocks_plan):
    """On a terminal (a pseudo-terminal here) stderr shows the progress bar ("planning", then the
    planner and part being tried); piped, it shows only the summary."""
    import pty  # the standard library (POSIX)
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="120", TERM="xterm")
    p = subprocess.Popen([sys.executable, "-m", "sp.cli", "plan", BLOCKS, "-o", str(tmp_path / "t.json")],
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, cwd=REPO, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    p.wait(timeout=300)
    os.close(master)
    tty_err = b"".join(chunks).decode(errors="replace")
    assert p.returncode == 0
    assert "straight:" in tty_err or "planning" in tty_err
    assert "disassembly plan: 12 steps" in tty_err
    piped = _PIPED_STDERR[0]  # the same command with stderr piped (the fixture's run)
    assert "straight:" not in piped and "planning" not in piped
    assert "disassembly plan: 12 steps" in piped


def test_make_demo_plans_and_checks_the_blocks_model():
    r = subprocess.run(["make", "-n", "demo"], capture_output=True, text=True, cwd=REPO)
    if r.returncode != 0:
        pytest.skip("make is not available")
    assert "sp plan scenes/blocks_model.sp" in r.stdout
    assert "sp check scenes/blocks_model.sp" in r.stdout
