"""The ``sp`` command.

    sp info SCENE [--json]                      parts, volumes, envelopes, principal axes, overlaps
    sp plan SCENE [-o plan.json] [--op ...]     a disassembly, assembly or repair plan
    sp check SCENE PLAN                         re-validate a plan independently
    sp convert SCENE -o OUT                     .sp, .igs, .stl/.obj/.glb/.ply

The CLI owns the terminal: progress bars when stderr is a terminal, a summary table at the end.
Errors are printed in one or two lines, never as a traceback (``--debug`` shows one); exit status
1 for bad input, and for ``sp plan`` 2 when the plan is incomplete.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

__all__ = ["main"]

EXAMPLES = {
    "info": "example:\n  sp info scenes/blocks_model.sp\n  sp info scenes/blocks_model.sp --json",
    "plan": ("examples:\n  sp plan scenes/blocks_model.sp -o plan.json\n"
             "  sp plan scenes/blocks_model.sp --op assembly --text\n"
             "  sp plan scenes/blocks_model.sp --op repair --target inblock_1\n"
             "  sp plan scenes/blocks_model.sp --robot ur5e\n"
             "  sp plan scenes/reach_faces.sp --robot ur5e --robot-base=-600,150,0\n"
             "  sp plan scenes/l_slot.sp --planner straight,axis-path,rrtconnect --time-limit 60"),
    "check": "example:\n  sp check scenes/blocks_model.sp plan.json",
    "convert": ("examples:\n  sp convert scenes/blocks_model.sp -o blocks_model.igs\n"
                "  sp convert scenes/blocks_model.igs -o blocks_model.sp\n"
                "  sp convert scenes/blocks_model.sp -o blocks_model.glb"),
}

#: Subcommands contributed by other modules: (name, module, help). Each module defines
#: ``add_arguments(parser)`` and ``run(args, ui) -> int``.
EXTENSIONS = [
    ("show", "sp.cli.show", "pictures and animations of a scene and its plan (HTML, PNG, GIF)"),
    ("batch", "sp.cli.batch", "plan many scenes in parallel (process pool or Ray)"),
]


class UI:
    """Terminal output: rich when available, progress only on a terminal."""

    def __init__(self, quiet: bool = False):
        from rich.console import Console
        self.out = Console(highlight=False, soft_wrap=True)
        self.err = Console(stderr=True, highlight=False, soft_wrap=True)
        self.quiet = quiet
        self.interactive = self.err.is_terminal and not quiet

    def progress(self):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
        return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), console=self.err, transient=True,
                        disable=not self.interactive)

    def info(self, msg: str) -> None:
        if not self.quiet:
            self.err.print(msg)


# ------------------------------------------------------------------------------------ parsers


class _Parser(argparse.ArgumentParser):
    """argparse, but bad options exit 1: plan-format.md gives exit status 2 to incomplete plans."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(1, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="sp", description="sp: a strategy planner for robotic assembly, disassembly and repair "
        "(after NASA CR-175319, 1985).",
        epilog="example:\n  sp plan scenes/blocks_model.sp -o plan.json && sp check scenes/blocks_model.sp "
        "plan.json\n\nrun 'sp COMMAND --help' for a command's options.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"sp {_version()}")
    p.add_argument("-v", "--verbose", action="count", default=0, help="log more (-vv: debug, with OMPL logs)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary")
    p.add_argument("--debug", action="store_true", help="show a traceback on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    # the same three options after the command too (`sp plan -q ...`); SUPPRESS keeps a value
    # given before the command when none is given after it
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    def add(name, help_):
        return sub.add_parser(name, help=help_, description=help_, epilog=EXAMPLES.get(name), parents=[common],
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    q = info = add("info", "parts, volumes, envelopes, principal axes and overlaps of a scene")
    q.add_argument("scene")
    q.add_argument("--json", action="store_true", help="print JSON (keys: parts, bounds, overlaps)")
    q.add_argument("--units", help="the scene's length unit (mm, cm, m, inch) when it has none")
    q.add_argument("--tolerance", type=float, help="overlap tolerance (default 1e-4 of the diagonal)")

    q = plan_ = add("plan", "plan a disassembly, assembly or repair")
    q.add_argument("scene", nargs="?")
    q.add_argument("-o", "--output", help="plan JSON to write (default: SCENE_NAME.plan.json here)")
    q.add_argument("--op", default="disassembly", choices=("disassembly", "assembly", "repair"))
    q.add_argument("--target", action="append", help="repair target part (repeat for several)")
    q.add_argument("--planner", default=None, help="expert override of the planner chain, comma "
                   "separated (default: " + ",".join(_default_chain()) + "; "
                   "'sp plan --list-planners' lists them)")
    q.add_argument("--list-planners", action="store_true", help="list the planners and exit")
    q.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="budget of each part query, all planners together (default "
                   f"{_defaults()[0]:g}); it starts again whenever a part has left")
    q.add_argument("--plan-time-limit", type=float, default=None, metavar="SECONDS",
                   help=f"budget of the whole plan, reading and meshing the scene included (default "
                   f"{_defaults()[1]:g})")
    q.add_argument("--paths", type=int, default=1, metavar="K",
                   help="keep up to K removal paths per step (distinct exits, shortest first), for a "
                   "robot that cannot reach the first; sp show draws them")
    q.add_argument("--tolerance", type=float, help="contact tolerance in model units "
                   "(default 1e-4 of the bounding-box diagonal)")
    q.add_argument("--seed", type=int, default=0, help="random seed of the sampling planners")
    q.add_argument("--text", action="store_true", help="also print the plan in the seed's Appendix C layout")
    q.add_argument("--json", action="store_true", help="print the plan JSON to stdout")
    q.add_argument("--units", help="the scene's length unit (mm, cm, m, inch) when it has none")
    q.add_argument("--reproducible", action="store_true",
                   help="budget in collision work, not seconds, and write no measured times: the same inputs give "
                        "the same file on any machine and at any load")
    robot_arguments(q)

    q = check_ = add("check", "re-validate a plan independently (exit 0 when every step holds)")
    q.add_argument("scene")
    q.add_argument("plan")
    q.add_argument("--resolution", type=float, help="motion resolution (default: 4x finer than the planner's)")
    q.add_argument("--tolerance", type=float, help="override the plan's tolerance")
    q.add_argument("--units", help="the scene's length unit when it has none")
    q.add_argument("--oracle", choices=("world", "exact", "both"), default="world",
                   help="world: the collision world re-built at a finer resolution (default); exact: "
                        "exact Boolean intersections at poses no point of the part moves more than "
                        "--step-fraction of the tolerance apart (sp/oracle.py); both: the two, and "
                        "where they disagree the pose and both measurements")
    q.add_argument("--step-fraction", type=float, default=None,
                   help="exact oracle: largest move of any point of the part between two samples, as a "
                        "fraction of the tolerance (default 0.5)")
    q.add_argument("--time-limit", type=float, default=EXACT_TIME_LIMIT, metavar="SECONDS",
                   help="exact oracle: the seconds it may take (default %(default)g); past them it "
                        "gives no verdict, says how far it got, and sp check exits 2")

    q = convert = add("convert", "convert a scene: .sp, .igs/.iges, .stl, .obj, .ply, .glb")
    q.add_argument("scene")
    q.add_argument("-o", "--output", required=True)
    q.add_argument("--units", help="the scene's length unit when it has none")

    for q in (info, plan_, check_, convert):
        q.add_argument("--mesh-accuracy", type=float, default=None, metavar="REL",
                       help="chordal deflection of B-rep (STEP, B-rep IGES) tessellation, relative to "
                       "each part's size (default: sp's stated accuracy)")
    for name, module, help_ in EXTENSIONS:
        # a module that cannot be imported is a broken install: an error, not a missing command
        mod = __import__(module, fromlist=["add_arguments"])
        q = add(name, help_)
        mod.add_arguments(q)
        q.set_defaults(_extension=mod)
    return p


def _default_chain() -> tuple[str, ...]:
    from ..query import DEFAULT_CHAIN
    return DEFAULT_CHAIN


def _defaults() -> tuple[float, float]:
    from ..query import DEFAULT_PLAN_TIME_LIMIT, DEFAULT_QUERY_TIME_LIMIT
    return DEFAULT_QUERY_TIME_LIMIT, DEFAULT_PLAN_TIME_LIMIT


def robot_arguments(q) -> None:
    q.add_argument("--robot", help="check robot reach: a robot name (see scenes/robots) or a URDF file")
    q.add_argument("--robot-base", metavar="POSE", help="robot base pose 'x,y,z[,qw,qx,qy,qz]' in model "
                   "units, the same for every step (default: in front of each step's approach face); "
                   "write --robot-base=-600,150,0 when it starts with a minus")
    q.add_argument("--tool", help="tool name (see scenes/tools; default: by part attributes)")


def _version() -> str:
    from .. import __version__
    return __version__


# ------------------------------------------------------------------------------------ commands


def _load(path, units=None, mesh_accuracy=None):
    from ..formats import load
    if mesh_accuracy is None:
        return load(path, units=units)
    if not (1e-5 <= mesh_accuracy <= 0.1):
        from ..errors import SpError
        raise SpError(f"--mesh-accuracy must be a relative deflection from 1e-05 to 0.1, not {mesh_accuracy:g}")
    return load(path, units=units, mesh_accuracy=mesh_accuracy)


def cmd_info(args, ui: UI) -> int:
    from ..info import scene_info
    asm = _load(args.scene, args.units, args.mesh_accuracy)
    info = scene_info(asm, tolerance=args.tolerance)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.table import Table
    t = Table(title=f"{args.scene}: {len(info['parts'])} parts" +
              (f", units {asm.units}" if asm.units else ", unitless"))
    brep = any(p.get("brep_volume") is not None for p in info["parts"])
    for col in ("part", "primitives", "volume") + (("brep volume",) if brep else ()) + (
            "envelope min", "envelope max", "first axis", "attributes"):
        t.add_column(col)
    for p in info["parts"]:
        bv = ([] if not brep else ["-" if p["brep_volume"] is None else f"{p['brep_volume']:.6g}"
              + (" [bold red]differs[/]" if p["brep_mismatch"] else "")])
        t.add_row(p["name"], str(p["primitives"]), f"{p['volume']:.6g}", *bv, _v(p["envelope"]["min"]),
                  _v(p["envelope"]["max"]), _v(p["principal_axes"][0]) if p["principal_axes"] else "-",
                  ", ".join(p["attributes"]))
    ui.out.print(t)
    b = info["bounds"]
    ui.out.print(f"bounds {_v(b['min'])} .. {_v(b['max'])}")
    if info["overlaps"]:
        for a, b2, vol in info["overlaps"]:
            ui.out.print(f"[bold red]overlap[/] {a} / {b2}: volume {vol:.6g}")
    else:
        ui.out.print("no two parts overlap")
    for p in info["parts"]:
        if p.get("surface"):
            ui.out.print(f"[yellow]surface[/] {p['name']}: an open mesh, collisions use its triangles; "
                         f"its volume and axes from {p['volume_from']}")
    placed = sorted({p["placement"] for p in info["parts"] if p.get("placement")})
    if placed:
        ui.out.print("placed by " + "; ".join(placed))
    for a, b2, depth in info.get("allowances", ()):
        ui.out.print(f"allowance {a} / {b2}: overlap depth about {depth:.4g} as assembled (motions may "
                     "keep it, not deepen it)")
    for a, b2, depth in info.get("gross_overlaps", ()):
        how = "more than the smaller part's size" if depth is None else f"about {depth:.4g}"
        ui.out.print(f"[bold red]gross overlap[/] {a} / {b2}: depth {how}, more than a tenth of "
                     "the smaller part's size; sp plan refuses it")
    return 0


def _v(x) -> str:
    return "(" + ", ".join(f"{float(c):.4g}" for c in x) + ")"


def cmd_plan(args, ui: UI) -> int:
    from ..errors import PlanningError
    from ..query import available_planners
    if args.list_planners:
        for name, ep in sorted(available_planners().items()):
            ui.out.print(f"{name:16s} {ep.value}")
        return 0
    if args.scene is None:
        raise PlanningError("sp plan needs a SCENE (see 'sp plan --help')")
    for opt in ("time_limit", "plan_time_limit"):
        v = getattr(args, opt)
        if v is not None and not (v > 0 and v < float("inf")):
            raise PlanningError(f"--{opt.replace('_', '-')} must be a positive number of seconds, not {v:g}")
    import time
    loading = time.monotonic()
    asm = _load(args.scene, args.units, args.mesh_accuracy)
    loaded = time.monotonic() - loading  # --plan-time-limit covers reading and meshing the scene too
    if args.planner is None:
        chain = _default_chain()
    else:
        chain = tuple(x.strip() for x in args.planner.split(",") if x.strip())
        if not chain:
            raise PlanningError("--planner names no planner (sp plan --list-planners)")
    query_limit, plan_limit = _defaults()
    if args.time_limit is not None:
        query_limit = args.time_limit
    if args.plan_time_limit is not None:
        plan_limit = args.plan_time_limit
    if plan_limit is not None:
        plan_limit = max(1e-3, plan_limit - loaded)
    robot = None
    if args.robot:
        from ..robot import ReachOptions, reach_checker
        robot = reach_checker(asm, ReachOptions(args.robot, base=args.robot_base, tool=args.tool,
                                                seed=int(args.seed or 0)))
    elif args.robot_base or args.tool:
        raise PlanningError("--robot-base and --tool need --robot")
    target = None
    if args.target:
        target = tuple(x for t in args.target for x in t.split(",") if x)
        if len(target) == 1:
            target = target[0]
    out = Path(args.output) if args.output else Path(Path(args.scene).stem + ".plan.json")
    from ..search import PlanOptions, plan
    options = PlanOptions(operation=args.op, target=target, planners=chain, time_limit=plan_limit,
                          query_time_limit=query_limit, tolerance=args.tolerance, seed=args.seed, robot=robot,
                          scene=args.scene, check=True, reproducible=args.reproducible, paths=args.paths)
    progress_bar = ui.progress()
    state = {"task": None}

    def on_event(e):
        if e.kind == "start":
            state["task"] = progress_bar.add_task("planning", total=e.total)
        elif e.kind == "try" and state["task"] is not None:
            label = e.part if isinstance(e.part, str) else "+".join(e.part)
            left = "" if e.query_left is None else f"  {e.query_left:.0f} s for this try"
            if e.plan_left is not None:
                left += f", {e.plan_left:.0f} s left for the plan"
            progress_bar.update(state["task"], description=f"{e.planner}: {label}{left}")
        elif e.kind == "step" and state["task"] is not None:
            progress_bar.update(state["task"], completed=e.done)

    from ..errors import PlanInterrupted
    try:
        with progress_bar:
            result = plan(asm, options, progress=on_event)
    except PlanInterrupted as e:
        e.plan.save(out)
        ui.info(f"interrupted: wrote the partial plan ({len(e.plan.steps)} steps, incomplete) to {out}")
        return 2
    result.save(out)
    if args.json:
        sys.stdout.write(result.dumps())
    if args.text:
        sys.stdout.write(result.to_text(asm))
    if not ui.quiet:
        _summary(result, ui, out)
    return 0 if result.complete else 2


def _label(d) -> str:
    from ..geometry import direction_label
    return "-" if d is None else direction_label(d, digits=4)


def _summary(result, ui: UI, out: Path) -> None:
    import numpy as np
    from rich.table import Table
    t = Table(title=f"{result.operation} plan: {len(result.steps)} steps")
    for col in ("#", "part", "action", "planner", "approach", "poses", "length"):
        t.add_column(col)
    for k, s in enumerate(result.steps, 1):
        length = float(np.sum(np.linalg.norm(np.diff(s.path[:, :3], axis=0), axis=1)))
        t.add_row(str(k), ", ".join(s.parts), s.action, s.planner, _label(s.approach),
                  str(len(s.path)), f"{length:.4g}")
    ui.err.print(t)
    for u in result.unresolved:
        ui.err.print(f"[bold yellow]unresolved[/] {', '.join(u.parts)}: {_reason(u)}")
    chain = list(result.stats.get("planners") or [])
    if result.unresolved and chain and set(chain) <= {"straight"} and \
            any(u.reason == "not-found" for u in result.unresolved):
        ui.err.print("only straight moves were tried (--planner); the default chain also tries "
                     "multi-segment, follow, hinge, screw and OMPL removals")
    tried = result.stats.get("tolerances_tried")
    if tried:
        ui.err.print("tolerance: " + " -> ".join(f"{t:.3g}" for t in tried) + " (parts were not found at the "
                     f"finer ones); the plan is valid at {result.tolerance:.3g}, give --tolerance to hold one")
    for a, b, depth in result.allowances:
        ui.err.print(f"allowance {a} / {b}: they overlap by about {depth:.3g} as assembled; motions that "
                     "keep that overlap are valid, motions that deepen it are not")
    st = result.stats
    ui.err.print(f"{'complete' if result.complete else '[bold yellow]incomplete[/]'}, "
                 f"{st.get('seconds', 0):.2f} s, {st.get('collision_checks', 0)} collision checks; "
                 f"wrote {out}")


_REASON_TEXT = {
    "not-found": "not found within budget",
    "inseparable": "inseparable (every small motion of each part collides)",
    "blocked": "blocked: a fastening and the geometry deadlock",
    "unreachable": "unreachable by the robot",
    "timeout": "the plan's time ran out before it was tried in full",
}


def _reason(u) -> str:
    """One line on an unresolved entry: why, what stopped it, what was tried."""
    text = _REASON_TEXT.get(u.reason, u.reason)
    if u.cycle:
        text += " (" + "; ".join(u.cycle) + ")"
    if u.blocked_by:
        text += f"; met {', '.join(u.blocked_by)}"
    if u.planners:
        text += f"; tried {', '.join(u.planners)}"
    if u.seconds is not None and u.checks is not None and u.planners:
        text += f" for {u.seconds:.1f} s, {u.checks} collision checks"
    return text


EXACT_TIME_LIMIT = 600.0
"""Seconds ``sp check --oracle exact`` may take by default. It samples every pose of a motion in
contact exactly, at about 0.3 s a pose with a ball test: an interfering thread unscrewed over three
turns (about 150,000 poses) would take hours."""


def cmd_check(args, ui: UI) -> int:
    import math

    from ..errors import PlanningError
    from ..check import check
    from ..plan import Plan
    for opt in ("resolution", "tolerance", "step_fraction", "time_limit"):
        v = getattr(args, opt, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise PlanningError(f"--{opt.replace('_', '-')} must be a positive number, not {v:g}")
    oracle = getattr(args, "oracle", "world")
    asm = _load(args.scene, args.units, args.mesh_accuracy)
    p = Plan.load(args.plan)
    rep = ex = None
    if oracle in ("world", "both"):
        rep = check(asm, p, resolution=args.resolution, tolerance=args.tolerance)
    from .. import oracle as eo
    stopped = None
    if oracle in ("exact", "both"):
        from ..check import NoVerdict, check_exact_within
        ex = check_exact_within(asm, p, getattr(args, "time_limit", None) or EXACT_TIME_LIMIT,
                                tolerance=args.tolerance,
                                step_fraction=args.step_fraction or eo.DEFAULT_STEP_FRACTION)
        if isinstance(ex, NoVerdict):
            stopped, ex = ex.line() + " (--time-limit)", None
    tag = (lambda name: f"{name}: ") if oracle == "both" else (lambda name: "")
    for msg in rep.problems if rep is not None else ():
        print(f"{args.plan}: {tag('world')}{msg}")
    for msg in ex.problems if ex is not None else ():
        print(f"{args.plan}: {tag('exact')}{msg}")
    if stopped:
        print(f"{args.plan}: {stopped}")
        if rep is not None and not rep.ok:
            return 1
        if rep is not None:
            ui.info(f"world: ok: {len(p.steps)} steps hold ({rep.checks} collision checks at resolution "
                    f"{rep.resolution:.4g}, tolerance {rep.tolerance:.4g})")
        return 2
    if oracle == "both":
        import numpy as np

        from ..geometry import interpolate
        from ..mesh import Tessellation
        from ..world import World
        world = None
        for d in eo.compare(rep.problems, ex):
            said = lambda lines: "fails" if lines else "passes"
            print(f"{args.plan}: disagreement at {'the plan' if d.step is None else f'step {d.step}'}: "
                  f"world {said(d.world)}, exact {said(d.exact)}")
            if d.step is None:
                continue
            if world is None:  # the check's own world (same tolerance, meshes and resolution)
                world = World(asm, tolerance=rep.tolerance, resolution=args.resolution, resolution_scale=0.25,
                              tessellation=Tessellation(chord_rel=math.inf, chord_abs=rep.tolerance / 16))
            s = p.steps[d.step - 1]
            present = eo.present_before(p, asm.names, d.step) - set(s.parts)
            world.set_present(present)
            for o in d.deepest[:3]:
                hit = world.collisions(o.part, np.asarray(o.pose))
                print(f"  exact's deepest: {o.line()}; world at that pose: "
                      + (f"collides with {', '.join(sorted(hit))}" if hit else "free"))
            for part in s.parts:
                for j, (a, b) in enumerate(zip(s.path[:-1], s.path[1:]), 1):
                    mc = world.check_motion(part, a, b, resolution=args.resolution)
                    if mc.valid:
                        continue
                    pose = interpolate(a, b, mc.last_valid)
                    ov = eo.overlaps_at(asm, part, sorted(mc.blockers), pose, ex.tolerance)
                    allow = {k: eo.allowed_overlap(ex.assembled.get(tuple(sorted((part, k))), 0.0), ex.tolerance)
                             for k in ov}
                    print(f"  world's first collision: {part} with {', '.join(sorted(mc.blockers))} at segment "
                          f"{j}, s~{mc.last_valid:.4f}, pose [{', '.join(f'{x:.6g}' for x in pose)}]; exact "
                          "there: " + ", ".join(f"{k} {v:.4g} (allowed {allow[k]:.4g})" for k, v in ov.items()))
                    break
    ok = (rep is None or rep.ok) and (ex is None or ex.ok)
    if ok:
        parts = []
        if rep is not None:
            parts.append(f"{rep.checks} collision checks at resolution {rep.resolution:.4g}, tolerance "
                         f"{rep.tolerance:.4g}")
        if ex is not None:
            parts.append("exact: " + ex.summary())
        ui.info(f"ok: {len(p.steps)} steps hold ({'; '.join(parts)})"
                + ("" if p.complete else "; the plan is marked incomplete"))
        return 0
    return 1


def cmd_convert(args, ui: UI) -> int:
    from ..formats import save
    asm = _load(args.scene, args.units, args.mesh_accuracy)
    save(asm, args.output)
    ui.info(f"wrote {args.output} ({len(asm.parts)} parts)")
    return 0


COMMANDS = {"info": cmd_info, "plan": cmd_plan, "check": cmd_check, "convert": cmd_convert}


def main(argv=None) -> int:
    code = _main(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    if argv is None:
        # skip interpreter finalisation: OMPL's nanobind bindings print "leaked" warnings there,
        # which a user must never see
        os._exit(code)
    return code


def _main(argv=None) -> int:
    from ..errors import SpError
    parser = _parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.verbose == 0 else
                        (logging.INFO if args.verbose == 1 else logging.DEBUG),
                        format="sp: %(levelname)s: %(message)s")
    os.environ.setdefault("SP_VERBOSE", str(args.verbose))
    if args.command is None:
        parser.print_help()
        return 1
    ui = UI(quiet=args.quiet)
    try:
        ext = getattr(args, "_extension", None)
        if ext is not None:
            return int(ext.run(args, ui) or 0)
        return COMMANDS[args.command](args, ui)
    except SpError as e:
        if args.debug:
            raise
        msg = str(e).strip()
        print(f"sp: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("sp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    except Exception as e:  # an internal error: one line, the traceback on request
        if args.debug:
            raise
        print(f"sp: internal error: {type(e).__name__}: {e} (run with --debug for the traceback; "
              "please report it)", file=sys.stderr)
        return 1

