"""Shared by the tests: where the repository is, and the scene files in it."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
"""The repository root."""

SCENES = REPO / "scenes"
"""The example scenes (``scenes/*.sp``)."""

DATA = REPO / "tests" / "data" / "sp"
"""The ``.sp`` test data: the seed's fragments (``seed_*.sp``) and one file per entity kind (``kinds/``)."""


def scenes(folder: Path = SCENES, pattern: str = "*.sp") -> list[Path]:
    """The files under ``folder`` (recursively) that match ``pattern``, sorted: for parametrize."""
    return sorted(Path(folder).rglob(pattern))


def removal_query(world, part, seed=0, time_limit=30.0):
    """A removal query of ``part`` along its principal axes and their opposites (as the search
    poses it, without a deadline)."""
    from sp import heuristics as h
    from sp.query import RemovalQuery
    dirs = []
    for a in h.principal_axes(world.assembly.part(part)):
        dirs += [a, -a]
    return RemovalQuery(part, world, tuple(dirs), None, time_limit, seed)
