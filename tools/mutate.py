"""A mutation check: does the test suite go red when the core of sp breaks?

Each mutant is one deliberate bug in core code (the contact rule, the erosion of the meshes, the
quaternion order of a pose, the interpolation of a turn, ...). For each, this script copies the
source tree (``sp/``, ``planners/``, ``tests/``, ``scenes/``, ``benchmarks/``, ``pyproject.toml``) to
a temporary folder, applies the one edit there (never in the checkout itself), and runs the test
files that cover that code with this interpreter, ``PYTHONPATH`` pointing at the copy, stopping at
the first failure (``-x``). A mutant is *killed* when the tests fail, and *survives* when they pass.

    python tools/mutate.py            # every mutant; exit 1 if one survives
    python tools/mutate.py --list     # the mutants
    python tools/mutate.py -k quat    # the mutants whose name contains "quat"

The exit status is 0 when every mutant was killed, 1 when one survived (the suite would not notice
that bug), 2 when a mutant no longer applies (its code changed: update the mutant here).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
COPY = ("sp", "planners", "tests", "scenes", "benchmarks", "pyproject.toml")


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]


MUTANTS = (
    Mutant("contact-rule-lenient", "the world erodes parts by 2 tolerances instead of half of one: "
           "overlaps of up to 4 tolerances pass as contact",
           "sp/world.py", "self.erosion = 0.5 * self.tolerance", "self.erosion = 2.0 * self.tolerance",
           ("tests/test_world.py",)),
    Mutant("contact-rule-strict", "the world does not erode: touching parts collide",
           "sp/world.py", "self.erosion = 0.5 * self.tolerance", "self.erosion = 0.0 * self.tolerance",
           ("tests/test_world.py",)),
    Mutant("erosion-sign", "a block's erosion has the wrong sign: material grows, cavities shrink",
           "sp/mesh/primitives.py", "        s = e if sign > 0 else -e\n        size = p.size - 2 * s",
           "        s = -e if sign > 0 else e\n        size = p.size - 2 * s",
           ("tests/test_mesh.py", "tests/test_world.py")),
    Mutant("quaternion-order", "quaternions read as (x, y, z, w) instead of (w, x, y, z) in the "
           "rotation matrix of every pose",
           "sp/geometry/poses.py", "    w, x, y, z = unit(q)\n    return np.array([",
           "    x, y, z, w = unit(q)\n    return np.array([",
           ("tests/test_geometry.py",)),
    Mutant("fcl-quaternion-order", "the collision world hands FCL the quaternion as (x, y, z, w)",
           "sp/world.py", "        tf = fcl.Transform(q, p[:3])\n",
           "        tf = fcl.Transform((q[1], q[2], q[3], q[0]), p[:3])\n",
           ("tests/test_world.py", "tests/test_plan.py")),
    Mutant("turn-skips-its-middle", "interpolation jumps from the first rotation to the last at "
           "the middle of a turn instead of following the arc",
           "sp/geometry/poses.py",
           "        q = (math.sin((1 - s) * th) * qa + math.sin(s * th) * qb) / math.sin(th)",
           "        q = qa if s < 0.5 else qb",
           ("tests/test_geometry.py",)),
    Mutant("check-skips-the-motion", "sp check tests each segment's end pose only, not the motion "
           "between two poses",
           "sp/check.py", "mc = world.check_motion(p, a, b, collect=True, resolution=resolution)",
           "mc = world.check_motion(p, b, b, collect=True, resolution=resolution)",
           ("tests/test_plan.py", "-k", "bent or turn or moved_before or motion_between")),
    Mutant("union-drops-an-operand", "a chain of unions loses its last operand when meshed",
           "sp/mesh/csg.py", "                parts = [out[(id(c), sign)] for c in ops]",
           "                parts = [out[(id(c), sign)] for c in ops][:max(1, len(ops) - 1)]",
           ("tests/test_mesh.py",)),
)


def copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", ".hypothesis")
    for name in COPY:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dst / name)


def run_mutant(mu: Mutant, python: str, timeout: float) -> tuple[str, float, str]:
    """``(outcome, seconds, last line of pytest)``: outcome is killed, survived or stale."""
    with tempfile.TemporaryDirectory(prefix=f"sp-mutant-{mu.name}-") as tmp:
        root = Path(tmp)
        copy_tree(root)
        path = root / mu.file
        text = path.read_text()
        if text.count(mu.old) != 1:
            return "stale", 0.0, f"{mu.file}: the code to mutate occurs {text.count(mu.old)} times, not once"
        path.write_text(text.replace(mu.old, mu.new))
        env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
        # the copy, not the checkout, must be what the tests import
        where = subprocess.run([python, "-c", "import sp, planners; print(sp.__file__)"], cwd=root, env=env,
                               capture_output=True, text=True)
        if not where.stdout.strip().startswith(str(root)):
            raise SystemExit(f"the mutant's copy is not what Python imports: {where.stdout or where.stderr}")
        t0 = time.monotonic()
        try:
            r = subprocess.run([python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *mu.tests],
                               cwd=root, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "killed", time.monotonic() - t0, f"the tests ran past {timeout:.0f} s (a hang counts as red)"
        dt = time.monotonic() - t0
        lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
        last = lines[-1] if lines else r.stderr.strip()[-200:]
        if r.returncode == 0:
            return "survived", dt, last
        if r.returncode in (1, 2) and (" failed" in last or " error" in last):
            return "killed", dt, last
        return "killed", dt, f"pytest exit {r.returncode}: {last}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only the mutants whose name contains this")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--timeout", type=float, default=600, help="seconds per mutant's tests (default 600)")
    a = ap.parse_args(argv)
    chosen = [mu for mu in MUTANTS if a.k in mu.name]
    if a.list:
        for mu in chosen:
            print(f"{mu.name:24} {mu.file:16} {mu.what}")
        return 0
    outcomes = []
    for mu in chosen:
        outcome, dt, last = run_mutant(mu, sys.executable, a.timeout)
        outcomes.append(outcome)
        print(f"{outcome:8} {mu.name:24} {dt:6.1f} s  {' '.join(mu.tests)}: {last}", flush=True)
    killed = outcomes.count("killed")
    print(f"mutation check: {killed} of {len(chosen)} mutants killed"
          + (f", {outcomes.count('survived')} survived" if "survived" in outcomes else "")
          + (f", {outcomes.count('stale')} no longer apply" if "stale" in outcomes else ""))
    if "stale" in outcomes:
        return 2
    return 1 if "survived" in outcomes else 0


if __name__ == "__main__":
    sys.exit(main())
