"""Shared by the tests: where the repository is, and the scene files in it."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
"""The repository root."""

SCENES = REPO / "scenes"
"""The example scenes (``scenes/*.sp``)."""

SHARED = REPO.parent / "shared"
"""The shared folder beside the checkout (real test data in ``shared/data``). Tests that need it
skip only when this folder itself is absent; a file missing inside it is a failure, and
``.ci/run`` fails where the folder is absent."""

needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason=f"the shared folder is not at {SHARED}")
"""Mark a test that reads ``../shared``: skipped only where the folder itself is absent."""


def shared_file(*parts: str) -> Path:
    """A path under ``../shared``: skips where ``../shared`` is absent, fails where it is there but
    the path is missing (a shipped file is never a reason to skip)."""
    if not SHARED.is_dir():
        pytest.skip(f"the shared folder is not at {SHARED}")
    path = SHARED.joinpath(*parts)
    assert path.exists(), f"{path} is missing from the shared folder"
    return path


DATA = REPO / "tests" / "data" / "sp"
"""The ``.sp`` test data: the seed's fragments (``seed_*.sp``) and one file per entity kind (``kinds/``)."""


def scenes(folder: Path = SCENES, pattern: str = "*.sp") -> list[Path]:
    """The files under ``folder`` (recursively) that match ``pattern``, sorted: for parametrize."""
    return sorted(Path(folder).rglob(pattern))


def assert_valid_removal(world, part, path):
    """``path`` starts at the assembled pose, ends outside the boundary, and every motion passes
    the world's check at a quarter of its resolution (what ``sp check`` does)."""
    import numpy as np
    from sp import geometry as g
    assert np.allclose(path[0], g.IDENTITY)
    assert world.outside_boundary(part, path[-1])
    for a, b in zip(path[:-1], path[1:]):
        assert world.check_motion(part, a, b, resolution=world.resolution / 4).valid


def work_clock_of(world):
    """The work clock (:mod:`sp.clock`) counting ``world``'s collision work, as ``--reproducible``
    plans do: deterministic budgets in tests."""
    from sp import clock
    c = world.counters
    return clock.work_clock(lambda: clock.work_seconds(c.checks, c.pairs, c.pair_near))


def removal_query(world, part, seed=0, time_limit=30.0):
    """A removal query of ``part`` along its principal axes and their opposites (as the search
    poses it, without a deadline)."""
    from sp import heuristics as h
    from sp.query import RemovalQuery
    dirs = []
    for a in h.principal_axes(world.assembly.part(part)):
        dirs += [a, -a]
    return RemovalQuery(part, world, tuple(dirs), None, time_limit, seed)


def run_main(capsys, *args) -> tuple[int, str, str]:
    """``sp ARGS`` in this process (the command's code path without its final ``os._exit``):
    (exit code, stdout, stderr)."""
    from sp.cli import main
    try:
        code = main([str(a) for a in args])
    except SystemExit as e:  # argparse
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err
