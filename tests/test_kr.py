"""The `.sp` reader and writer (sp/formats/kr/) against the format's spec (sp-format.md).

- round trips: read, write, read gives an equal model; write, read, write gives the same bytes;
  for every scene and test file, every entity kind, and random models (hypothesis);
- the seed's own fragments (Figures 1-3, Appendices B and C), repaired, in tests/data/sp/;
- bad input: one SceneError, at the right file, line, column and fact, naming the problem;
- random text and mutations of valid files give SceneError and nothing else; deep inputs load.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sp
from sp import geometry as g
from sp import model as m
from sp.errors import SceneError
from sp.formats import kr
from sp.mesh import MAX_CSG_DEPTH, MAX_CSG_PRIMITIVES

from conftest import DATA, SCENES, scenes

ALL_FILES = scenes(SCENES) + scenes(DATA)
BLOCKS = SCENES / "blocks_model.sp"

#: The spec's example (sp-format.md, "Example (the seed's Figure 1, made valid)"), verbatim.
SPEC_EXAMPLE = """\
partlist([block_1]).
block_1(lexsolid(curve_1, 1.0, 1.0, 1.0)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(1.0, 0.0, 0.0), end(0.0, 0.0, 0.0)).
line_2(start(0.0, 0.0, 0.0), end(0.0, 1.0, 0.0)).
line_3(start(0.0, 1.0, 0.0), end(1.0, 1.0, 0.0)).
line_4(start(1.0, 1.0, 0.0), end(1.0, 0.0, 0.0)).
"""

#: The polygon of a unit square in z = 0, for the small texts below.
SQUARE = """\
p(polygon([l1, l2, l3, l4])).
l1(start(0, 0, 0), end(1, 0, 0)).
l2(start(1, 0, 0), end(1, 1, 0)).
l3(start(1, 1, 0), end(0, 1, 0)).
l4(start(0, 1, 0), end(0, 0, 0)).
"""


def _round_trip(asm: m.Assembly) -> str:
    """Check both round-trip properties of ``asm``; return its text."""
    text = kr.dumps(asm)
    again = kr.loads(text)
    assert again == asm
    assert again.names == asm.names and again.units == asm.units
    assert [p.attributes for p in again.parts] == [p.attributes for p in asm.parts]
    assert kr.dumps(again) == text
    return text


# ---------------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("path", ALL_FILES, ids=lambda p: p.name)
def test_file_round_trips(path):
    asm = kr.read(path)
    assert asm.source == str(path)
    text = _round_trip(asm)
    assert text.startswith("partlist([")
    # one fact per line, each ending with a full stop
    assert all(line.endswith(").") for line in text.splitlines())
    assert sp.load(path) == asm  # load() dispatches .sp to kr


def test_spec_example_reads_and_writes_exactly():
    asm = kr.loads(SPEC_EXAMPLE)
    assert asm.names == ("block_1",)
    solid = asm.parts[0].solid
    assert isinstance(solid, m.LexSolid) and isinstance(solid.curve, m.Polygon)
    np.testing.assert_array_equal(solid.vector, [1.0, 1.0, 1.0])
    assert [ln.name for ln in solid.curve.lines] == ["line_1", "line_2", "line_3", "line_4"]
    assert kr.dumps(asm) == SPEC_EXAMPLE


def test_writer_layout():
    """One fact per line: the part, then its subparts, curves and lines, depth-first; a shared
    subtree is written once and referenced; attributes and units are kept."""
    def square(z):
        c = [(-1.0, -1.0, z), (1.0, -1.0, z), (1.0, 1.0, z), (-1.0, 1.0, z)]
        return m.Polygon([m.Line(c[i], c[(i + 1) % 4]) for i in range(4)])

    shank = m.LexSolid(m.Circle((0, 0, 0), 0.25), (0, 0, -2.0))
    bolt = m.Union(m.LexSolid(m.Circle((0, 0, 0), 0.375), (0, 0, 0.25)), shank)
    plate = m.Difference(m.LexSolid(square(0.0), (0, 0, -1.5)), shank)
    attrs = (m.Attribute("fastener"), m.Attribute("tool", ("socket_10",)), m.Attribute("mass", (0.2,)))
    asm = m.Assembly((m.Part("bolt_1", solid=bolt, attributes=attrs), m.Part("plate_1", solid=plate)),
                     units="inch")
    assert _round_trip(asm) == """\
