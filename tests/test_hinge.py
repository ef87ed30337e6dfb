"""The hinge planner: slide along a pin and swing about a hinge on it, or turn about it (a screw)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sp
from sp.errors import PlanningError
from sp.check import check
from sp.query import Status, load_planners
from sp.search import plan
from sp.world import World

import fcl  # noqa: F401 (a dependency: missing, it fails)

from planners.hinge import HingePlanner, candidates  # noqa: E402
from planners.kit import check_path  # noqa: E402

from conftest import needs_shared, removal_query  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes"
ATA = REPO.parent / "shared" / "data" / "ata-rotational"


@pytest.fixture(scope="module")
def key_world():
    return World(sp.load(SCENES / "rotation_key.sp"))


def test_hinges_start_at_both_ends_of_the_bearing_and_the_screw_comes_last(key_world):
    w = key_world
    q = removal_query(w, "key_1")
    cands = candidates(w, "key_1", q.directions, pivot_step=0.5, per_end=8)
    # the key bears on the base over its whole box; its longest extent is along y (the stem)
    first = [c for c in cands if abs(c.slide[1]) > 0.99]
    assert cands[:len(first)] == first and len(first) == 2 * 8 * 2 + 1
    swings, screw = first[:-1], first[-1]
    assert screw.screw and not any(c.screw for c in swings)
    ys = [c.hinge[1] for c in swings[::2]]
    # the bearing: the key's box where it meets the base's (widened by two tolerances)
    kb, bb = w.part_box("key_1"), w.part_box("base_1")
    box = type(kb)(np.maximum(kb.lo, bb.lo - 2 * w.tolerance), np.minimum(kb.hi, bb.hi + 2 * w.tolerance))
    assert box.hi[1] < kb.hi[1]                           # the stem sticks out of the base
    step = 0.5 * w.resolution
    assert ys[0] == pytest.approx(box.lo[1]) and ys[1] == pytest.approx(box.hi[1])
    assert ys[2] == pytest.approx(box.lo[1] + step) and ys[3] == pytest.approx(box.hi[1] - step)
    # every hinge is on the line along the slide axis through the bearing's centre
    centre = 0.5 * (box.lo + box.hi)
    for c in first:
        assert np.allclose(c.hinge[[0, 2]], centre[[0, 2]])
        assert abs(float(np.dot(c.axis, c.slide))) < 1e-9 or c.screw


def test_the_key_turns_about_its_stem_and_leaves(key_world):
    w = key_world
    w.set_present(w.names)
    r = HingePlanner().plan(removal_query(w, "key_1"))
    assert r.status is Status.FOUND, r.tried
    assert r.detail["screw"] and r.detail["max_rotation_deg"] > 60     # the crossbar turned
    assert np.allclose(r.path[0], [0, 0, 0, 1, 0, 0, 0])
    assert w.outside_boundary("key_1", r.path[-1])
    assert check_path(w, "key_1", r.path, w.resolution / 4, first_only=False).bad == ()
    # deterministic: the same query gives the same path
    again = HingePlanner().plan(removal_query(w, "key_1", seed=7))
    assert np.array_equal(again.path, r.path)


def test_a_plan_with_the_hinge_planner_passes_the_check():
    asm = sp.load(SCENES / "rotation_key.sp")
    result = plan(asm, planners=("straight", "hinge"), time_limit=60, check=True)
    assert result.complete, result.unresolved
    assert [s.planner for s in result.steps] == ["hinge", "straight"]
    assert check(asm, result).ok


def test_a_part_that_is_not_held_on_a_pin_is_blocked():
    w = World(sp.load(SCENES / "l_slot.sp"))
    part = w.names[0]
    r = HingePlanner().plan(removal_query(w, part))
    assert r.status is Status.BLOCKED and not r.found
    assert r.detail["tried"] == r.detail["candidates"] > 0
    assert r.blockers                                   # who was in the way


def test_the_time_cap_ends_the_query(key_world):
    w = key_world
    r = HingePlanner(max_seconds=0.05).plan(removal_query(w, "key_1"))
    assert r.status is Status.TIMEOUT and r.path is None
    assert r.detail["tried"] < r.detail["candidates"]


def test_groups_are_refused_and_bad_settings_named(key_world):
    r = HingePlanner().plan(_group_query(key_world))
    assert r.status is Status.BLOCKED and "groups" in r.tried[0]
    for bad in ({"max_seconds": 0}, {"max_cells": 0}, {"pivot_step": -1}, {"per_end": 0},
                {"max_rotation_deg": 270}):
        with pytest.raises(PlanningError, match="hinge"):
            HingePlanner(**bad)
    with pytest.raises(PlanningError, match="hinge"):
        load_planners(["hinge"], {"hinge": {"per_end": 0}})
    assert load_planners(["hinge"])[0].cost == 20


def _group_query(world):
    import dataclasses
    return dataclasses.replace(removal_query(world, "key_1"), part=("key_1", "base_1"))


@needs_shared
def test_ata_11356_slides_and_swings_about_the_end_of_its_pin(tmp_path):
    """The body on a pin with two collars (ATA general/11356): only a slide along the pin, a swing
    of about 20 degrees about a hinge near one end of its bearing, and a slide out frees it."""
    from sp.formats.meshdir import import_ata, read
    asm = read(import_ata(ATA / "general" / "11356", tmp_path))
    w = World(asm, tolerance=0.006)
    r = HingePlanner().plan(removal_query(w, "1"))
    assert r.status is Status.FOUND, r.tried
    assert not r.detail["screw"] and 10 < r.detail["max_rotation_deg"] < 45
    pin = w.part_box("0")
    assert abs(r.detail["hinge"][1] - w.part_box("1").lo[1]) < 0.1      # near the -y end
    assert pin.lo[0] < r.detail["hinge"][0] < pin.hi[0]
    assert check_path(w, "1", r.path, w.resolution / 4, first_only=False).bad == ()
    result = plan(asm, planners=("straight", "hinge"), time_limit=60, tolerance=0.006, check=True)
    assert result.complete and result.steps[0].planner == "hinge"
    assert check(asm, result).ok
