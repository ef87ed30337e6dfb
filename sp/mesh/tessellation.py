"""How finely curves are cut into chords: :class:`Tessellation` and its default.

Tessellation policy (see DESIGN.md, "Contact"): a mesh never creates interference the true solids
do not have. Material (a primitive reached through an even number of difference right-hand sides)
is tessellated *inside* its true shape, cavities (the right-hand side of a difference) *outside*
(see :mod:`sp.mesh.primitives`). The chord tolerance (the largest distance between a true curve and
its chords) is ``min(chord_rel * radius, chord_abs)``, with ``chord_rel = 1e-3`` by default: 0.1 % of
each circle's radius, which keeps volumes within about 0.1 % of the exact value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Tessellation", "DEFAULT_TESSELLATION"]


@dataclass(frozen=True)
class Tessellation:
    """How finely curves are cut into chords."""

    chord_rel: float = 1e-3
    """Largest chord sagitta as a fraction of the curve's radius."""
    chord_abs: float = math.inf
    """Largest chord sagitta in model units (the collision world sets it from the tolerance)."""
    min_segments: int = 16
    """Fewest chords per full turn."""
    max_segments: int = 2048
    """Most chords per full turn."""

    def segments(self, radius: float, scale: float | None = None) -> int:
        """Chords per full turn for a circle of ``radius``; ``scale`` (default: the radius) is the
        size that the relative chord tolerance refers to."""
        if not radius > 0:
            return self.min_segments
        s = min(self.chord_rel * (radius if scale is None else scale), self.chord_abs)
        ratio = min(max(s / radius, 1e-12), 1.0)
        n = math.pi / math.acos(1.0 - ratio) if ratio < 1 else 3
        return int(min(self.max_segments, max(self.min_segments, math.ceil(n))))

    def sagitta(self, radius: float, n: int) -> float:
        """The gap between a circle of ``radius`` and its circumscribed ``n``-gon, at the corners."""
        return radius * (1.0 / math.cos(math.pi / n) - 1.0)


DEFAULT_TESSELLATION = Tessellation()
