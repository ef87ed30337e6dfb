"""Pictures and animations of an assembly and its plan: an interactive HTML page (plotly), a PNG
still (matplotlib, headless) and an animated GIF.

::

    import sp, sp.viz as viz
    asm = sp.load("scenes/blocks_model.sp")
    plan = sp.plan(asm)
    viz.figure(asm, plan)                        # plotly figure: play/pause and a slider
    viz.still(asm, plan, step=3, labels=True)    # matplotlib figure of step 3, half way out
    viz.animation(asm, plan)                     # an animated GIF (shows itself in a notebook)
    viz.save(asm, plan, "plan.html")             # .html, .png or .gif by suffix

The command line: ``sp show SCENE [--plan PLAN] -o OUT.html|.png|.gif`` (``-o`` may repeat), in
:mod:`sp.cli.show`.

**States.** Every part is in one of four states at each moment of a plan, and is coloured by it:
``present`` (in the assembly, fixed), ``moving`` (the part of the current step), ``out`` (removed, or
not yet inserted: drawn faintly where it waits, or hidden with ``removed="hide"``) and
``unresolved`` (present, and listed in the plan's ``unresolved``). With ``color_by="part"`` each part
keeps a colour of its own and only the faintness of ``out`` parts tells the state.

**Steps.** ``step=0`` is the assembly before the first step, ``step=k`` (1-based, as numbered in
``sp plan``'s table) is step ``k`` a fraction ``at`` of the way along its path, and
``step=len(plan.steps) + 1`` is the end (every step done).

**Options.** The drawing options are the fields of :class:`Style`, given as keywords
(``labels=True``) or as ``style=Style(...)``; an unknown one is an error.

**Robot.** Where a step has a ``robot`` with joint values (``plan-format.md``: ``name, base, tool,
grasp, joints``, one joint vector per path pose), the arm is drawn as lines between its link frames
and the tool as its mesh on the flange, by forward kinematics (:class:`sp.robot.Robot`) of the
joints interpolated along the path; the robot and tool are found as ``sp check`` finds them
(``urdf``/``name``, ``tool_file``/``tool``). The robot works in metres, the base pose is in model
units. This (:mod:`sp.viz.robot`) is the only place where sp.viz imports torch.

Nothing here plans: the pictures are made from an :class:`sp.Assembly` and an :class:`sp.Plan`.
plotly, matplotlib and pillow are imported where they are used.

**Modules.** This package re-exports the public names of its submodules, each on the ones before it:

- :mod:`sp.viz.style`: the drawing options (:class:`Style`), the colours, :class:`VizError`;
- :mod:`sp.viz.scene`: the parts' display meshes, poses along a path, shared picture geometry;
- :mod:`sp.viz.robot`: the arm and tool of a step by forward kinematics (:class:`RobotView`);
- :mod:`sp.viz.states`: a plan as moments, each part's pose and state (:class:`Frame`);
- :mod:`sp.viz.view`: the picture's up and eye directions and its extent;
- :mod:`sp.viz.html`: the plotly figure and the HTML page;
- :mod:`sp.viz.raster`: the PNG still and the GIF (a z-buffer drawn into matplotlib).

:func:`save` (here) writes any of them by the file's suffix.
"""

from __future__ import annotations

from pathlib import Path

from .html import figure, save_html
from .raster import SUPERSAMPLE, Gif, animation, save_png, still  # noqa: F401
from .robot import RobotView
from .scene import VIEW_CHORD_REL  # noqa: F401
from .states import Frame, PartView, frame_at, frames
from .style import (OUT_OPACITY, PART_COLORS, ROBOT_COLOR, STATE_COLORS, STATES, SUFFIXES, Style,  # noqa: F401
                    VizError)

__all__ = ["Style", "PartView", "Frame", "RobotView", "Gif", "VizError", "STATE_COLORS", "PART_COLORS", "frame_at",
           "frames", "figure", "save_html", "still", "save_png", "animation", "save"]

# OUT_OPACITY, ROBOT_COLOR, STATES, SUFFIXES, SUPERSAMPLE and VIEW_CHORD_REL stay importable from
# here (as before the split), outside __all__.


def save(assembly, plan, path, *, step: int | None = None, at: float = 0.5, progress=None, **options) -> Path:
    """Write ``path`` by its suffix: ``.html`` (:func:`figure`), ``.png`` (:func:`still`) or
    ``.gif`` (:func:`animation`). ``options`` go to that function."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".html":
        return save_html(figure(assembly, plan, step=step, at=at, **options), path)
    if suf == ".png":
        return save_png(still(assembly, plan, step=step, at=at, **options), path)
    if suf == ".gif":
        if step is not None:
            raise VizError("a GIF animates the whole plan; --step is for .html and .png")
        return animation(assembly, plan, progress=progress, **options).save(path)
    raise VizError(f"{path}: cannot write {suf or 'a file without a suffix'!r}; use .html, .png or .gif")
