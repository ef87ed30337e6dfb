"""Determinism (issue 8): the same scene, options and ``--seed`` give the same plan, byte for byte.

``sp plan --reproducible`` plans on the work clock (:mod:`sp.clock`): every budget, down to a
sampling planner's share of a stage, is spent in collision work rather than in seconds, so the plan
does not depend on the machine's speed or load. It writes the measured times as 0, with
``"reproducible": true``. Each case runs ``sp plan --seed 3 --time-limit 30`` three times, in
separate processes with different ``PYTHONHASHSEED`` (hash order must never leak into a plan), all
three at once (a loaded machine): twice with ``--reproducible`` (the files must be equal byte for
byte) and once without (on the wall clock; where nothing ends on a time share, that file must differ
from those only in the measured fields: the times, the counters and the ``stats.reproducible``
flag). The rotation key's R^3 stage cannot solve it and ends on its share: on the wall clock that
share depends on the load (a run in CI once found the key a round later), on the work clock it
does not. :func:`test_a_slow_machine_plans_the_same` runs the same plan on a clock five times
faster (a machine five times slower).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import sp
from sp.search import plan

from conftest import REPO, SCENES

TIMING_FIELDS = ("stats.seconds", "stats.per_part.*.seconds", "stats.reproducible")
"""The only fields in which a plan written without ``--reproducible`` may differ from one written
with it (``*``: any part)."""


def _run(scene, chain: str, out, hashseed: int, reproducible: bool, seed: int = 3) -> subprocess.Popen:
    env = dict(os.environ, PYTHONHASHSEED=str(hashseed))
    args = [sys.executable, "-m", "sp.cli", "-q", "plan", str(scene), "-o", str(out), "--planner", chain,
            "--seed", str(seed), "--time-limit", "30"] + (["--reproducible"] if reproducible else [])
    return subprocess.Popen(args, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _leaves(d, path=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (str(k),))
    elif isinstance(d, list):
        for k, v in enumerate(d):
            yield from _leaves(v, path + (str(k),))
    else:
        yield path, d


def differing_fields(a: dict, b: dict) -> set[str]:
    """Dotted paths of the leaves in which two plans differ (present in one only, or unequal)."""
    la, lb = dict(_leaves(a)), dict(_leaves(b))
    return {".".join(k) for k in set(la) | set(lb) if la.get(k, KeyError) != lb.get(k, KeyError)}


def _timing(field: str) -> bool:
    parts = field.split(".")
    return (field in ("stats.seconds", "stats.reproducible", "stats.work_seconds", "stats.collision_checks",
                      "stats.pair_tests", "stats.motion_checks")
            or (len(parts) == 4 and parts[:2] == ["stats", "per_part"] and parts[3] == "seconds")
            or (len(parts) == 3 and parts[0] == "unresolved" and parts[2] in ("seconds", "checks")))


def three_runs(tmp_path, scene, chain: str):
    """(reproducible bytes, reproducible bytes, plain bytes) of three concurrent runs."""
    outs = [tmp_path / f"{k}.json" for k in "abc"]
    procs = [_run(scene, chain, outs[0], 1, True), _run(scene, chain, outs[1], 2, True),
             _run(scene, chain, outs[2], 3, False)]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode in (0, 2), err
    return tuple(o.read_bytes() for o in outs)


CASES = {
    "straight, blocks model": (SCENES / "blocks_model.sp", "straight"),
    "axis-path, L slot": (SCENES / "l_slot.sp", "straight,axis-path"),
    "rrtconnect, rotation key": (SCENES / "rotation_key.sp", "straight,rrtconnect"),
}
ON_A_TIME_SHARE = {"rrtconnect, rotation key"}
"""Cases in which a planner stage ends on its share of the time: a plain (wall-clock) run of them
may take other tries."""
_RUNS: dict = {}


def runs(case: str, tmp_path_factory):
    """The three runs of a case, made once per session."""
    if case not in _RUNS:
        scene, chain = CASES[case]
        _RUNS[case] = three_runs(tmp_path_factory.mktemp("det"), scene, chain)
    return _RUNS[case]
@pytest.mark.parametrize("case", list(CASES))
def test_same_inputs_same_plan_byte_for_byte(case, tmp_path_factory):
    a, b, c = runs(case, tmp_path_factory)
    assert a == b, sorted(differing_fields(json.loads(a), json.loads(b)))
    da, dc = json.loads(a), json.loads(c)
    assert da["stats"]["reproducible"] is True and "reproducible" not in dc["stats"]
    assert da["complete"] and dc["complete"]
    diff = differing_fields(da, dc)
    if case not in ON_A_TIME_SHARE:
        assert all(_timing(f) for f in diff), sorted(f for f in diff if not _timing(f))
    assert "stats.seconds" in diff   # the plain run did measure its time


class _FastClock:
    """``time`` with a monotonic clock that runs ``factor`` times fast (a slower machine)."""

    def __init__(self, factor: float):
        import time
        self._time, self._factor, self._t0 = time, factor, time.monotonic()

    def monotonic(self) -> float:
        return self._t0 + self._factor * (self._time.monotonic() - self._t0)

    def __getattr__(self, name):
        return getattr(self._time, name)


def test_a_slow_machine_plans_the_same(monkeypatch):
    """A reproducible plan is the same on a machine five times slower (the planning clock's wall
    clock runs five times fast), counters included; a plain plan is not (its stage shares end after
    less work, and the search goes on differently): the work clock is what makes the difference."""
    import sp.clock
    scene = SCENES / "rotation_key.sp"
    asm = sp.load(scene)
    kw = dict(planners=("straight", "rrtconnect"), seed=3, query_time_limit=30, scene=str(scene))
    fast = plan(asm, reproducible=True, **kw)
    wall = plan(asm, **kw)
    monkeypatch.setattr(sp.clock, "time", _FastClock(5.0))
    slow = plan(asm, reproducible=True, **kw)
    slow_wall = plan(asm, **kw)
    assert fast.complete and fast.stats["reproducible"] is True
    assert fast.dumps() == slow.dumps()
    # on the wall clock the R^3 stage's share ends after less work and the key is found in
    # another round: the slow machine's plain plan took other tries
    assert slow_wall.stats["collision_checks"] != wall.stats["collision_checks"]


@pytest.mark.parametrize("chain", ["straight,axis-path", "straight,rrtconnect"])
def test_a_process_that_has_planned_before_plans_the_same(chain):
    """In one process, a second plan of the same scene is the same file (no state leaks from one
    plan into the next: caches, OMPL's seed generator). The L slot: OMPL solves it in its first
    stage, so nothing here ends on a time share."""
    scene = SCENES / "l_slot.sp"
    asm = sp.load(scene)
    first = plan(asm, planners=tuple(chain.split(",")), seed=3, reproducible=True, scene=str(scene))
    other = sp.load(SCENES / "maze.sp")
    plan(other, planners=tuple(chain.split(",")), seed=5, reproducible=True)
    second = plan(asm, planners=tuple(chain.split(",")), seed=3, reproducible=True, scene=str(scene))
    assert first.dumps() == second.dumps()


def test_the_seed_is_in_the_plan_and_changes_only_what_samples():
    """--seed is recorded; straight moves do not depend on it."""
    asm = sp.load(SCENES / "blocks_model.sp")
    a = plan(asm, seed=1, reproducible=True)
    b = plan(asm, seed=2, reproducible=True)
    assert a.stats["seed"] == 1 and b.stats["seed"] == 2
    da, db = a.to_json(), b.to_json()
    assert differing_fields(da, db) == {"stats.seed"}


def test_the_work_clock_prices_a_test_by_the_surface_that_lies_close():
    """FCL's narrow phase costs what the surfaces that lie close cost, not what the meshes weigh: a
    bolt threaded in its nut (a few thousand vertices, nearly all of its thread close to the nut's)
    costs milliseconds a test, a key in an ATA lock (7,600 collision vertices that touch at a few
    places) tens of microseconds. The work clock prices a test by the pair's near-contact size, so
    the thread's test is priced more than ten times the key's, though its meshes are smaller (the
    vertex-count price had it the other way round, and a reproducible ATA plan did a hundredth of
    the work its budget meant)."""
    from sp import clock
    from sp.world import World
    from conftest import shared_file
    bolt = World(sp.load(SCENES / "threaded" / "bolt_nut_rh"))
    key = World(sp.load(shared_file("data", "ata-rotational", "puzzle", "key_light_1")))

    def priced(world, part, other):
        world.reset_counters()
        assert world.is_valid(part, [0, 0, 0, 1, 0, 0, 0])
        c = world.counters
        assert c.pairs == 1
        return clock.work_seconds(c.checks, c.pairs, c.pair_near), c.pair_vertices, \
            world.near_size(world.index[part], world.index[other])

    (tb, vb, nb), (tk, vk, nk) = priced(bolt, "bolt", "nut"), priced(key, "1", "0")
    assert vb < vk and nb > 1000 > 100 > nk, (vb, vk, nb, nk)
    assert tb > 10 * tk
    assert 1e-3 < tb < 1e-2 and 5e-5 < tk < 5e-4, (tb, tk)  # the costs measured (sp.clock.NEAR_SECONDS)
    # the size is the pair's, either way round, and computed once
    assert bolt.near_size(bolt.index["nut"], bolt.index["bolt"]) == nb