partlist([bolt_1, plate_1]).
units(inch).
bolt_1(union(subpart_1, subpart_2), attributes([fastener, tool(socket_10), mass(0.2)])).
subpart_1(lexsolid(curve_1, 0.0, 0.0, 0.25)).
curve_1(circarc(center(0.0, 0.0, 0.0), radius(0.375))).
subpart_2(lexsolid(curve_2, 0.0, 0.0, -2.0)).
curve_2(circarc(center(0.0, 0.0, 0.0), radius(0.25))).
plate_1(difference(subpart_3, subpart_2)).
subpart_3(lexsolid(curve_3, 0.0, 0.0, -1.5)).
curve_3(polygon([line_1, line_2, line_3, line_4])).
line_1(start(-1.0, -1.0, 0.0), end(1.0, -1.0, 0.0)).
line_2(start(1.0, -1.0, 0.0), end(1.0, 1.0, 0.0)).
line_3(start(1.0, 1.0, 0.0), end(-1.0, 1.0, 0.0)).
line_4(start(-1.0, 1.0, 0.0), end(-1.0, -1.0, 0.0)).
"""
    again = kr.loads(kr.dumps(asm))
    # the shared shank is one object after reading, as before writing
    assert again.part("bolt_1").solid.b is again.part("plate_1").solid.b


@pytest.mark.parametrize("x", [0.1, 1 / 3, -1.5, 2.0 ** -1074, 1e-300, 1.7976931348623157e308, -0.0,
                               123456789.12345679, 1e22, 0.30000000000000004])
def test_numbers_round_trip_exactly(x):
    """Numbers are written with repr precision (reading gives the same float), negatives as -1.5:
    in an attribute (any finite number) and as a coordinate (where the model's size allows)."""
    centre = x if abs(x) < 1e6 else 0.0
    asm = m.Assembly((m.Part("c", solid=m.LexSolid(m.Circle((centre, 0.0, 0.0), 1.0), (0.0, 0.0, 1.0)),
                             attributes=(m.Attribute("mass", (x,)),)),))
    text = _round_trip(asm)
    assert f"mass({repr(float(x))})" in text and f"center({repr(float(centre))}, 0.0, 0.0)" in text
    back = kr.loads(text).parts[0]
    for value, want in ((back.attributes[0].args[0], x), (back.solid.curve.center[0], centre)):
        assert value == want and math.copysign(1.0, value) == math.copysign(1.0, want)


@pytest.mark.parametrize("text,value", [
    ("4", 4.0), ("-1.5", -1.5), ("0.25E+01", 2.5), ("0.25e+01", 2.5), (".5", 0.5), ("-.5", -0.5),
    ("-(0.10E+01)", -1.0), ("25E-1", 2.5), ("-(.5)", -0.5), ("0.1025E+02", 10.25)])
def test_number_forms(text, value):
    asm = kr.loads(f"c(lexsolid(circarc(center(0, 0, 0), radius(1)), 0, 0, {text})).")
    assert asm.parts[0].solid.vector[2] == value


def test_comments_white_space_and_layout_are_free():
    text = "% a comment\n  a(  lexsolid( p ,0,0,\n\n   1 ) ) . % another\n" + SQUARE.replace(", ", ",\n\t")
    assert kr.loads(text) == kr.loads("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE)


def test_byte_order_mark_and_crlf_line_ends_are_accepted(tmp_path):
    p = tmp_path / "bom.sp"
    p.write_bytes(b"\xef\xbb\xbf" + SPEC_EXAMPLE.replace("\n", "\r\n").encode())
    assert kr.read(p) == kr.loads(SPEC_EXAMPLE)
    with pytest.raises(SceneError) as info:  # columns count from the line's first visible character
        kr.loads("\ufeffa(lexsolid(p, 0, 0, #1)).")
    assert (info.value.line, info.value.column) == (1, 21)


def test_parts_without_partlist_are_the_unreferenced_solids_in_file_order():
    text = ("z_top(union(a, b)).\n"
            "a(lexsolid(p, 0, 0, 1)).\n"
            "b(lexsolid(p, 0, 0, -1)).\n"
            "c_alone(lexsolid(p, 0, 0, 2)).\n" + SQUARE)
    assert kr.loads(text).names == ("z_top", "c_alone")
    # a partlist picks and orders the parts (a referenced solid may be one)
    assert kr.loads("partlist([c_alone, a]).\n" + text).names == ("c_alone", "a")


def test_envelopes_are_ignored_and_attributes_kept(caplog):
    text = ("a(lexsolid(p, 0, 0, 1), envelope(9, 9, 9, 9, 9, 9), attributes([fragile, mass(-0.5), "
            "tool(socket_10), size(3), type(m6)])).\n"
            "b(lexsolid(p, 0, 0, 2), attributes([fastener])).\n"
            "partlist([a]).\n" + SQUARE)
    # b is not a part (the partlist leaves it out): its attributes are ignored, with a warning
    with caplog.at_level("WARNING", logger="sp"):
        asm = kr.loads(text, path="attrs.sp")
    assert "attributes of 'b' are ignored" in caplog.text
    part = asm.part("a")
    assert part.attributes == (m.Attribute("fragile"), m.Attribute("mass", (-0.5,)),
                               m.Attribute("tool", ("socket_10",)), m.Attribute("size", (3.0,)),
                               m.Attribute("type", ("m6",)))
    assert part.has_attribute("fragile") and part.attribute("mass").args == (-0.5,)
    # the envelope given is ignored: the solid is the one without it
    assert part.solid == kr.loads("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE).parts[0].solid
    text_out = _round_trip(asm)
    assert "envelope" not in text_out and "attributes([fragile, mass(-0.5)," in text_out


@pytest.mark.parametrize("unit", m.UNITS)
def test_units(unit):
    asm = kr.loads(f"units({unit}).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE)
    assert asm.units == unit
    assert _round_trip(asm).splitlines()[1] == f"units({unit})."
    assert kr.loads("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE).units is None


def test_names_the_writer_must_change():
    """Two different entities with one name, and a subpart named like a part, are written under new
    names; a subpart named like a reserved word keeps its name, quoted; the model reads back equal
    and the text is stable."""
    c1 = m.LexSolid(m.Circle((0, 0, 0), 1.0, name="dup"), (0, 0, 1.0), name="dup")
    c2 = m.LexSolid(m.Circle((5, 0, 0), 1.0, name="dup"), (0, 0, 1.0), name="part_b")
    c3 = m.LexSolid(m.Circle((9, 0, 0), 1.0), (0, 0, 1.0), name="union")
    asm = m.Assembly((m.Part("part_a", solid=m.Union(c1, c2)), m.Part("part_b", solid=c3)))
    text = _round_trip(asm)
    names = [line.split("(", 1)[0] for line in text.splitlines()[1:]]
    assert len(names) == len(set(names)), text
    assert "union" not in names and "'union'" in names
    assert names.count("part_b") == 1 and names.count("dup") == 1


def test_writer_refuses_what_the_format_cannot_hold():
    box = kr.loads("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE).parts[0].solid
    with pytest.raises(SceneError, match="is not a name"):
        kr.dumps(m.Assembly((m.Part("", solid=box),)))
    with pytest.raises(SceneError, match="is a mesh"):
        mesh = m.MeshData(np.eye(3), np.array([[0, 1, 2]]))
        kr.dumps(m.Assembly((m.Part("a", mesh=mesh),)))
    with pytest.raises(SceneError, match="non-finite"):
        kr.dumps(m.Assembly((m.Part("a", solid=m.LexSolid(m.Circle((0, 0, 0), math.inf), (0, 0, 1))),)))
    with pytest.raises(SceneError, match="attribute"):
        kr.dumps(m.Assembly((m.Part("a", solid=box, attributes=(m.Attribute("Mass"),)),)))


CAD_NAMES = ["block", "model", "union", "part", "partlist", "units", "line", "lexsolid", "Bolt M6",
             "it's", "a\\b", "tab\there", "x(y", "%comment", "Ünïcødé", "Part-1.2", "end\n", "\x07bell", "'"]


def test_any_part_name_round_trips_quoted_where_it_must_be():
    """Part names come from CAD: reserved words, capitals, spaces, quotes, brackets, comment signs,
    control characters and non-ASCII text all read back as they were written (issue 16)."""
    box = kr.loads("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE).parts[0].solid
    parts = tuple(m.Part(n, solid=m.LexSolid(box.curve, (0, 0, k + 1.0), name=n), attributes=(m.Attribute("fastener"),))
                  for k, n in enumerate(CAD_NAMES))
    asm = m.Assembly(parts)
    text = _round_trip(asm)
    back = kr.loads(text)
    assert back.names == tuple(CAD_NAMES) and back == asm
    heads = [ln.split("(lexsolid")[0] for ln in text.splitlines() if "(lexsolid" in ln]
    assert heads[:5] == ["'block'", "model", "'union'", "part", "'partlist'"]
    assert "'Bolt M6'" in heads and "'it\\'s'" in heads and "'\\u0007bell'" in heads


@pytest.mark.parametrize("text,names", [
    ("'block'(union(a, 'union')).\na(lexsolid(p, 0, 0, 1)).\n'union'(lexsolid(p, 0, 0, 2)).\n", ("block",)),
    ("partlist(['partlist', 'units']).\n'partlist'(lexsolid(p, 0, 0, 1)).\n'units'(lexsolid(p, 0, 0, 2)).\n",
     ("partlist", "units")),
    ("'A b\\u00e9\\'\\\\'(lexsolid(p, 0, 0, 1)).\n", ("A b\u00e9'\\",)),
    ("'q'(lexsolid('p', 0, 0, 1)).\n", ("q",)),  # quoting a plain name changes nothing
])
def test_quoted_names_are_read(text, names):
    assert kr.loads(text + SQUARE).names == names


@pytest.mark.parametrize("text,message,col", [
    ("'a(lexsolid(p, 0, 0, 1)).\n", "a quoted name is not closed on its line", 1),
    ("a(union(b, '')).\nb(lexsolid(p, 0, 0, 1)).\n", "an empty quoted name", 12),
    ("'a\\q'(lexsolid(p, 0, 0, 1)).\n", r"unknown escape '\\q'", 1),
    ("a('block'(size(1, 1, 1))).\n", r"a quoted name \('block'\) names a fact or refers to one", 3),
    ("a(lexsolid(p, 0, 0, 1)).\nblock(union(a, a)).\n", r"'block' is a reserved word and names a fact only in "
     r"quotes: 'block'\(...\)", 1),
])
def test_bad_quoted_names_are_scene_errors(text, message, col):
    with pytest.raises(SceneError, match=message) as info:
        kr.loads(text + SQUARE, path="q.sp")
    assert info.value.path == "q.sp" and info.value.column == col


def test_write_and_read_files(tmp_path):
    asm = kr.read(BLOCKS)
    out = tmp_path / "out.sp"
    kr.write(asm, out)
    assert kr.read(out) == asm
    sp.save(asm, tmp_path / "again.sp")
    assert (tmp_path / "again.sp").read_bytes() == out.read_bytes()


# ------------------------------------------------------------------------------- every entity kind


KIND_TEXTS = {
    "polygon": "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE,
    "polygon_inline_lines": "a(lexsolid(polygon([line(start(0, 0, 0), end(1, 0, 0)), "
                            "line(start(1, 0, 0), end(0, 1, 0)), line(start(0, 1, 0), end(0, 0, 0))]), 0, 0, 1)).",
    "circarc": "a(lexsolid(k, 0, 0, 2)).\nk(circarc(center(0, 0, 0), radius(1))).",
    "circarc_normal": "a(lexsolid(k, 1, 1, 1)).\nk(circarc(center(0, 0, 0), radius(1), normal(1, 1, 1))).",
    "ellipse_full": "a(lexsolid(k, 0, 0, 1)).\n"
                    "k(conicarc(type(ellipse), coefficients(0.25, 0, 1, 0, 0, -1), locus(0, 0, 0))).",
    "ellipse_arc": "a(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(ellipse), coefficients(0.25, 0, 1, 0, 0, -1), "
                   "locus(0, 0, 0), normal(0, 0, 1), start(2, 0, 0), end(-2, 0, 0))).",
    "parabola": "a(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(parabola), coefficients(1, 0, 0, 0, 1, -1), "
                "locus(0, 0, 0), start(-1, 0, 0), end(1, 0, 0))).",
    "hyperbola": "a(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(hyperbola), coefficients(1, 0, -1, 0, 0, -1), "
                 "locus(0, 0, 0), start(1.4142135623730951, -1, 0), end(1.4142135623730951, 1, 0))).",
    "composite": "a(lexsolid(k, 0, 0, 1)).\nk(composite([arc, l1])).\n"
                 "arc(conicarc(type(ellipse), coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0), "
                 "start(1, 0, 0), end(-1, 0, 0))).\nl1(start(-1, 0, 0), end(1, 0, 0)).",
    "lexsolid_oblique": "a(lexsolid(p, 0.5, -2, 1)).\n" + SQUARE,
    "revsolid_full": "a(revsolid(ax, k, 0.0, 0.0)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
                     "k(circarc(center(2, 0, 0), radius(0.5))).",
    "revsolid_partial": "a(revsolid(line(start(0, 0, 0), end(0, 0, 1)), k, 0.5, 2.5)).\n"
                        "k(polygon([line(start(1, 0, 0), end(2, 0, 0)), line(start(2, 0, 0), end(1, 0, 1)), "
                        "line(start(1, 0, 1), end(1, 0, 0))])).",
    "booleans": "u(union(a, b)).\ni(intersection(a, b)).\nd(difference(a, union(b, a)))."
                "\na(lexsolid(p, 0, 0, 1)).\nb(lexsolid(p, 0.5, 0, 1)).\n" + SQUARE,
    "attributes_units": "units(m).\na(lexsolid(p, 0, 0, 1), attributes([fastener, tool(socket_10), "
                        "mass(0.2), pos(-1, x)])).\n" + SQUARE,
    "block": "a(block(size(1, 2, 3), corner(0, 0, 0), xaxis(1, 1, 0), zaxis(0, 0, 1))).",
    "wedge": "a(wedge(size(2, 1, 1), topx(0.5), corner(0, 0, 0), xaxis(1, 0, 0), zaxis(0, 1, 1))).",
    "cylinder": "a(cylinder(height(2), radius(1), center(0, 0, 0), axis(0, 1, 1))).",
    "cone": "a(cone(height(3), radius(1), topradius(0), center(0, 0, 0), axis(1, 0, 0))).",
    "sphere": "a(sphere(radius(1), center(1, 2, 3))).",
    "torus": "a(torus(major(2), minor(0.5), center(0, 0, 0), axis(0, 0, 1))).",
    "ellipsoid": "a(ellipsoid(lengths(1, 2, 3), center(0, 0, 0), xaxis(1, 0, 0), zaxis(0, 0, 1))).",
}

KIND_TYPES = {
    "polygon": m.Polygon, "polygon_inline_lines": m.Polygon, "circarc": m.Circle, "circarc_normal": m.Circle,
    "ellipse_full": m.Conic, "ellipse_arc": m.Conic, "parabola": m.Conic, "hyperbola": m.Conic,
    "composite": m.Composite, "lexsolid_oblique": m.LexSolid, "revsolid_full": m.RevSolid,
    "revsolid_partial": m.RevSolid, "booleans": m.Difference, "attributes_units": m.LexSolid,
    "block": m.Block, "wedge": m.Wedge, "cylinder": m.Cylinder, "cone": m.ConeFrustum, "sphere": m.Sphere,
    "torus": m.Torus, "ellipsoid": m.Ellipsoid,
}


@pytest.mark.parametrize("kind", KIND_TEXTS)
def test_every_entity_kind_round_trips(kind):
    asm = kr.loads(KIND_TEXTS[kind])
    nodes = [n for p in asm.parts for n in m.walk(p.solid)]
    curves = [n.curve for n in nodes if isinstance(n, (m.LexSolid, m.RevSolid))]
    assert any(isinstance(x, KIND_TYPES[kind]) for x in nodes + curves)
    _round_trip(asm)


def test_entity_details_are_read():
    c = kr.loads(KIND_TEXTS["circarc_normal"]).parts[0].solid.curve
    np.testing.assert_array_equal(c.normal, [1, 1, 1])
    assert kr.loads(KIND_TEXTS["circarc"]).parts[0].solid.curve.normal is None
    e = kr.loads(KIND_TEXTS["ellipse_arc"]).parts[0].solid.curve
    assert e.kind == "ellipse" and e.is_arc
    np.testing.assert_array_equal(e.coefficients, [0.25, 0, 1, 0, 0, -1])
    np.testing.assert_array_equal(e.start, [2, 0, 0])
    assert not kr.loads(KIND_TEXTS["ellipse_full"]).parts[0].solid.curve.is_arc
    r = kr.loads(KIND_TEXTS["revsolid_partial"]).parts[0].solid
    assert (r.start_angle, r.end_angle, r.full_turn) == (0.5, 2.5, False)
    assert kr.loads(KIND_TEXTS["revsolid_full"]).parts[0].solid.full_turn
    w = kr.loads(KIND_TEXTS["wedge"]).parts[0].solid
    assert w.top_x == 0.5 and list(w.size) == [2, 1, 1]
    k = kr.loads(KIND_TEXTS["cone"]).parts[0].solid
    assert (k.height, k.radius, k.top_radius) == (3, 1, 0)
    u, i, d = kr.loads(KIND_TEXTS["booleans"]).parts
    assert isinstance(u.solid, m.Union) and isinstance(i.solid, m.Intersection)
    assert isinstance(d.solid, m.Difference) and isinstance(d.solid.b, m.Union)
    assert d.solid.a is d.solid.b.b  # the fact a, referenced twice, is one node


# ------------------------------------------------------------------------------------- random models


_NAME = st.from_regex(r"[a-z][a-z0-9_]{0,7}", fullmatch=True).filter(lambda s: s not in kr.RESERVED)
_ATOM = st.from_regex(r"[a-z][A-Za-z0-9_]{0,7}", fullmatch=True)
_COORD = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
_SIZE = st.floats(0.01, 50, allow_nan=False, allow_infinity=False)
_OPT_NAME = st.none() | _NAME


def _direction():
    return st.tuples(_COORD, _COORD, _COORD).filter(lambda v: np.linalg.norm(v) > 0.1)


@st.composite
def _box(draw):
    x, y, z = draw(_COORD), draw(_COORD), draw(_COORD)
    w, d, h = draw(_SIZE), draw(_SIZE), draw(_SIZE)
    c = [(x, y, z), (x + w, y, z), (x + w, y + d, z), (x, y + d, z)]
    lines = [m.Line(c[i], c[(i + 1) % 4], name=draw(_OPT_NAME)) for i in range(4)]
    sx, sy = (draw(st.floats(-2, 2)), draw(st.floats(-2, 2))) if draw(st.booleans()) else (0.0, 0.0)
    return m.LexSolid(m.Polygon(lines, name=draw(_OPT_NAME)), (sx * h, sy * h, h), name=draw(_OPT_NAME))


@st.composite
def _cylinder(draw):
    center, r, h = draw(st.tuples(_COORD, _COORD, _COORD)), draw(_SIZE), draw(_SIZE)
    if draw(st.booleans()):  # plane from the vector
        v = np.array(draw(_direction()))
        return m.LexSolid(m.Circle(center, r, name=draw(_OPT_NAME)), v, name=draw(_OPT_NAME))
    n = np.array(draw(_direction()))
    if draw(st.booleans()):
        return m.LexSolid(m.Circle(center, r, n, name=draw(_OPT_NAME)), n * (h / np.linalg.norm(n)),
                          name=draw(_OPT_NAME))
    return m.Cylinder(h, r, center, n, name=draw(_OPT_NAME))


@st.composite
def _block(draw):
    x = np.array(draw(_direction()))
    z = np.array(draw(_direction().filter(
        lambda v: np.linalg.norm(np.cross(g.unit(v), g.unit(x))) > 0.1)))
    return m.Block(draw(st.tuples(_SIZE, _SIZE, _SIZE)), draw(st.tuples(_COORD, _COORD, _COORD)), x, z,
                   name=draw(_OPT_NAME))


_OPS = (m.Union, m.Intersection, m.Difference)
_TREE = st.recursive(
    _box() | _cylinder() | _block(),
    lambda sub: st.builds(lambda op, a, b, nm: op(a, b, name=nm), st.sampled_from(_OPS), sub, sub, _OPT_NAME),
    max_leaves=6)
_ATTR = st.builds(m.Attribute, _ATOM, st.lists(_ATOM | _COORD, max_size=3).map(tuple))


@st.composite
def _assembly(draw):
    names = draw(st.lists(_NAME, min_size=1, max_size=4, unique=True))
    parts = [m.Part(n, solid=draw(_TREE), attributes=tuple(draw(st.lists(_ATTR, max_size=3)))) for n in names]
    return m.Assembly(tuple(parts), units=draw(st.sampled_from((None,) + m.UNITS)))


@settings(max_examples=120, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(_assembly())
def test_random_models_round_trip(asm):
    _round_trip(asm)


# ------------------------------------------------------------------------------------- the seed's text


def test_seed_figure1_is_the_spec_example():
    asm = kr.read(DATA / "seed_figure1_lexsolid.sp")
    assert asm == kr.loads(SPEC_EXAMPLE)
    assert kr.dumps(asm) == SPEC_EXAMPLE


def test_seed_figure2_cone_revsolid():
    asm = kr.read(DATA / "seed_figure2_revsolid.sp")
    cone = asm.part("cone_1").solid
    assert isinstance(cone, m.RevSolid) and cone.full_turn
    assert cone.axis.name == "line_5" and cone.curve.name == "curve_2"
    assert isinstance(cone.curve, m.Polygon) and len(cone.curve.lines) == 3
    # the profile is in a plane that holds the axis, and one of its sides is on the axis
    n = g.revsolid_plane_normal(cone)
    assert abs(np.dot(n, g.unit(cone.axis.vector))) < 1e-12
    on_axis = [ln for ln in cone.curve.lines
               if np.linalg.norm(np.cross(ln.vector, cone.axis.vector)) < 1e-12]
    assert len(on_axis) == 1


def test_seed_figure3_booleans():
    asm = kr.read(DATA / "seed_figure3_booleans.sp")
    assert asm.names == ("block_1", "block_2")
    b1, b2 = asm.part("block_1").solid, asm.part("block_2").solid
    assert isinstance(b1, m.Difference) and (b1.a.name, b1.b.name) == ("subblock_1", "hole_1")
    assert isinstance(b1.b.curve, m.Circle)
    assert isinstance(b2, m.Union) and (b2.a.name, b2.b.name) == ("subblock_2", "subblock_3")


def test_seed_appendix_b_sblock_1_is_the_blocks_model_sideblock():
    asm = kr.read(DATA / "seed_appendix_b_sblock_1.sp")
    assert asm.names == ("sblock_1",)
    side = asm.part("sblock_1").solid
    assert side == kr.read(BLOCKS).part("sblock_1").solid
    # the completed line_11 closes the polygon between line_10 and line_12
    lines = side.a.a.curve.lines
    assert [ln.name for ln in lines] == ["line_9", "line_10", "line_11", "line_12"]
    np.testing.assert_array_equal(lines[2].start, lines[1].end)
    np.testing.assert_array_equal(lines[2].end, lines[3].start)


#: Appendix C's vectors: the motion that assembles each part from the position it is listed at.
APPENDIX_C_VECTORS = {
    "base_1": (-5.25, 0, 0), "inblock_1": (-1.25, 0, 0), "sbolt_5": (-2.25, 0, 0),
    "sblock_1": (0, 0, -1.25), "sbolt_4": (0, 0, -2.25), "sbolt_3": (0, 0, -2.25),
    "topblock_1": (0, -3.25, 0), "sbolt_1": (0, -4.25, 0), "sbolt_2": (0, -4.25, 0),
    "overhang_1": (0, -3.25, 0), "lbolt_2": (0, -4.25, 0),
}


def test_seed_appendix_c_lists_the_parts_in_assembly_order():
    assert kr.read(DATA / "seed_appendix_c_parts.sp").names == tuple(APPENDIX_C_VECTORS)


@pytest.mark.parametrize("name", APPENDIX_C_VECTORS)
def test_seed_appendix_c_part_moved_by_its_vector_is_the_blocks_model_part(name):
    listed = kr.read(DATA / "seed_appendix_c_parts.sp").part(name)
    T = np.eye(4)
    T[:3, 3] = APPENDIX_C_VECTORS[name]
    assert g.transformed(listed.solid, T) == kr.read(BLOCKS).part(name).solid


# ----------------------------------------------------------------------------------------- bad input

# Each case: (id, text, entity, message pattern). "@" marks the place the error must name (it is
# removed before reading); without "@" the error has no line.
BAD = [
    ("missing_full_stop", "a(lexsolid(p, 0, 0, 1))@\n" + SQUARE, "a", r"expected '\.' at the end"),
    ("missing_paren", "a(lexsolid(p, 0, 0, 1)@.\n" + SQUARE, "a", r"expected ',' or '\)', got '\.'"),
    ("missing_bracket", "a(lexsolid(p, 0, 0, 1)).\np(polygon([l1, l2, l3, l4@)).\n" + SQUARE.split("\n", 1)[1],
     "p", r"expected ',' or '\]'"),
    ("stray_character", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE.replace("l2(start(1, 0, 0)", "l2(start(1, 0, 0)@#"),
     "l2", r"unexpected character '#'"),
    ("plus_sign", "a(lexsolid(p, 0, 0, @+1)).\n" + SQUARE, "a", r"no plus sign"),
    ("uppercase_fact_name", "a(lexsolid(p, 0, 0, 1)).\n@Box(lexsolid(p, 0, 0, 1)).\n" + SQUARE,
     None, r"lowercase letter, not 'B'"),
    ("uppercase_reference", "a(lexsolid(@P, 0, 0, 1)).\n" + SQUARE, "a", r"lowercase letter, not 'P'"),
    ("end_of_file", "a(lexsolid(p, 0, 0, 1)@", "a", r"end of file"),
    ("no_arguments", "a(lexsolid(p, 0, 0, 1)).\n@b.\n" + SQUARE, "b", r"needs arguments"),
    ("empty_arguments", "a(lexsolid(p, 0, 0, 1)).\n@b().\n" + SQUARE, "b", r"needs arguments"),
    ("undefined_name", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE.replace("l4]", "@l5]"), "p", r"undefined name 'l5'"),
    ("undefined_solid", "a(union(b, @nothing)).\nb(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "a",
     r"undefined name 'nothing'"),
    ("duplicate_name", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE + "@l4(start(0, 1, 0), end(0, 0, 0)).\n", "l4",
     r"'l4' is defined twice \(first on line 6\)"),
    ("duplicate_part", "a(lexsolid(p, 0, 0, 1)).\n@a(lexsolid(p, 0, 0, 2)).\n" + SQUARE, "a", r"defined twice"),
    ("cycle_self", "a(union(@a, c)).\nc(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "a", r"reference cycle: a -> a"),
    ("cycle_2", "a(union(b, c)).\nb(difference(@a, c)).\nc(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "b",
     r"reference cycle: a -> b -> a"),
    ("cycle_4", "a(union(b, c)).\nb(difference(d, c)).\nd(intersection(c, e)).\ne(union(c, @a)).\n"
                "c(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "e", r"reference cycle: a -> b -> d -> e -> a"),
    ("cycle_curve", "x(lexsolid(k, 0, 0, 1)).\nk(composite([l1, @k])).\n" + SQUARE, "k",
     r"reference cycle through curve 'k'"),
    ("open_polygon", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE.replace("p(polygon", "p(@polygon").replace(
        "l4(start(0, 1, 0), end(0, 0, 0))", "l4(start(0, 1, 0), end(0, 0.5, 0))"), "p", r"polygon is open"),
    ("non_planar_polygon", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE.replace("p(polygon", "p(@polygon").replace(
        "end(0, 1, 0)).", "end(0, 1, 0.5)).").replace("l4(start(0, 1, 0)", "l4(start(0, 1, 0.5)"),
     "p", r"polygon is not planar"),
    ("self_intersecting_polygon", "a(lexsolid(@polygon([line(start(0, 0, 0), end(3, 0, 0)), "
     "line(start(3, 0, 0), end(0, 1, 0)), line(start(0, 1, 0), end(1, 1, 0)), "
     "line(start(1, 1, 0), end(0, 0, 0))]), 0, 0, 1)).", "a", r"polygon intersects itself"),
    ("figure_eight_polygon", "a(lexsolid(@polygon([line(start(0, 0, 0), end(1, 0, 0)), "
     "line(start(1, 0, 0), end(0, 1, 0)), line(start(0, 1, 0), end(1, 1, 0)), "
     "line(start(1, 1, 0), end(0, 0, 0))]), 0, 0, 1)).", "a", r"polygon intersects itself"),
    ("collinear_polygon", "a(lexsolid(@polygon([line(start(0, 0, 0), end(1, 0, 0)), "
     "line(start(1, 0, 0), end(2, 0, 0)), line(start(2, 0, 0), end(0, 0, 0))]), 0, 0, 1)).", "a",
     r"no area"),
    ("two_line_polygon", "a(lexsolid(@polygon([l1, l2]), 0, 0, 1)).\n" + SQUARE, "a", r"at least 3 lines"),
    ("zero_length_line", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE + "@l5(start(1, 1, 1), end(1, 1, 1)).\n", "l5",
     r"line has zero length"),
    ("zero_length_inline_line", "a(lexsolid(polygon([@line(start(0, 0, 0), end(0, 0, 0)), l1, l2]), 0, 0, 1)).\n"
     + SQUARE, "a", r"line has zero length"),
    ("zero_extrusion", "a(@lexsolid(p, 0, 0, 0)).\n" + SQUARE, "a", r"extrusion vector has zero length"),
    ("extrusion_in_plane", "a(lexsolid(p, @1, 1, 0)).\n" + SQUARE, "a", r"extrusion vector lies in the curve's plane"),
    ("curve_as_solid", "b(union(a, @p)).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "b",
     r"'p' is a curve where a solid is expected \(defined on line 3\)"),
    ("inline_curve_as_solid", "b(union(a, @circarc(center(0, 0, 0), radius(1)))).\na(lexsolid(p, 0, 0, 1)).\n"
     + SQUARE, "b", r"a curve \(circarc\) where a solid is expected"),
    ("line_as_solid", "b(union(a, @l1)).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "b",
     r"'l1' is a line where a solid is expected"),
    ("solid_as_curve", "b(lexsolid(@a, 0, 0, 1)).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "b",
     r"'a' is a solid where a curve is expected"),
    ("inline_solid_as_curve", "b(lexsolid(@union(a, a), 0, 0, 1)).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "b",
     r"a solid \(union\) where a curve is expected"),
    ("line_as_curve", "b(lexsolid(@l1, 0, 0, 1)).\n" + SQUARE, "b", r"'l1' is a line, not a closed curve"),
    ("curve_as_line", "a(revsolid(@p, p, 0, 0)).\n" + SQUARE, "a", r"'p' is not a line"),
    ("solid_in_polygon", "a(lexsolid(p, 0, 0, 1)).\np(polygon([l1, l2, l3, @a])).\n" + SQUARE.split("\n", 1)[1],
     "p", r"'a' is not a line"),
    ("number_with_d_exponent", "a(lexsolid(p, 0, 0, @1.0D0)).\n" + SQUARE, "a", r"bad number '1\.0D0'"),
    ("number_run_into_name", "a(lexsolid(p, 0, 0, @1.5x)).\n" + SQUARE, "a", r"bad number '1\.5x'"),
    ("nan", "a(lexsolid(p, 0, 0, @nan)).\n" + SQUARE, "a", r"'nan' is not a number"),
    ("inf", "a(lexsolid(p, 0, 0, @inf)).\n" + SQUARE, "a", r"'inf' is not a number"),
    ("nan_in_a_vector", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(center(0, @nan, 0), radius(1))).", "k",
     r"'nan' is not a number"),
    ("number_out_of_range", "a(lexsolid(p, 0, 0, @1e999)).\n" + SQUARE, "a", r"'1e999' is out of range"),
    ("double_minus", "a(lexsolid(p, 0, 0, -@-1)).\n" + SQUARE, "a", r"expected a number after '-'"),
    ("lexsolid_arity", "a(@lexsolid(p, 1, 2)).\n" + SQUARE, "a", r"lexsolid takes 4 arguments .*got 3"),
    ("revsolid_arity", "a(@revsolid(l1, p, 0)).\n" + SQUARE, "a", r"revsolid takes 4 arguments .*got 3"),
    ("union_arity", "a(@union(b, b, b)).\nb(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "a", r"union takes 2 operands, got 3"),
    ("vector_arity", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(@center(0, 0), radius(1))).", "k",
     r"center takes 3 numbers, got 2"),
    ("fields_out_of_order", "a(lexsolid(k, 0, 0, 1)).\nk(@circarc(radius(1), center(0, 0, 0))).", "k",
     r"fields go in the order center, radius"),
    ("unknown_field", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(center(0, 0, 0), @diameter(2))).", "k",
     r"takes center\(\.\.\.\), radius\(\.\.\.\), normal\(\.\.\.\); got diameter"),
    ("unknown_solid", "a(@box(1, 2, 3)).", "a", r"expected a solid"),
    ("unknown_unit", "units(@furlong).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "units", r"unknown unit 'furlong'"),
    ("duplicate_units", "units(mm).\n@units(mm).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "units",
     r"second units fact \(the first is on line 1\)"),
    ("duplicate_partlist", "partlist([a]).\n@partlist([a]).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "partlist",
     r"second partlist \(the first is on line 1\)"),
    ("partlist_undefined", "partlist([a, @zz]).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "partlist",
     r"partlist names 'zz', which is not defined"),
    ("partlist_curve", "partlist([a, @p]).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "partlist", r"not a solid"),
    ("partlist_twice", "partlist([a, @a]).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "partlist", r"'a' twice"),
    ("partlist_number", "partlist([a, @1]).\na(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "partlist", r"part names"),
    ("conic_coefficients_not_parabola", "e(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(parabola), "
     "@coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0), start(1, 0, 0), end(-1, 0, 0))).", "k",
     r"do not describe a parabola"),
    ("conic_coefficients_not_ellipse", "e(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(ellipse), "
     "@coefficients(1, 0, -1, 0, 0, -1), locus(0, 0, 0))).", "k", r"do not describe an ellipse"),
    ("conic_coefficients_not_hyperbola", "e(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(hyperbola), "
     "@coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0), start(1, 0, 0), end(-1, 0, 0))).", "k",
     r"do not describe a hyperbola"),
    ("conic_empty_ellipse", "e(lexsolid(k, 0, 0, 1)).\nk(conicarc(type(ellipse), "
     "@coefficients(1, 0, 1, 0, 0, 1), locus(0, 0, 0))).", "k", r"empty or degenerate"),
    ("conic_unknown_type", "e(lexsolid(k, 0, 0, 1)).\nk(conicarc(@type(circle), "
     "coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0))).", "k", r"one of ellipse, parabola, hyperbola"),
    ("conic_end_off_the_curve", "e(lexsolid(k, 0, 0, 1)).\nk(@conicarc(type(parabola), "
     "coefficients(1, 0, 0, 0, 1, -1), locus(0, 0, 0), normal(0, 0, 1), start(-1, 0, 0), end(1, 0.5, 0))).",
     "k", r"end point is not on the parabola"),
    ("conic_end_off_the_curve_in_context", "e(lexsolid(k, 0, 0, 1)).\nk(@conicarc(type(ellipse), "
     "coefficients(0.25, 0, 1, 0, 0, -1), locus(0, 0, 0), start(2, 0, 0), end(0, 2, 0))).", "k",
     r"end point is not on the ellipse \(in the plane that 'e' on line 1 gives it\)"),
    ("composite_arc_off_in_context", "e(lexsolid(k, 0, 0, 1)).\nk(composite([arc, l1])).\n"
     "arc(@conicarc(type(ellipse), coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 1), start(1, 0, 0), "
     "end(-1, 0, 0))).\nl1(start(-1, 0, 0), end(1, 0, 0)).", "arc", r"not in the conic's plane"),
    ("hyperbola_branches", "e(lexsolid(k, 0, 0, 1)).\nk(@conicarc(type(hyperbola), coefficients(1, 0, -1, 0, 0, -1), "
     "locus(0, 0, 0), start(1, 0, 0), end(-1, 0, 0))).", "k", r"different branches"),
    ("parabola_without_ends", "e(lexsolid(k, 0, 0, 1)).\nk(@conicarc(type(parabola), "
     "coefficients(1, 0, 0, 0, 1, -1), locus(0, 0, 0))).", "k", r"a parabola needs start\(\.\.\.\) and end"),
    ("conic_start_without_end", "e(lexsolid(k, 0, 0, 1)).\nk(@conicarc(type(ellipse), "
     "coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0), start(1, 0, 0))).", "k", r"needs both start"),
    ("composite_full_ellipse", "e(lexsolid(composite([l1, @full]), 0, 0, 1)).\n"
     "full(conicarc(type(ellipse), coefficients(1, 0, 1, 0, 0, -1), locus(0, 0, 0))).\n" + SQUARE, "e",
     r"composite curve holds lines and conic arcs"),
    ("composite_self_intersecting", "e(lexsolid(k, 0, 0, 1)).\nk(@composite([line(start(0, 0, 0), end(3, 0, 0)), "
     "line(start(3, 0, 0), end(0, 1, 0)), line(start(0, 1, 0), end(1, 1, 0)), "
     "line(start(1, 1, 0), end(0, 0, 0))])).", "k", r"composite curve intersects itself"),
    ("composite_open", "e(lexsolid(@composite([l1, l2]), 0, 0, 1)).\n" + SQUARE, "e", r"composite curve is open"),
    ("revsolid_crosses_axis", "r(@revsolid(ax, k, 0, 0)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
     "k(circarc(center(0.2, 0, 0), radius(0.5))).", "r", r"crosses its axis"),
    ("revsolid_not_coplanar", "r(@revsolid(ax, p, 0, 0)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
     + SQUARE.replace(", 0)", ", 5)"), "r", r"plane does not contain the axis"),
    ("revsolid_circle_normal_along_axis", "r(@revsolid(ax, k, 0, 0)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
     "k(circarc(center(2, 0, 0), radius(0.5), normal(0, 0, 1))).", "r", r"plane does not contain the axis"),
    ("revsolid_curve_on_axis", "r(@revsolid(ax, k, 0, 0)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
     "k(circarc(center(0, 0, 5), radius(0.5))).", "r", r"lies on its axis"),
    ("revsolid_over_a_turn", "r(@revsolid(ax, k, 0, 7)).\nax(start(0, 0, 0), end(0, 0, 1)).\n"
     "k(circarc(center(2, 0, 0), radius(0.5))).", "r", r"more than a full revolution"),
    ("negative_radius", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(center(0, 0, 0), @radius(-1))).", "k",
     r"radius must be positive, got -1\.0"),
    ("zero_radius", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(center(0, 0, 0), @radius(0))).", "k",
     r"radius must be positive"),
    ("zero_normal", "a(lexsolid(k, 0, 0, 1)).\nk(circarc(center(0, 0, 0), radius(1), @normal(0, 0, 0))).", "k",
     r"normal has zero length"),
    ("negative_cylinder_height", "a(cylinder(@height(-2), radius(1), center(0, 0, 0), axis(0, 0, 1))).", "a",
     r"height must be positive"),
    ("torus_minor_too_big", "a(@torus(major(1), minor(1), center(0, 0, 0), axis(0, 0, 1))).", "a",
     r"minor radius must be smaller"),
    ("cone_top_too_big", "a(cone(height(1), radius(1), @topradius(2), center(0, 0, 0), axis(0, 0, 1))).", "a",
     r"topradius must be between 0 and radius"),
    ("block_negative_size", "a(block(@size(1, -2, 3), corner(0, 0, 0), xaxis(1, 0, 0), zaxis(0, 0, 1))).", "a",
     r"block sizes must be positive"),
    ("block_parallel_axes", "a(block(size(1, 2, 3), corner(0, 0, 0), @xaxis(1, 0, 0), zaxis(2, 0, 0))).", "a",
     r"xaxis and zaxis are parallel"),
    ("reserved_solid_name", "@union(lexsolid(p, 0, 0, 1)).\n" + SQUARE, "union", r"'union' is a reserved word"),
    ("reserved_line_name", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE + "@line(start(0, 0, 0), end(1, 0, 0)).", "line",
     r"'line' is a reserved word"),
    ("line_fact_malformed", "a(lexsolid(p, 0, 0, 1)).\n" + SQUARE + "l5(@start(0, 0, 0)).", "l5",
     r"a line is name\(start\(x, y, z\), end\(x, y, z\)\)"),
    ("attribute_nested", "a(lexsolid(p, 0, 0, 1), attributes([tool(@socket(10))])).\n" + SQUARE, "a",
     r"arguments are names or numbers"),
    ("attributes_twice", "a(lexsolid(p, 0, 0, 1), attributes([x]), @attributes([y])).\n" + SQUARE, "a",
     r"attributes\(\.\.\.\) given twice"),
    ("extra_after_solid", "a(lexsolid(p, 0, 0, 1), @color(red)).\n" + SQUARE, "a",
     r"may hold envelope\(\.\.\.\) and attributes"),
    ("not_a_fact", "a(lexsolid(p, 0, 0, 1)).\n@(b).\n" + SQUARE, None, r"expected the name of a fact"),
    ("no_parts", "% only lines here\n" + SQUARE.split("\n", 1)[1], None, r"no parts"),
    ("empty_file", "", None, r"no parts"),
    ("unused_curve_still_checked", "a(lexsolid(p, 0, 0, 1)).\nk(circarc(center(0, 0, 0), @radius(-1))).\n" + SQUARE,
     "k", r"radius must be positive"),
]


def _where(text: str) -> tuple[str, int | None, int | None]:
    """The text without its "@" marker, and the marker's line and column (1-based)."""
    i = text.find("@")
    if i < 0:
        return text, None, None
    before = text[:i]
    return text[:i] + text[i + 1:], before.count("\n") + 1, i - (before.rfind("\n") + 1) + 1


def test_bad_cases_are_many_and_distinct():
    assert len(BAD) >= 20
    assert len({c[0] for c in BAD}) == len(BAD)
    assert len({_where(c[1])[0] for c in BAD}) == len(BAD)


@pytest.mark.parametrize("case_id,text,entity,pattern", BAD, ids=[c[0] for c in BAD])
def test_bad_input_gives_one_scene_error_at_the_right_place(case_id, text, entity, pattern):
    source, line, col = _where(text)
    with pytest.raises(SceneError) as info:
        kr.loads(source, path="bad.sp")
    e = info.value
    assert type(e) is SceneError
    assert re.search(pattern, e.message), e.message
    assert (e.path, e.line, e.column, e.entity) == ("bad.sp", line, col, entity), str(e)
    # the one-line form names the file, the line, the column and the fact
    prefix = "bad.sp" + (f":{line}:{col}" if line else "") + (f" '{entity}'" if entity else "")
    assert str(e).startswith(prefix + ": "), str(e)


def test_read_errors_name_the_file(tmp_path):
    p = tmp_path / "broken.sp"
    p.write_text("a(lexsolid(p, 0, 0, 1)).\n" + SQUARE.replace("l4]", "l9]"))
    with pytest.raises(SceneError) as info:
        kr.read(p)
    assert (info.value.path, info.value.line, info.value.entity) == (str(p), 2, "p")
    with pytest.raises(SceneError) as info:
        sp.load(p)
    assert info.value.path == str(p)
    p.write_bytes(b"a(lexsolid(p, 0, 0, 1)).\n% caf\xe9\n")
    with pytest.raises(SceneError, match="not UTF-8") as info:
        kr.read(p)
    assert (info.value.line, info.value.column) == (2, 6)
    with pytest.raises(SceneError, match="cannot read"):
        kr.read(tmp_path / "missing.sp")


# ------------------------------------------------------------------------------ random text, mutations


_CORPUS = [p.read_text() for p in ALL_FILES] + list(KIND_TEXTS.values())
_TOKEN = re.compile(r"\s+|%[^\n]*|[a-z][A-Za-z0-9_]*|[0-9.]+(?:[eE][+-]?[0-9]+)?|.", re.S)
_SP_CHARS = "abcdeklnoprstuxyz_0123456789.,()[]-+%eE \n\tLD#'\"é\x00"


def _only_scene_errors(text: str) -> None:
    try:
        kr.loads(text, path="fuzz.sp")
    except SceneError as e:
        assert e.path == "fuzz.sp" and e.message
        assert e.line is None or (1 <= e.line <= text.count("\n") + 1)


@st.composite
def _mutated(draw):
    text = draw(st.sampled_from(_CORPUS))
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["char", "line", "token"]))
        if kind == "char":
            units = list(text)
        elif kind == "line":
            units = text.split("\n")
        else:
            units = _TOKEN.findall(text)
        if not units:
            break
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "insert"]))
        i = draw(st.integers(0, len(units) - 1))
        j = draw(st.integers(0, len(units) - 1))
        if op == "delete":
            del units[i]
        elif op == "duplicate":
            units.insert(i, units[j])
        elif op == "swap":
            units[i], units[j] = units[j], units[i]
        else:
            units.insert(i, draw(st.sampled_from(list(_SP_CHARS) + ["nan", "1e999", "-(", "union(", "."])))
        text = ("\n" if kind == "line" else "").join(units)
    return text


@settings(max_examples=400, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(_mutated())
def test_mutated_files_give_only_scene_errors(text):
    _only_scene_errors(text)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.text(alphabet=_SP_CHARS, max_size=300) | st.text(max_size=100))
def test_random_text_gives_only_scene_errors(text):
    _only_scene_errors(text)


# ----------------------------------------------------------------------------------------- deep inputs

DEPTH = MAX_CSG_DEPTH
"""The deepest Boolean tree sp reads (10,000): these load; one level more is an error."""
HOSTILE = 100_000
BOX_FACTS = "b(lexsolid(p, 0, 0, 1)).\n" + SQUARE


def test_deep_inline_boolean_tree_loads_and_round_trips():
    """A union as deep as sp reads, written inline: read, written (one fact per level) and read back
    without the recursion limit; writing again gives the same bytes."""
    text = "a(" + "union(" * DEPTH + "b" + ", b)" * DEPTH + ").\n" + BOX_FACTS
    asm = kr.loads(text)
    node, depth = asm.parts[0].solid, 0
    while isinstance(node, m.Union):
        node, depth = node.a, depth + 1
    assert depth == DEPTH and node.name == "b"
    out = kr.dumps(asm)
    assert out.count("union(") == DEPTH and out.count("\n") == DEPTH + 7
    assert kr.dumps(kr.loads(out)) == out


@pytest.mark.parametrize("depth", [DEPTH + 1, HOSTILE])
@pytest.mark.parametrize("shape", ["left", "right"])
def test_an_inline_tree_deeper_than_the_limit_is_refused_where_it_gets_too_deep(depth, shape):
    if shape == "left":
        text = "a(" + "union(" * depth + "b" + ", b)" * depth + ").\n" + BOX_FACTS
    else:
        text = "a(" + "union(b, " * depth + "b" + ")" * depth + ").\n" + BOX_FACTS
    if depth == HOSTILE:  # refused before parsing, at the first bracket beyond the limit
        with pytest.raises(SceneError, match=f"terms nested more than {kr.MAX_TERM_DEPTH} deep") as info:
            kr.loads(text, path="deep.sp")
        opener = len("union(") if shape == "left" else len("union(b, ")
        column = len("a(") + opener * (kr.MAX_TERM_DEPTH - 1) + len("union(")  # that union's "("
    else:  # parsed, and refused at the union that is one level too deep: the outermost one
        with pytest.raises(SceneError, match=f"Boolean operations nest more than {MAX_CSG_DEPTH} deep"
                           ) as info:
            kr.loads(text, path="deep.sp")
        column = len("a(") + 1
    assert (info.value.path, info.value.line, info.value.column) == ("deep.sp", 1, column)


def test_deep_chain_of_facts_loads():
    """As many facts as the deepest tree sp reads, each the union of the one before and a box."""
    facts = ["s0(union(b, b))."] + [f"s{i}(union(s{i - 1}, b))." for i in range(1, DEPTH)]
    text = f"partlist([s{DEPTH - 1}]).\n" + "\n".join(facts) + "\n" + BOX_FACTS
    asm = kr.loads(text)
    assert asm.names == (f"s{DEPTH - 1}",)
    node = asm.parts[0].solid
    for i in range(DEPTH - 1, -1, -1):
        assert isinstance(node, m.Union) and node.name == f"s{i}"
        node = node.a
    assert kr.dumps(asm).count("union(") == DEPTH


@pytest.mark.parametrize("n", [DEPTH + 1, HOSTILE])
def test_a_chain_of_facts_deeper_than_the_limit_is_refused_at_the_fact_that_exceeds_it(n):
    facts = ["s0(union(b, b))."] + [f"s{i}(union(s{i - 1}, b))." for i in range(1, n)]
    text = f"partlist([s{n - 1}]).\n" + "\n".join(facts) + "\n" + BOX_FACTS
    with pytest.raises(SceneError, match=f"nest more than {MAX_CSG_DEPTH} deep") as info:
        kr.loads(text, path="chain.sp")
    # s{DEPTH} is the first union DEPTH + 1 deep; it is on line DEPTH + 2 (after the partlist)
    assert (info.value.path, info.value.line, info.value.entity) == ("chain.sp", DEPTH + 2, f"s{DEPTH}")


def _many_boxes(k: int) -> tuple[str, int]:
    """``k`` distinct boxes united in a balanced tree of facts (about log2(k) deep), and the line
    of the top union (the part)."""
    boxes = [f"x{i}(block(size(1, 1, 1), corner({i}, 0, 0), xaxis(1, 0, 0), zaxis(0, 0, 1)))." for i in range(k)]
    level, facts = [f"x{i}" for i in range(k)], []
    while len(level) > 1:
        nxt = []
        for a, b in zip(level[::2], level[1::2]):
            facts.append(f"u{len(facts)}(union({a}, {b})).")
            nxt.append(f"u{len(facts) - 1}")
        level = nxt + ([level[-1]] if len(level) % 2 else [])
    return f"partlist([{level[0]}]).\n" + "\n".join(facts + boxes) + "\n", 1 + len(facts)


def test_a_part_of_more_primitives_than_the_limit_is_refused():
    """A shallow tree of MAX_CSG_PRIMITIVES + 1 distinct boxes: too many; one fewer reads."""
    k = MAX_CSG_PRIMITIVES + 1
    text, line = _many_boxes(k)
    with pytest.raises(SceneError, match=f"has {k} primitives; sp reads up to {MAX_CSG_PRIMITIVES}") as info:
        kr.loads(text, path="many.sp")
    assert (info.value.path, info.value.line) == ("many.sp", line)
    text, _ = _many_boxes(k - 1)
    assert len(m.primitives(kr.loads(text).parts[0].solid)) == k - 1


def test_shared_subtrees_are_read_and_written_once():
    """Each of 10,000 facts uses the one before twice: 2^10000 paths, 10,000 nodes. Reading and
    writing take time in the nodes, not the paths (or this would never end)."""
    n = DEPTH
    facts = ["s0(union(b, b))."] + [f"s{i}(union(s{i - 1}, s{i - 1}))." for i in range(1, n)]
    text = f"partlist([s{n - 1}]).\n" + "\n".join(facts) + "\n" + BOX_FACTS
    asm = kr.loads(text)
    top = asm.parts[0].solid
    assert top.a is top.b and top.a.a is top.a.b
    out = kr.dumps(asm)
    assert out.count("union(") == n and kr.dumps(kr.loads(out)) == out


def test_deep_reference_cycle_is_an_error():
    n = 20_000
    facts = [f"s{i}(union(s{i + 1}, b))." for i in range(n - 1)] + [f"s{n - 1}(union(s0, b))."]
    with pytest.raises(SceneError, match=r"reference cycle: s0 -> s1 -> .* \(19991 more\) .* -> s0$") as info:
        kr.loads("\n".join(facts) + "\n" + BOX_FACTS)
    assert (info.value.line, info.value.column, info.value.entity) == (n, len(f"s{n - 1}(union(") + 1, f"s{n - 1}")


@pytest.mark.parametrize("opener,closer", [("f(", ")"), ("[", "]"), ("-(", ")")])
def test_deep_nonsense_gives_a_scene_error(opener, closer):
    """Deep nesting that is no solid: a SceneError, not a RecursionError."""
    text = "a(" + opener * HOSTILE + "1" + closer * HOSTILE + ").\n"
    with pytest.raises(SceneError):
        kr.loads(text)


def test_deep_malformed_tree_is_an_error():
    """A union as deep as sp reads whose outer unions lack their second operand."""
    with pytest.raises(SceneError, match="union takes 2 operands, got 1"):
        kr.loads("a(" + "union(" * DEPTH + "b, b" + ")" * DEPTH + ").\n" + BOX_FACTS)


@pytest.mark.parametrize("depth", [600, DEPTH])
def test_deep_trees_compare_and_hash(depth):
    """Equal trees deeper than the recursion limit compare equal and hash alike (a plate with 600
    holes written as the seed writes base_1: a chain of differences)."""
    text = "a(" + "difference(" * depth + "b" + ", b)" * depth + ").\n" + BOX_FACTS
    one, two = kr.loads(text), kr.loads(text)
    assert one == two
    assert hash(one.parts[0].solid) == hash(two.parts[0].solid)
    other = kr.loads(text.replace("b(lexsolid(p, 0, 0, 1))", "b(lexsolid(p, 0, 0, 2))"))
    assert one != other


def test_shared_subtrees_compare_and_hash_once_per_node(monkeypatch):
    """2^14 paths through 14 shared unions: equality and hashing visit each node once (counted
    where they read a node's fields), not once per path."""
    n = 14
    facts = ["s0(union(b, b))."] + [f"s{i}(union(s{i - 1}, s{i - 1}))." for i in range(1, n)]
    text = f"partlist([s{n - 1}]).\n" + "\n".join(facts) + "\n" + BOX_FACTS
    one, two = kr.loads(text), kr.loads(text)
    calls = [0]
    real = m._compared

    def counting(v):
        calls[0] += 1
        return real(v)

    monkeypatch.setattr(m, "_compared", counting)
    assert one == two
    nodes = n + 10  # the unions and the box's own few nodes (lexsolid, polygon, lines): not 2^14 paths
    assert 0 < calls[0] <= 2 * nodes
    calls[0] = 0
    hash(one.parts[0].solid)
    assert 0 < calls[0] <= 2 * nodes  # each node read twice: on the way down and when it is hashed


def test_revsolid_of_a_half_disc_is_a_ball():
    """A half disc (a half circle, written as an ellipse arc, and its diameter on the axis) revolved
    a full turn is a ball of radius 2."""
    text = ("ball(revsolid(ax, k, 0.0, 0.0)).\nax(start(0, 0, -3), end(0, 0, 3)).\n"
            "k(composite([arc, diameter])).\n"
            "arc(conicarc(type(ellipse), coefficients(1, 0, 1, 0, 0, -4), locus(0, 0, 0), normal(0, 1, 0), "
            "start(0, 0, 2), end(0, 0, -2))).\n"
            "diameter(start(0, 0, -2), end(0, 0, 2)).\n")
    asm = kr.loads(text)
    _round_trip(asm)
    from sp import mesh
    tm = mesh.part_mesh(asm.parts[0])
    assert tm.is_watertight
    assert tm.volume == pytest.approx(4 / 3 * math.pi * 8, rel=5e-3)
