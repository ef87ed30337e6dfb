"""The seed's Appendix C text of a plan: for each step the motion vector, then the part's
description (as ``.sp`` facts) at its initial position (``sp plan --text``).

It reads a plan through its attributes only (operation, scene, complete, steps, unresolved), so
that the formats never import the plan module.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .. import geometry as g
from ..model import Assembly
from . import kr

__all__ = ["plan_text", "seed_number"]


def plan_text(plan, assembly) -> str:
    """The seed's Appendix C layout: for each step the motion vector, then the part's description
    (as ``.sp`` facts) at its initial position.

    For an insertion the initial position is outside the assembly and the vector moves it into
    place; for a removal it is the assembled position and the vector moves it out. Curved or
    multi-segment paths list every segment's vector in order.
    """
    out = [f"% sp plan: {plan.operation}" + (f" of {plan.scene}" if plan.scene else "") +
           ("" if plan.complete else " (incomplete)")]
    for s in plan.steps:
        for name in s.parts:
            part = assembly.part(name)
            start = s.path[0]
            vecs = []
            for a, b in zip(s.path[:-1], s.path[1:]):
                vecs.append(np.asarray(b[:3]) - np.asarray(a[:3]))
            for v in vecs:
                out.append("(" + ", ".join(seed_number(x) for x in v) + ")")
            rot = g.quat_angle(s.path[-1][3:7]) > 1e-12 or g.quat_angle(s.path[0][3:7]) > 1e-12
            if rot:
                out.append("% this path also rotates the part: " + "; ".join(
                    "pose(" + ", ".join(f"{x:.6g}" for x in p) + ")" for p in s.path))
            if part.solid is not None:
                moved = g.transformed(part.solid, g.pose_matrix(start)) if \
                    not np.allclose(start, g.IDENTITY) else part.solid
                text = kr.dumps(Assembly((replace(part, solid=moved, attributes=()),)))
                body = text.split("\n", 1)[1]
                out.append(body.rstrip("\n"))
            else:
                out.append(f"% {name}: a mesh part ({part.mesh.source or 'no file'})")
            out.append("")
    for u in plan.unresolved:
        out.append(f"% unresolved: {', '.join(u.parts)} ({u.reason}"
                   + (f"; blocked by {', '.join(u.blocked_by)}" if u.blocked_by else "") + ")")
    return "\n".join(out).rstrip("\n") + "\n"


def seed_number(x: float) -> str:
    """The seed's number form: ``0.525E+01``, ``-(0.525E+01)``."""
    x = float(x) + 0.0
    if x == 0:
        return "0.00E+00"
    e = int(math.floor(math.log10(abs(x)))) + 1
    mant = abs(x) / 10 ** e
    if mant >= 1.0:
        mant /= 10
        e += 1
    digits = f"{mant:.6f}".rstrip("0")
    if len(digits.split(".")[1]) < 2:
        digits = f"{mant:.2f}"
    s = f"{digits}E{'+' if e >= 0 else '-'}{abs(e):02d}"
    return f"-({s})" if x < 0 else s
