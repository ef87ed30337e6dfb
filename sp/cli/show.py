"""``sp show``: pictures and animations of a scene and its plan, written to ``.html``, ``.png`` or
``.gif`` files (``-o`` may repeat). The command's options and the terminal are here; the pictures
are :mod:`sp.viz`'s."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..viz import SUFFIXES, VizError, animation, figure, save_html, save_png, still

__all__ = ["add_arguments", "run"]

EXAMPLES = """examples:
  sp plan scenes/blocks_model.sp -o plan.json
  sp show scenes/blocks_model.sp --plan plan.json -o plan.html       # interactive, offline
  sp show scenes/blocks_model.sp --plan plan.json -o plan.gif -o plan.png --step 3 --labels
  sp show scenes/blocks_model.sp -o assembly.png --labels --color-by part
"""


def _vec(text: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.replace(" ", "").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: three numbers 'x,y,z'") from None
    if len(v) != 3:
        raise argparse.ArgumentTypeError(f"{text!r}: three numbers 'x,y,z'")
    return v  # type: ignore[return-value]


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a size 'WIDTHxHEIGHT', e.g. 800x600") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height between 16 and 8192")
    return w, h


def add_arguments(parser) -> None:
    """The options of ``sp show``."""
    parser.epilog = EXAMPLES
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("scene", help="the scene: .sp, .igs, a mesh folder or a scene.toml/json")
    parser.add_argument("--plan", help="a plan JSON (from sp plan) to show step by step")
    parser.add_argument("-o", "--output", action="append", required=True, metavar="OUT",
                        help="file to write: .html (interactive, self-contained), .png (a still) or "
                        ".gif (the whole plan); repeat for several")
    parser.add_argument("--step", type=int, help="the moment to show in .html and .png: 0 assembled, "
                        "K during step K (1-based, as in sp plan's table), N+1 done (.html default: "
                        "the whole animation; .png default: 0); a .gif always shows the whole plan")
    parser.add_argument("--at", type=float, default=0.5, help="how far along the step's path, 0..1 "
                        "(default 0.5)")
    parser.add_argument("--labels", action="store_true", help="write part names")
    parser.add_argument("--boundary", action="store_true", help="draw the plan's boundary box")
    parser.add_argument("--approach", action="store_true", help="draw each step's approach direction")
    parser.add_argument("--paths", action="store_true", help="draw every removal path (dotted), and the "
                        "other paths kept by sp plan --paths K (dashed)")
    parser.add_argument("--no-robot", action="store_true", help="do not draw the robot")
    parser.add_argument("--color-by", choices=("state", "part"), default="state",
                        help="colour by state (present, moving, out, unresolved) or by part")
    parser.add_argument("--removed", choices=("ghost", "hide"), default="ghost",
                        help="parts out of the assembly: faint where they are, or hidden")
    parser.add_argument("--up", type=_vec, help="the direction drawn upward 'x,y,z' (default: the "
                        "first approach direction)")
    parser.add_argument("--eye", type=_vec, help="the direction toward the viewer 'x,y,z'")
    parser.add_argument("--size", type=_size, help="picture size WxH in pixels (.png default 900x700, "
                        ".gif 480x360)")
    parser.add_argument("--frames-per-step", type=int, help="frames along each step's path "
                        "(.html default 8, .gif 5)")
    parser.add_argument("--units", help="the scene's length unit (mm, cm, m, inch) when it has none")
    parser.add_argument("--json", action="store_true",
                        help="print what was written as JSON: {\"written\": [{\"path\", \"kind\", \"bytes\"}]}")


def run(args, ui) -> int:
    """``sp show``: write each ``-o`` file."""
    from ..formats import load
    from ..plan import Plan
    outs = [Path(o) for o in args.output]
    for o in outs:
        if o.suffix.lower() not in SUFFIXES:
            raise VizError(f"{o}: cannot write {o.suffix or 'a file without a suffix'!r}; use .html, .png or .gif")
    asm = load(args.scene, units=args.units)
    plan = Plan.load(args.plan) if args.plan else None
    if plan is None and any(o.suffix.lower() == ".gif" for o in outs):
        raise VizError("a GIF animates a plan: give --plan PLAN (sp plan SCENE -o PLAN makes one)")
    if args.frames_per_step is not None and args.frames_per_step < 1:
        raise VizError("--frames-per-step must be at least 1")
    style = dict(labels=args.labels, boundary=args.boundary, approach=args.approach, paths=args.paths,
                 robot=not args.no_robot, color_by=args.color_by, removed=args.removed, up=args.up,
                 eye=args.eye)
    written = []
    with ui.progress() as bar:
        for o in outs:
            suf = o.suffix.lower()
            task = bar.add_task(f"writing {o.name}", total=None)
            if suf == ".html":
                fig = figure(asm, plan, step=args.step, at=args.at,
                             frames_per_step=args.frames_per_step or 8, **style)
                save_html(fig, o)
                kind = "html"
            elif suf == ".png":
                save_png(still(asm, plan, step=args.step, at=args.at, size=args.size or (900, 700),
                               **style), o)
                kind = "png"
            else:
                def tick(done, total, task=task):
                    bar.update(task, completed=done, total=total)
                animation(asm, plan, frames_per_step=args.frames_per_step or 5,
                          size=args.size or (480, 360), progress=tick, **style).save(o)
                kind = "gif"
            bar.update(task, completed=1, total=1)
            written.append({"path": str(o), "kind": kind, "bytes": o.stat().st_size})
    if args.json:
        print(json.dumps({"written": written}, indent=2))
    else:
        for w in written:
            ui.info(f"wrote {w['path']} ({w['bytes'] / 1024:.0f} KiB)")
    return 0
