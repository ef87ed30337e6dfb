"""The same measurements on two trees of sp, in one run: a redesign must not change what sp does.

    python benchmarks/compare.py --before REF [--results benchmarks/results/compare]

``REF`` is a git revision; it is checked out in a temporary worktree, and every measurement runs
once in it and once in this working tree, alternating, each in a process of its own with
``PYTHONPATH`` set to its tree (the same interpreter, the same installed libraries). Compared:

- **plans**: ``sp plan SCENE --reproducible`` on the shipped scenes (the default chain, seed 0):
  the plan files must be byte-identical; ``sp check`` must accept both;
- **the demo** (``make demo``): ``sp info``, ``sp plan``, ``sp check``, ``sp show`` (HTML, PNG) of the
  blocks model: the outputs must be identical (the HTML up to plotly's random ids);
- **the planning core** (``benchmarks/core.py blocks`` and ``grid --n 100``): the search's counters
  (straight tries, collision checks, steps) must be equal; the wall and CPU seconds are reported as
  after/before ratios (noise on a shared machine, not a target).

It exits 1 when anything that must be equal differs.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SCENES = ["blocks_model.sp", "l_slot.sp", "maze.sp", "rotation_key.sp", "bent_rod.sp", "reach_faces.sp",
          "bay.sp"]


def _run(tree: Path, args: list[str], timeout: float = 900) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(tree), SP_VERBOSE="0")
    return subprocess.run([sys.executable, *args], cwd=tree, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _sp(tree: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    return _run(tree, ["-m", "sp.cli", "-q", *args], timeout)


def _digest(path: Path, html: bool = False) -> str:
    data = path.read_bytes()
    if html:  # plotly writes a random div id
        data = re.sub(rb"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", b"ID", data)
    return hashlib.sha256(data).hexdigest()[:16]


def _plans(trees: dict[str, Path], out: Path) -> list[dict]:
    rows = []
    for scene in SCENES:
        row = {"scene": scene}
        for label, tree in trees.items():
            f = out / f"{label}_{scene}.plan.json"
            t0 = time.perf_counter()
            r = _sp(tree, "plan", f"scenes/{scene}", "-o", str(f), "--reproducible")
            row[f"{label}_seconds"] = round(time.perf_counter() - t0, 2)
            row[f"{label}_exit"] = r.returncode
            c = _sp(tree, "check", f"scenes/{scene}", str(f)) if f.exists() else None
            row[f"{label}_check"] = None if c is None else c.returncode
            row[f"{label}_digest"] = _digest(f) if f.exists() else None
        row["identical"] = row["before_digest"] is not None and row["before_digest"] == row["after_digest"]
        rows.append(row)
        print(f"plan {scene}: {'identical' if row['identical'] else 'DIFFERENT'} "
              f"(exit {row['before_exit']}/{row['after_exit']}, check {row['before_check']}/{row['after_check']}, "
              f"{row['before_seconds']} s / {row['after_seconds']} s)", flush=True)
    return rows


def _demo(trees: dict[str, Path], out: Path) -> dict:
    res = {}
    for label, tree in trees.items():
        d = out / f"demo_{label}"
        d.mkdir(parents=True, exist_ok=True)
        info = _sp(tree, "info", "scenes/blocks_model.sp")
        plan = _sp(tree, "plan", "scenes/blocks_model.sp", "-o", str(d / "p.json"), "--reproducible")
        check = _sp(tree, "check", "scenes/blocks_model.sp", str(d / "p.json"))
        show = _sp(tree, "show", "scenes/blocks_model.sp", "--plan", str(d / "p.json"), "-o", str(d / "p.html"),
                   "-o", str(d / "p.png"))
        res[label] = {"exits": [info.returncode, plan.returncode, check.returncode, show.returncode],
                      "info": hashlib.sha256(info.stdout.encode()).hexdigest()[:16],
                      "plan": _digest(d / "p.json") if (d / "p.json").exists() else None,
                      "html": _digest(d / "p.html", html=True) if (d / "p.html").exists() else None,
                      "png": _digest(d / "p.png") if (d / "p.png").exists() else None}
    same = {k: res["before"][k] == res["after"][k] for k in res["before"]}
    print("demo: " + ", ".join(f"{k} {'same' if v else 'DIFFERENT'}" for k, v in same.items()), flush=True)
    return {"runs": res, "same": same}


def _core(trees: dict[str, Path]) -> list[dict]:
    rows = []
    for what in (["blocks", "--repeat", "3"], ["grid", "--n", "100"]):
        row = {"measurement": " ".join(what)}
        for label, tree in trees.items():
            r = _run(tree, ["benchmarks/core.py", *what])
            try:
                row[label] = json.loads(r.stdout.strip().splitlines()[-1])
            except (ValueError, IndexError):
                row[label] = {"error": (r.stderr or r.stdout)[-400:]}
        rows.append(row)
    return rows


_COUNTERS = ("collision_checks", "check_checks", "planner_calls", "pair_tests", "steps", "removed", "complete", "parts")


def _counters(d) -> dict:
    """The deterministic numbers of a core measurement (anything named like a counter)."""
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            if isinstance(v, dict):
                for k2, v2 in _counters(v).items():
                    out[f"{k}.{k2}"] = v2
            elif any(c in k for c in _COUNTERS) and isinstance(v, (int, bool)):
                out[k] = v
    return out


def _seconds(d) -> dict:
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            if isinstance(v, dict):
                for k2, v2 in _seconds(v).items():
                    out[f"{k}.{k2}"] = v2
            elif ("seconds" in k or k.endswith("_s") or "wall" in k or "cpu" in k) and isinstance(v, float):
                out[k] = v
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="git revision to compare with")
    ap.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "compare"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rev = subprocess.run(["git", "rev-parse", "--short", args.before], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip()
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                                capture_output=True, text=True).stdout.strip())
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="sp-compare-") as tmp:
        before = Path(tmp) / "before"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(before), rev], cwd=ROOT, check=True)
        try:
            trees = {"before": before, "after": ROOT}
            out = Path(tmp) / "out"
            out.mkdir()
            plans = _plans(trees, out)
            demo = _demo(trees, out)
            core = _core(trees)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(before)], cwd=ROOT)
    bad = [r["scene"] for r in plans if not r["identical"] or r["before_check"] != 0 or r["after_check"] != 0]
    bad += [f"demo {k}" for k, v in demo["same"].items() if not v]
    lines = [f"# The same measurements before and after: {rev} against {head}{' (with uncommitted changes)' if dirty else ''}",
             "", f"`python benchmarks/compare.py --before {args.before}` on "
             f"{datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}, "
             f"{time.perf_counter() - t0:.0f} s, load {load0[0]:.1f} to {os.getloadavg()[0]:.1f}; both trees run by "
             "the same interpreter, alternating, each measurement in a process of its own.", "",
             "## Plans (`sp plan SCENE --reproducible`, the default chain)", "",
             "| scene | plan files | sp check before / after | exit before / after | seconds before / after |",
             "|---|---|---|---|---|"]
    for r in plans:
        lines.append(f"| {r['scene']} | {'identical' if r['identical'] else '**different**'} | "
                     f"{r['before_check']} / {r['after_check']} | {r['before_exit']} / {r['after_exit']} | "
                     f"{r['before_seconds']} / {r['after_seconds']} |")
    lines += ["", "## The demo (`make demo`: info, plan, check, show of the blocks model)", "",
              "| output | before and after |", "|---|---|"]
    lines += [f"| {k} | {'same' if v else '**different**'} |" for k, v in demo["same"].items()]
    lines += ["", "## The planning core (`benchmarks/core.py`)", ""]
    for row in core:
        cb, ca = _counters(row["before"]), _counters(row["after"])
        keys = sorted(set(cb) | set(ca))
        diff = [k for k in keys if cb.get(k) != ca.get(k)]
        if diff:
            bad.append(f"core {row['measurement']}: {', '.join(diff)}")
        lines.append(f"`{row['measurement']}`: counters " + (", ".join(f"{k} {ca.get(k)}" for k in keys) or "none")
                     + (f" (**different**: {', '.join(f'{k} {cb.get(k)} -> {ca.get(k)}' for k in diff)})" if diff
                        else " (equal before and after)"))
        sb, sa = _seconds(row["before"]), _seconds(row["after"])
        ratios = [f"{k} {sa[k] / sb[k]:.2f}" for k in sorted(sb) if k in sa and sb[k] > 0]
        lines.append("")
        lines.append("Seconds after/before: " + (", ".join(ratios) or "none") + ".")
        lines.append("")
    lines.append("Differences: " + ("; ".join(bad) if bad else "none."))
    res = Path(args.results)
    res.parent.mkdir(parents=True, exist_ok=True)
    res.with_suffix(".md").write_text("\n".join(lines) + "\n")
    res.with_suffix(".json").write_text(json.dumps({"before": rev, "after": head, "dirty": dirty, "plans": plans,
                                                    "demo": demo, "core": core, "differences": bad}, indent=1) + "\n")
    print("\n".join(lines))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
