"""Part names from CAD round-trip, whatever they are: names that are reserved words of ``.sp``
(``block``, ``union``), words sp uses elsewhere (``model``, ``part``), and names with spaces and
quotes (``O'Brien bracket``) come back the same through ``.sp``, IGES and the plan JSON."""

from __future__ import annotations

import pytest

import sp
from sp import model as m
from sp.formats import iges, kr

NAMES = ["block", "model", "union", "part", "O'Brien bracket"]


def box(corner, size=(1.0, 1.0, 1.0)) -> m.Block:
    return m.Block(size, corner, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def scene(names) -> m.Assembly:
    """One unit block per name, in a row with a gap between them (each leaves straight up)."""
    return m.Assembly(tuple(m.Part(n, solid=box((2.0 * k, 0.0, 0.0))) for k, n in enumerate(names)),
                      units="mm")


def test_names_round_trip_through_sp(tmp_path):
    asm = scene(NAMES)
    path = tmp_path / "names.sp"
    sp.save(asm, path)
    back = sp.load(path)
    assert [p.name for p in back.parts] == NAMES
    assert back == asm  # the same names and the same geometry
    assert kr.loads(kr.dumps(asm)) == asm


@pytest.mark.parametrize("name", NAMES + ["partlist", "units", "Part-1.2", "back\\slash", "\u00e9crou"])
def test_each_name_alone_round_trips_through_sp(name):
    asm = scene([name])
    back = kr.loads(kr.dumps(asm))
    assert [p.name for p in back.parts] == [name]
    assert back == asm


def test_names_round_trip_through_iges(tmp_path):
    asm = scene(NAMES)
    path = tmp_path / "names.igs"
    iges.write(asm, path)
    back = iges.read(path)
    assert [p.name for p in back.parts] == NAMES
    assert back == asm
    assert [p.name for p in iges.reads(iges.dumps(asm)).parts] == NAMES


def test_names_round_trip_through_the_plan_json(tmp_path):
    names = ["block", "union", "O'Brien bracket"]
    asm = scene(names)
    plan = sp.plan(asm)
    path = tmp_path / "plan.json"
    plan.save(path)
    back = sp.plan.Plan.load(path)
    assert sorted(n for st in back.steps for n in st.parts) == sorted(names)
    assert [st.parts for st in back.steps] == [st.parts for st in plan.steps]
    assert sp.check(asm, back).ok
    # and the scene read back from .sp plans to the same names
    sp.save(asm, tmp_path / "names.sp")
    again = sp.load(tmp_path / "names.sp")
    assert sp.check(again, back).ok
