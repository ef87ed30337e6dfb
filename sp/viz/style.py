"""The drawing options and colours of sp.viz: :class:`Style` (every field a keyword of the drawing
functions), the colours of the part states and of the parts, and :class:`VizError`."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import SpError

__all__ = ["Style", "VizError", "STATE_COLORS", "PART_COLORS", "STATES", "ROBOT_COLOR", "OUT_OPACITY",
           "SUFFIXES", "make_style"]

#: Colours of the part states.
STATE_COLORS = {"present": "#4c78a8", "moving": "#f58518", "out": "#b9b2ab", "unresolved": "#e45756"}
#: Colours of the parts with ``color_by="part"`` (Tableau 10), in ``assembly.names`` order, cycled.
PART_COLORS = ("#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
               "#9c755f", "#bab0ac")
STATES = tuple(STATE_COLORS)
ROBOT_COLOR = "#666666"
OUT_OPACITY = 0.22

#: The files sp.viz writes, by suffix.
SUFFIXES = (".html", ".png", ".gif")


class VizError(SpError):
    """A picture cannot be made: bad options, a plan that does not fit the scene, a missing package."""


# ------------------------------------------------------------------------------------ options


@dataclass(frozen=True)
class Style:
    """What is drawn, and how (every field is a keyword argument of the drawing functions)."""

    labels: bool = False
    """Part names at the parts' centres."""
    boundary: bool = False
    """The plan's boundary box (the seed's enclosing boundary), dashed."""
    approach: bool = False
    """The step's approach direction: an arrow from outside the boundary toward the assembly."""
    paths: bool = False
    """The removal paths of every step (the track of each moving part's centre), dotted."""
    robot: bool = True
    """The robot's links where a step has a robot."""
    xray: bool = True
    """In stills and GIFs, the moving part shows through the parts in front of it (a part taken
    out of a slot or a maze is seen inside it)."""
    color_by: str = "state"
    """``"state"`` (see :data:`STATE_COLORS`) or ``"part"`` (:data:`PART_COLORS`)."""
    removed: str = "ghost"
    """Parts that are out of the assembly: ``"ghost"`` (faint, where they are) or ``"hide"``."""
    up: tuple[float, float, float] | None = None
    """The direction drawn upward; None: the plan's first approach direction (the seed's "top"),
    else the assembly's best approach direction."""
    eye: tuple[float, float, float] | None = None
    """Direction from the model toward the viewer; None: an oblique view from the up side that
    shows the faces the parts leave through."""
    title: str | None = None
    """A title; None: the scene name and the step."""

    def __post_init__(self) -> None:
        if self.color_by not in ("state", "part"):
            raise VizError(f"color_by must be 'state' or 'part', not {self.color_by!r}")
        if self.removed not in ("ghost", "hide"):
            raise VizError(f"removed must be 'ghost' or 'hide', not {self.removed!r}")
        for name in ("up", "eye"):
            v = getattr(self, name)
            if v is not None:
                a = np.asarray(v, dtype=float).reshape(-1)
                if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
                    raise VizError(f"{name} must be 3 numbers, not all zero")
                object.__setattr__(self, name, tuple(float(x) for x in a))


def make_style(options: dict) -> Style:
    """The :class:`Style` of a drawing function's keywords: the fields themselves, or ``style=Style(...)``
    with fields that replace its own; an unknown keyword is a :class:`VizError`."""
    if isinstance(options.get("style"), Style):
        base = options.pop("style")
        if options:
            try:
                return replace(base, **options)
            except TypeError as e:
                raise VizError(f"unknown drawing option: {e}") from None
        return base
    try:
        return Style(**options)
    except TypeError as e:
        raise VizError(f"unknown drawing option: {e}; options are "
                       f"{', '.join(Style.__dataclass_fields__)}") from None
