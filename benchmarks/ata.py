"""The ATA benchmark: sp's planner chain against plain OMPL on the Assemble-Them-All rotational data.

    python benchmarks/ata.py run   [--problems general/11019,puzzle/aj] [--seeds 0-4] [--limit 120]
                                   [--chains sp,baseline] [--jobs 1] [--results benchmarks/results/ata.jsonl]
    python benchmarks/ata.py table [--results FILE ...] [--out FILE.md]   # default: ata.md next to the results
                                   # (a run in several files counts once: the first file's)

The data (``../shared/data/ata-rotational/``: 8 industrial two-part assemblies in ``general/`` and 7
puzzles in ``puzzle/``) is not part of the project; each run reads its folder as it is, as ``sp plan
FOLDER`` does (``properties.json`` places the parts; nothing is copied into the project).

Per (problem, seed) and chain, one job in a process of its own, under ``--limit`` seconds (120):

- ``sp``: plain ``sp plan`` (since 2026-12-21): the default chain (``sp.query.DEFAULT_CHAIN``),
  the default per-part budget, the search's iterative deepening, the folder read as it is
  (``properties.json`` places the parts; the moving part ``1`` first), and the plan's own budget
  (``--plan-time-limit``) set to the limit; the tolerance of ``--tolerance`` (default sp's);
- ``baseline``: plain OMPL RRTConnect (``setup="plain"``: SE(3) about the world origin, OMPL's default
  range and checking resolution, goal states along the six world axes (clear of the boundary in every direction), no straight seeding, no stages) for the
  moving part ``1``, for the whole limit; part ``0`` then leaves straight.

A run counts as solved when it gives a complete plan that :func:`sp.check.check` accepts (the same
independent check as ``sp check``). Its time is the planning time (the search's, or the query's),
loading the meshes and the check excluded; an unsolved run counts as the limit in the medians of
all runs. Both chains' times include building the collision world (eroded meshes and their FCL
models), which sp's ``plan`` does itself (until 2026-12-18 the baseline's time left it out: a few
seconds on the larger meshes). Results are appended to ``--results`` one JSON line per job as each finishes, so that an
interrupted run resumes where it stopped (``run`` skips the jobs already there). The machine's load
is recorded with each job: timings from a busy machine are slower, for both chains alike.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = REPO.parent / "shared" / "data" / "ata-rotational"
RESULTS = HERE / "results" / "ata.jsonl"
CHAINS = ("sp", "baseline")
from sp.query import DEFAULT_CHAIN as SP_CHAIN  # noqa: E402  (plain `sp plan`)


def problems(data: Path = DATA) -> list[str]:
    """``kind/name`` of every assembly in the data set, general first."""
    out = []
    for kind in ("general", "puzzle"):
        d = data / kind
        if d.is_dir():
            out += [f"{kind}/{p.name}" for p in sorted(d.iterdir()) if (p / "properties.json").is_file()]
    return out


# ------------------------------------------------------------------------------------ one job


def job(problem: str, seed: int, chain: str, limit: float, data: Path, tolerance: float | None = None) -> dict:
    """Plan one problem with one chain and seed (in this process); the result as a dict."""
    import logging
    logging.getLogger("sp").setLevel(logging.ERROR)
    import numpy as np
    from sp import geometry as g
    from sp.formats import load
    from sp.check import check
    from sp.plan import Plan, Step

    with tempfile.TemporaryDirectory(prefix="sp-ata-"):
        # the folder as it is (properties.json places the parts), as `sp plan FOLDER` reads it
        asm = load(data / problem)
        out = {"problem": problem, "seed": seed, "chain": chain, "limit": limit, "tolerance": tolerance}
        if chain == "sp":
            from sp.search import plan
            t0 = time.perf_counter()
            # plain `sp plan`: the default chain and per-part budget; the plan's own budget is the
            # comparison's clock
            result = plan(asm, time_limit=limit, seed=seed, check=False, tolerance=tolerance)
            out["seconds"] = time.perf_counter() - t0
            out["planners"] = [s.planner for s in result.steps]
            out["plan_tolerance"] = result.tolerance
            out["tolerances_tried"] = result.stats.get("tolerances_tried")
            out["per_part"] = {k: {"planner": v.get("planner"), "seconds": round(v.get("seconds", 0.0), 3)}
                               for k, v in result.stats.get("per_part", {}).items()}
        elif chain == "baseline":
            from planners.ompl_se3 import OmplPlanner
            from sp import heuristics as h
            from sp.query import RemovalQuery
            from sp.world import World
            # the world (eroded meshes, FCL models) is built inside the timing, as sp's plan() does
            t0 = time.perf_counter()
            world = World(asm, tolerance=tolerance)
            dirs = []
            for a in h.principal_axes(asm.part("1")):
                dirs += [a, -a]
            left = limit - (time.perf_counter() - t0)
            q = RemovalQuery("1", world, tuple(dirs), None, left, seed, time.monotonic() + left)
            r = OmplPlanner(setup="plain").plan(q)
            out["seconds"] = time.perf_counter() - t0
            steps = []
            if r.found:
                up = np.array([0.0, 0.0, 1.0])
                steps = [Step("1", "remove", r.path, r.planner, r.direction),
                         Step("0", "remove", np.array([g.IDENTITY, g.pose(up * world.exit_distance("0", up))]),
                              "straight", up)]
            result = Plan("disassembly", tuple(steps), world.tolerance, world.boundary, bool(r.found), (),
                          None, None, {"seconds": out["seconds"]}, asm.units)
            out["planners"] = [s.planner for s in steps]
            out["status"] = r.status.value
        else:
            raise SystemExit(f"unknown chain {chain!r}")
        rep = check(asm, result) if result.complete else None
        out["complete"] = bool(result.complete)
        out["check"] = None if rep is None else bool(rep.ok)
        out["problems"] = [] if rep is None else list(rep.problems)[:5]
        out["solved"] = bool(result.complete and rep is not None and rep.ok)
        out["steps"] = [[s.part, s.planner, len(s.path)] for s in result.steps]
    return out


# ------------------------------------------------------------------------------------ runner


def _load(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if line:
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line cut short by an interruption
    return out


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def run(args) -> int:
    data = Path(args.data)
    if not data.is_dir():
        print(f"the ATA data is not at {data}; nothing to run", file=sys.stderr)
        return 1
    probs = args.problems.split(",") if args.problems else problems(data)
    seeds = _seeds(args.seeds)
    chains = args.chains.split(",")
    results = Path(args.results)
    results.parent.mkdir(parents=True, exist_ok=True)
    done = {(r["problem"], r["seed"], r["chain"]) for r in _load(results)}
    todo = [(p, s, c) for p in probs for s in seeds for c in chains if (p, s, c) not in done]
    print(f"{len(todo)} jobs to run ({len(done)} already in {results})", flush=True)
    running: list[tuple[subprocess.Popen, tuple, float]] = []

    def start(item):
        p, s, c = item
        cmd = [sys.executable, str(Path(__file__).resolve()), "job", p, str(s), c, "--limit", str(args.limit),
               "--data", str(data)]
        if args.tolerance is not None:
            cmd += ["--tolerance", str(args.tolerance)]
        proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        running.append((proc, item, time.monotonic()))

    def finish(proc, item, t0, killed=False):
        p, s, c = item
        if killed:
            rec = {"problem": p, "seed": s, "chain": c, "limit": args.limit, "solved": False,
                   "seconds": args.limit, "killed": True}
        else:
            stdout, stderr = proc.communicate()
            lines = [ln for ln in stdout.splitlines() if ln.startswith("{")]
            if proc.returncode != 0 or not lines:
                rec = {"problem": p, "seed": s, "chain": c, "limit": args.limit, "solved": False,
                       "seconds": args.limit, "error": (stderr or "")[-800:]}
            else:
                rec = json.loads(lines[-1])
        rec["wall"] = round(time.monotonic() - t0, 3)
        rec["load"] = round(os.getloadavg()[0], 2)
        rec["when"] = datetime.datetime.now().isoformat(timespec="seconds")
        with open(results, "a") as f:
            f.write(json.dumps(rec) + "\n")
        print(f"{p:22s} seed {s} {c:8s} {'solved' if rec.get('solved') else 'FAILED':6s} "
              f"{rec.get('seconds', 0):7.1f} s  (load {rec['load']})", flush=True)

    queue = list(todo)
    while queue or running:
        while queue and len(running) < args.jobs:
            start(queue.pop(0))
        time.sleep(0.5)
        for entry in list(running):
            proc, item, t0 = entry
            if proc.poll() is not None:
                running.remove(entry)
                finish(proc, item, t0)
            elif time.monotonic() - t0 > args.limit + args.grace:
                proc.kill()
                proc.wait()
                running.remove(entry)
                finish(proc, item, t0, killed=True)
    return 0


# ------------------------------------------------------------------------------------ table


def table(args) -> str:
    files = [args.results] if isinstance(args.results, str) else list(args.results)
    recs, seen = [], set()
    for f in files:  # a (problem, chain, seed) given by several files: the first file's record counts
        for r in _load(Path(f)):
            key = (r["problem"], r["chain"], r["seed"])
            if key not in seen:
                seen.add(key)
                recs.append(r)
    args.results = files[0]
    if not recs:
        return "no results yet"
    by: dict[tuple[str, str], list[dict]] = {}
    for r in recs:
        by.setdefault((r["problem"], r["chain"]), []).append(r)
    probs = [p for p in problems(Path(args.data)) if any((p, c) in by for c in CHAINS)] or \
        sorted({p for p, _ in by})
    limit = max(r.get("limit", 120) for r in recs)

    def cell(rs):
        """solved/runs, the median time of the solved runs, and PAR-2 (the mean time with each
        unsolved run counted as twice the limit): a censored figure, not a median of censored
        times."""
        if not rs:
            return "-", "-", None
        ok = [r for r in rs if r.get("solved")]
        par2 = statistics.mean(r["seconds"] if r.get("solved") else 2 * r.get("limit", limit) for r in rs)
        med = f"{statistics.median(r['seconds'] for r in ok):.1f}" if ok else "-"
        mark = "*" if any(r.get("carried_from") for r in rs) else ""
        return f"{len(ok)}/{len(rs)}{mark}", f"{med} / {par2:.1f}", par2

    lines = ["| problem | sp solved | sp median solved / PAR-2 s | baseline solved | "
             "baseline median solved / PAR-2 s | PAR-2 ratio |",
             "|---|---|---|---|---|---|"]
    tot = {c: [0, 0, []] for c in CHAINS}
    for p in probs:
        row = [p]
        meds = {}
        for c in CHAINS:
            rs = by.get((p, c), [])
            s, m, med = cell(rs)
            row += [s, m]
            meds[c] = med
            tot[c][0] += sum(1 for r in rs if r.get("solved"))
            tot[c][1] += len(rs)
            tot[c][2] += [r["seconds"] if r.get("solved") else 2 * r.get("limit", limit) for r in rs]
        ratio = "-" if meds["sp"] is None or not meds["baseline"] else f"{meds['sp'] / meds['baseline']:.2f}"
        lines.append("| " + " | ".join(row + [ratio]) + " |")
    summ = []
    for c in CHAINS:
        ok, n, ts = tot[c]
        summ += [f"{ok}/{n}", f"PAR-2 {statistics.mean(ts):.1f}" if ts else "-"]
    ratio = "-"
    if tot["sp"][2] and tot["baseline"][2]:
        ratio = f"{statistics.mean(tot['sp'][2]) / statistics.mean(tot['baseline'][2]):.2f}"
    lines.append("| **all** | " + " | ".join(summ) + f" | {ratio} |")
    loads = [r.get("load", 0) for r in recs]
    tols = sorted({r.get("tolerance") for r in recs}, key=lambda t: (t is not None, t or 0.0))
    tol_text = ", ".join("sp's default (1e-4 of the diagonal)" if t is None else f"{t:g}" for t in tols)
    chain = args.chain or ", ".join(SP_CHAIN)
    head = (f"ATA rotational data set, {len(recs)} runs, limit {limit:g} s per problem, tolerance {tol_text}; "
            f"median of the solved runs, and PAR-2 (mean time, an unsolved run counted as twice the limit); "
            f"machine load (1 min) during "
            f"the runs {min(loads):.1f}..{max(loads):.1f}. sp: {chain} through the search; "
            "baseline: plain OMPL RRTConnect (OMPL's defaults, goal states along the six world axes). Solved = a complete plan "
            "that sp.check.check accepts.\n")
    text = head + "\n" + "\n".join(lines) + "\n"
    if any(r.get("carried_from") for r in recs):
        text += ("\n\\* carried over from an earlier run, not re-run here (each record names its source in "
                 "`carried_from`).\n")
    out = Path(args.out) if args.out else Path(args.results).with_suffix(".md")
    out.write_text(text)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--problems", help="comma-separated kind/name (default: all 15)")
    r.add_argument("--seeds", default="0-4")
    r.add_argument("--chains", default="sp,baseline")
    r.add_argument("--limit", type=float, default=120.0)
    r.add_argument("--grace", type=float, default=90.0, help="seconds past the limit before a job is killed")
    r.add_argument("--jobs", type=int, default=1, help="jobs at once")
    r.add_argument("--results", default=str(RESULTS))
    r.add_argument("--data", default=str(DATA))
    r.add_argument("--tolerance", type=float, default=None,
                   help="contact tolerance for both chains (default: sp's, 1e-4 of the diagonal)")
    t = sub.add_parser("table")
    t.add_argument("--results", nargs="+", default=[str(RESULTS)],
                   help="one or more result files (read together)")
    t.add_argument("--data", default=str(DATA))
    t.add_argument("--chain", help="the sp chain the results were made with, for the header "
                                   "(default: this script's, " + ", ".join(SP_CHAIN) + ")")
    t.add_argument("--out", help="the table's file (default: the first results file, .md)")
    j = sub.add_parser("job")
    j.add_argument("problem")
    j.add_argument("seed", type=int)
    j.add_argument("chain", choices=CHAINS)
    j.add_argument("--limit", type=float, default=120.0)
    j.add_argument("--data", default=str(DATA))
    j.add_argument("--tolerance", type=float, default=None)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        return run(args)
    if args.cmd == "table":
        print(table(args))
        return 0
    print(json.dumps(job(args.problem, args.seed, args.chain, args.limit, Path(args.data), args.tolerance)), flush=True)
    sys.stdout.flush()
    os._exit(0)  # no nanobind leak report at exit


if __name__ == "__main__":
    sys.exit(main())
