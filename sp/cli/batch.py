"""``sp batch``: plan many scenes in parallel (the library: :mod:`sp.batch`).

    sp batch SCENES... -o RESULTS_DIR [--workers N] [--ray [ADDRESS]] [plan options]

Exit status: 0 when every scene's plan is complete, 2 when some are not (incomplete, timeout,
crashed, error), 1 for bad arguments, 130 when interrupted.
"""

from __future__ import annotations

import logging
import re
import sys
from pathlib import Path

from ..batch import BatchReport, Event, PlanOptions, expand_scenes, run_batch
from ..errors import SpError
from ..query import DEFAULT_CHAIN

__all__ = ["add_arguments", "run", "options_from_args"]

log = logging.getLogger("sp")


EXAMPLES = """examples:
  sp batch scenes/ -o out/batch --workers 2
  sp batch @dataset.txt -o out/batch --time-limit 60 --planner straight,axis-path
  sp batch data/ -o out/batch --ray                  # a local Ray
  sp batch data/ -o out/batch --ray head-node:6379   # a running Ray cluster
"""

_ADDRESS = re.compile(r"^(auto|local|(ray|rays)://\S+|[\w.\-\[\]:]+:\d+)$")


def add_arguments(parser) -> None:
    from . import robot_arguments
    parser.epilog = EXAMPLES

    def error(message: str):  # bad arguments exit 1 (2 means "some plans are not complete")
        parser.print_usage(sys.stderr)
        parser.exit(1, f"{parser.prog}: error: {message}\n")

    parser.error = error
    parser.add_argument("scenes", nargs="*", metavar="SCENE",
                        help="scene files, mesh folders, folders of scenes, or list files (@list.txt)")
    parser.add_argument("-o", "--output", required=True, metavar="RESULTS_DIR",
                        help="results: plans/NAME.plan.json, summary.csv, summary.json")
    parser.add_argument("--workers", type=int, help="scenes planned at once (default: the cores here; "
                        "with --ray: tasks in flight, default twice the cluster's CPUs)")
    parser.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                        help="run the scenes as Ray tasks on the cluster at ADDRESS (host:port, "
                        "ray://host:port or auto), or on a local Ray started for the batch")
    parser.add_argument("--op", default="disassembly", choices=("disassembly", "assembly"))
    parser.add_argument("--planner", default=",".join(DEFAULT_CHAIN),
                        help="planner chain, comma separated (default: sp plan's)")
    parser.add_argument("--time-limit", type=float, help="the planner's seconds per scene (sp plan's "
                        "--plan-time-limit; default: sp plan's)")
    parser.add_argument("--kill-after", type=float, help="hard wall-clock limit per scene attempt in "
                        "seconds (default: twice --time-limit plus 60, or 3600; 0: none)")
    parser.add_argument("--retries", type=int, default=1, help="further attempts of a scene whose "
                        "worker crashed (default 1)")
    parser.add_argument("--tolerance", type=float, help="contact tolerance in model units "
                        "(default 1e-4 of the bounding-box diagonal)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the sampling planners")
    parser.add_argument("--units", help="the scenes' length unit (mm, cm, m, inch) where they have none")
    parser.add_argument("--force", action="store_true", help="plan every scene again, even those "
                        "with a valid plan in RESULTS_DIR")
    parser.add_argument("--redo-incomplete", action="store_true",
                        help="plan again the scenes whose earlier plan is incomplete")
    robot_arguments(parser)


def options_from_args(args) -> PlanOptions:
    """The :class:`PlanOptions` of ``sp batch`` arguments, validated (bad ones raise SpError)."""
    from ..model import UNIT_METRES
    from ..query import available_planners
    chain = tuple(x.strip() for x in args.planner.split(",") if x.strip())
    if not chain:
        raise SpError("--planner names no planner")
    known = available_planners()
    unknown = [c for c in chain if c not in known]
    if unknown:
        raise SpError(f"unknown planner {', '.join(unknown)}; available: {', '.join(sorted(known)) or 'none'}")
    if args.time_limit is not None and not args.time_limit > 0:
        raise SpError("--time-limit must be positive")
    if args.units is not None and args.units not in UNIT_METRES:
        raise SpError(f"unknown unit {args.units!r}; use one of {', '.join(UNIT_METRES)}")
    if (args.robot_base or args.tool) and not args.robot:
        raise SpError("--robot-base and --tool need --robot")
    return PlanOptions(args.op, chain, args.time_limit, args.tolerance, args.seed, args.units,
                       args.robot, args.robot_base, args.tool)


def run(args, ui) -> int:
    scenes_in = list(args.scenes)
    address = args.ray
    if address and not _ADDRESS.match(address):
        # "--ray SCENE ...": argparse took the first scene for the address
        scenes_in.insert(0, address)
        address = ""
    if args.workers is not None and args.workers < 1:
        raise SpError("--workers must be 1 or more")
    if args.retries < 0:
        raise SpError("--retries must be 0 or more")
    if args.kill_after is not None and args.kill_after < 0:
        raise SpError("--kill-after must be 0 (none) or more")
    if not scenes_in:
        raise SpError("sp batch needs at least one scene (a file, a folder or a list file)")
    options = options_from_args(args)
    scenes = expand_scenes(scenes_in)
    if not scenes:
        raise SpError("no scene found in " + ", ".join(scenes_in))
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise SpError(f"{out}: not a folder")
    kill_after = -1.0 if args.kill_after is None else args.kill_after
    bar = ui.progress()
    state: dict = {"task": None, "done": 0}

    def on_event(e: Event) -> None:
        if e.kind in ("result", "resumed"):
            state["done"] += 1
            bar.update(state["task"], completed=state["done"], description=f"planned {e.scene.name}")
            r = e.result
            if ui.interactive and r is not None and not r.complete and not r.resumed:
                bar.console.print(f"[bold yellow]{r.status.value}[/] {r.scene}: {r.reason}")
        elif e.kind == "retry":
            log.warning("%s: %s; trying again (attempt %d)", e.scene.path, e.result.reason, e.attempt)

    with bar:
        state["task"] = bar.add_task("planning", total=len(scenes))
        try:
            report = run_batch(scenes, out, options, workers=args.workers, ray=address is not None,
                               ray_address=address or None, retries=args.retries, kill_after=kill_after,
                               force=args.force, redo_incomplete=args.redo_incomplete, on_event=on_event)
        except KeyboardInterrupt:
            ui.info(f"interrupted: the finished scenes are in {out} (run again to resume)")
            return 130
    if not ui.quiet:
        _print_report(report, ui, out)
    return 0 if report.complete else 2


def _print_report(report: BatchReport, ui, out: Path) -> None:
    from rich.table import Table
    c = report.counts()
    bad = [r for r in report.results if not r.complete]
    if bad:
        t = Table(title=f"{len(bad)} of {c['scenes']} scenes without a complete plan")
        for col in ("scene", "status", "reason"):
            t.add_column(col)
        for r in bad[:50]:
            t.add_row(r.scene, r.status.value, r.reason)
        if len(bad) > 50:
            t.add_row("...", "", f"{len(bad) - 50} more in summary.csv")
        ui.err.print(t)
    warned = sum(bool(r.warnings) for r in report.results)
    if warned:
        ui.err.print(f"{warned} scene(s) logged warnings: see 'warnings' in {out / 'summary.json'} "
                     "(sp -v batch prints them)")
    parts = [f"{c['complete']} complete"]
    for s in ("incomplete", "timeout", "crashed", "error", "pending"):
        if c[s]:
            parts.append(f"{c[s]} {s}")
    ui.err.print(f"{c['scenes']} scenes: {', '.join(parts)}"
                 + (f" ({c['resumed']} from an earlier run)" if c["resumed"] else "")
                 + f"; {report.seconds:.1f} s, {report.workers} "
                 + ("Ray tasks in flight" if report.backend == "ray" else "workers")
                 + f"; wrote {out / 'summary.csv'}")
