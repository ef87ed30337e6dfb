"""IGES reading and writing (sp.formats.iges): the file layout, every entity of the CSG subset on a
small hand-computed file (tests/data/iges/), units, errors, the writer, .sp -> .igs -> .sp round
trips, the real files in ../shared/data/iges/ and a property test that mutates valid files."""

from __future__ import annotations

import importlib.util
import logging
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sp import model as m
from sp.errors import IgesError, SceneError
from sp.formats import iges
from sp.formats.iges import layout

DATA = Path(__file__).parent / "data" / "iges"
REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data" / "iges"
SCENES = REPO / "scenes"


def need_shared():
    """The real IGES files of ``../shared/data/iges``: skip only where ``../shared`` is absent."""
    from conftest import shared_file
    shared_file("data", "iges")


def kr():
    from sp.formats import kr as _kr  # written by another module's owner; the tests need it
    return _kr


def assert_close(a, b, tol=1e-12):
    """Two model values equal up to ``tol`` in every number (for scaled geometry: a scale that
    is not a power of two rounds)."""
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        assert type(x) is type(y), (x, y)
        if isinstance(x, np.ndarray) or isinstance(x, float):
            assert np.allclose(x, y, rtol=tol, atol=tol), (x, y)
        elif isinstance(x, (tuple, list)):
            assert len(x) == len(y), (x, y)
            stack.extend(zip(x, y))
        elif hasattr(x, "__dataclass_fields__"):
            for k, f in x.__dataclass_fields__.items():
                if f.compare:
                    stack.append((getattr(x, k), getattr(y, k)))
        else:
            assert x == y, (x, y)


def part(asm_or_contents, name):
    for p in asm_or_contents.parts:
        if p.name == name:
            return p
    raise KeyError(name)


# ------------------------------------------------------------------------- a tiny file builder


def build(records, *, units=(2, "MM"), scale="1.0", pd=",", rd=";", delims=None, start=True,
          terminate=True) -> str:
    """A fixed-format IGES text from hand-written records ``(type, "params", {form, transform,
    status, label})`` (parameters joined with ``pd``, without the type and the record delimiter)."""
    if delims is None:
        delims = [f"1H{pd}", f"1H{rd}"]
    fields = delims + ["4Htest", "8Htest.igs", "4Htest", "3H1.0", "32", "38", "6", "308", "15",
                       "4Htest", scale, str(units[0]), f"{len(units[1])}H{units[1]}", "1", "1.0",
                       "15H20240101.120000", "1.0E-6", "100.0", "2Hsp", "2Hsp", "11", "0",
                       "15H20240101.120000"]
    g = _wrap([f + pd for f in fields[:-1]] + [fields[-1] + rd], 72)
    out = [f"{'test':<72}S{1:>7}"] if start else []
    out += [f"{t:<72}G{k:>7}" for k, t in enumerate(g, 1)]
    d, p = [], []
    for i, r in enumerate(records):
        t, params = r[0], r[1]
        o = r[2] if len(r) > 2 else {}
        de = 2 * i + 1
        if o.get("raw"):         # cut the record into exact 64-column slices (strings span lines)
            full = f"{t}{pd}{params}{rd}"
            rec = [full[k:k + 64] for k in range(0, len(full), 64)]
        else:
            toks = [str(t)] + (params.split(pd) if params else [])
            rec = _wrap([x + pd for x in toks[:-1]] + [toks[-1] + rd], 64)
        ptr = len(p) + 1
        for ln in rec:
            p.append(f"{ln:<64}{de:>8}P{len(p) + 1:>7}")
        d.append(f"{t:>8}{ptr:>8}{0:>8}{0:>8}{0:>8}{0:>8}{o.get('transform', 0):>8}{0:>8}"
                 f"{o.get('status', '00000000'):>8}D{de:>7}")
        d.append(f"{t:>8}{0:>8}{0:>8}{len(rec):>8}{o.get('form', 0):>8}{'':>8}{'':>8}"
                 f"{o.get('label', ''):>8}{0:>8}D{de + 1:>7}")
    out += d + p
    if terminate:
        out.append(f"S{1 if start else 0:>7}G{len(g):>7}D{len(d):>7}P{len(p):>7}{'':40}T{1:>7}")
    return "\n".join(out) + "\n"


def _wrap(pieces, width):
    lines, cur = [], ""
    for piece in pieces:
        if len(cur) + len(piece) > width and cur:
            lines.append(cur)
            cur = ""
        cur += piece
    lines.append(cur)
    return lines


SPHERE = [(158, "2.,1.,2.,3.", {"label": "BALL"})]


# ------------------------------------------------------------------------------------- layout


def test_tokenize_hollerith_with_delimiters_and_defaults():
    rec = layout.tokenize("406,2,6H,;,;,;,,1.5D0, 7HA  B;C ;junk after", ",", ";")
    assert rec.terminated
    assert rec.tokens == ("406", "2", ",;,;,;", "", "1.5D0", "A  B;C ")
    assert isinstance(rec.tokens[2], layout.Hollerith) and not isinstance(rec.tokens[1], layout.Hollerith)


def test_real_and_integer_numbers():
    for text, v in [("1.", 1.0), (".5", 0.5), ("-3.905D2", -390.5), ("1E0", 1.0), ("2.5d-1", 0.25),
                    ("+4", 4.0), ("1.430510000000000E-006", 1.43051e-6), ("0.1e+01", 1.0)]:
        assert layout.parse_real(text) == v
    for bad in ("nan", "inf", "1e999", "1 0", "1.2.3", "", "E5", "0x10"):
        assert layout.parse_real(bad) is None
    assert layout.parse_int("12") == 12 and layout.parse_int("2.") == 2 and layout.parse_int("2.5") is None


@pytest.mark.parametrize("delims,pd,rd", [
    (["", ""], ",", ";"),                 # ",," (both defaulted, as OpenCASCADE writes)
    (["1H,", "1H;"], ",", ";"),           # both given
    (["1H/", ""], "/", ";"),              # 1H/// : field 2 defaulted after a declared delimiter
    (["", "1H#"], ",", "#"),              # ,1H#, : field 1 defaulted
    (["1H/", "1H#"], "/", "#"),           # non-default delimiters
])
def test_global_delimiter_layouts(delims, pd, rd):
    recs = [(158, pd.join(["2.", "1.", "2.", "3."]), {"label": "BALL"})]
    text = build(recs, pd=pd, rd=rd, delims=delims)
    f = layout.parse(text)
    assert (f.header.param_delim, f.header.record_delim) == (pd, rd)
    assert f.header.units_flag == 2 and f.header.units_name == "MM"
    asm = iges.reads(text)
    assert asm.parts[0].solid == m.Sphere(2.0, (1.0, 2.0, 3.0)) and asm.units == "mm"


def test_line_endings_missing_sections_and_lower_case():
    text = build(SPHERE)
    want = iges.reads(text)
    lines = text.splitlines()
    variants = {
        "crlf": "\r\n".join(lines) + "\r\n",
        "cr": "\r".join(lines),
        "no line breaks": "".join(lines),
        "ctrl-z and blank lines": "\n".join(lines) + "\n\n   \n\x1a garbage",
        "blank lines inside": "\n".join(lines[:3] + ["", "   "] + lines[3:]),
        "no terminate": "\n".join(lines[:-1]),
        "no start": "\n".join(lines[1:]),
        "lower case": "\n".join(ln[:72] + ln[72].lower() + ln[73:] for ln in lines).replace("1H", "1h"),
        "short lines": "\n".join(ln[:73] + ln[73:].strip() for ln in lines),
        "leading zeros": "\n".join(ln[:73] + f"{int(ln[73:]):07d}" for ln in lines),
        "text after terminate": "\n".join(lines + ["not iges at all"]),
    }
    for name, v in variants.items():
        assert iges.reads(v) == want, name
        assert iges.reads(v.encode("latin-1")) == want, name


def test_continuation_over_lines_and_d_exponents():
    # a record spread over several P lines (a number per line), exponents D and d
    recs = [(154, "0.2D1,5.D-1,1.0d0,0.,0.,0.,0.,1.", {"label": "CYL"})]
    text = build(recs)
    lines = text.splitlines()
    p = [ln for ln in lines if ln[72] == "P"][0]
    toks = p[:64].split(",")
    many = [f"{(t + ',' if i < len(toks) - 1 else t):<64}{1:>8}P{i + 1:>7}" for i, t in enumerate(toks)]
    d = [ln for ln in lines if ln[72] == "D"]
    d[1] = d[1][:24] + f"{len(many):>8}" + d[1][32:]
    out = [ln for ln in lines if ln[72] in "SG"] + d + many + [
        f"S{1:>7}G{3:>7}D{2:>7}P{len(many):>7}{'':40}T{1:>7}"]
    asm = iges.reads("\n".join(out))
    assert asm.parts[0].solid == m.Cylinder(2.0, 0.5, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def test_hollerith_string_across_lines():
    name = "a rather long subfigure name, with commas; and semicolons, that runs over lines"
    recs = [(150, "1.,1.,1.", {"status": "00010000"}),
            (308, f"0,{len(name)}H{name},1,1", {"status": "00000200", "raw": True}),
            (408, "3,0.,0.,0.,1.")]
    text = build(recs)
    assert sum(1 for ln in text.splitlines() if ln[72] == "P" and ln[64:72].strip() == "3") > 1
    want = "a_rather_long_subfigure_name_with_commas_and_semicolons_that_runs_over_lines"
    assert iges.reads(text).names == (want,)


# ------------------------------------------------------------------------------ entity by entity


def test_100_circle_under_124_and_bare_arc():
    c = iges.read_entities(DATA / "arc_100.igs")
    # the 124 turns a quarter about x, then +5 in y: (1, 1, 2) -> (1, -2 + 5, 1); z -> -y
    assert c.curve(3) == m.Circle((1.0, 3.0, 1.0), 2.0, (0.0, -1.0, 0.0))
    # a 100 with start != end is an arc, counter-clockwise: an ellipse conic with A = C
    assert c.curve(5) == m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -1.0), (0.0, 0.0, 0.0),
                                 (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    assert c.parts == () and c.report.skipped == ()
    with pytest.raises(IgesError, match="no solids in the file: it holds 2 curve"):
        iges.read(DATA / "arc_100.igs")


def test_102_composite_profile_extruded():
    asm = iges.read(DATA / "composite_102.igs")
    assert asm.names == ("dshape",)
    want = m.LexSolid(m.Composite((
        m.Line((0.0, 0.0, 0.0), (2.0, 0.0, 0.0)),
        # a half circle from (2, 0) through (3, 1) to (2, 2); its plane is the extrusion's: no normal
        m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -1.0), (2.0, 1.0, 0.0), None, (2.0, 0.0, 0.0),
                (2.0, 2.0, 0.0)),
        m.Line((2.0, 2.0, 0.0), (0.0, 2.0, 0.0)),
        m.Line((0.0, 2.0, 0.0), (0.0, 0.0, 0.0)))), (0.0, 0.0, 3.0))
    assert asm.parts[0].solid == want


def test_104_conics():
    c = iges.read_entities(DATA / "conic_104.igs")
    # x^2 + 4 y^2 = 4 turned a quarter about z: 4 x^2 + y^2 = 4 at (10, 0, 0); (2, 0) -> (0, 2)
    assert c.curve(3) == m.Conic("ellipse", (4.0, 0.0, 1.0, 0.0, 0.0, -4.0), (10.0, 0.0, 0.0),
                                 (0.0, 0.0, 1.0), (10.0, 2.0, 0.0), (10.0, -2.0, 0.0))
    assert c.curve(5) == m.Conic("parabola", (1.0, 0.0, 0.0, 0.0, -1.0, 0.0), (0.0, 0.0, 1.0),
                                 (0.0, 0.0, 1.0), (-1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    hyper = m.Conic("hyperbola", (1.0, 0.0, -1.0, 0.0, 0.0, -1.0), (0.0, 0.0, 0.0), None,
                    (1.25, -0.75, 0.0), (1.25, 0.75, 0.0))
    assert part(c, "hyper").solid == m.LexSolid(hyper, (0.0, 0.0, 1.0))


def test_106_copious_data():
    c = iges.read_entities(DATA / "copious_106.igs")
    pts = [(0.0, 0.0, 0.0), (4.0, 0.0, 0.0), (4.0, 3.0, 0.0), (0.0, 3.0, 0.0)]
    square = m.Polygon(tuple(m.Line(a, b) for a, b in zip(pts, pts[1:] + pts[:1])))
    assert c.parts[0].solid == m.LexSolid(square, (0.0, 0.0, 2.0))
    tri = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    assert c.curve(5) == m.Polygon(tuple(m.Line(a, b) for a, b in zip(tri, tri[1:] + tri[:1])))
    assert c.curve(7) == m.Composite((m.Line((0.0, 0.0, 5.0), (1.0, 0.0, 5.0)),
                                      m.Line((1.0, 0.0, 5.0), (1.0, 1.0, 5.0))))
    (sk,) = c.report.skipped
    assert (sk.type, sk.de, sk.count) == (106, 9, 1) and "points" in sk.reason


def test_110_lines_seed_figure_1_block():
    asm, rep = iges.read_report(DATA / "line_110.igs")
    pts = [(1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 1.0, 0.0)]
    want = m.LexSolid(m.Polygon(tuple(m.Line(a, b) for a, b in zip(pts, pts[1:] + pts[:1]))),
                      (0.0, 0.0, 1.0))
    assert asm.names == ("block_1",) and asm.parts[0].solid == want and asm.units == "inch"
    assert [(s.type, s.de) for s in rep.skipped] == [(110, 13)] and "unbounded" in rep.skipped[0].reason


def test_124_chain_outer_times_inner():
    (p,) = iges.read(DATA / "chain_124.igs").parts
    # A: quarter turn about z then +1 x: (1, 0, 0) -> (1, 1, 0), axis x -> y;
    # B (A's own DE field 7): quarter turn about x then +10 z: (1, 1, 0) -> (1, 0, 11), y -> z
    assert p.name == "cylinder_5"
    assert p.solid == m.Cylinder(2.0, 0.5, (1.0, 0.0, 11.0), (0.0, 0.0, 1.0))


def test_162_both_forms():
    asm = iges.read(DATA / "revolution_162.igs")
    drum, ring = asm.parts
    # form 0: the open line (1,0,0)-(1,0,2) is closed to the z axis
    pts = [(1.0, 0.0, 0.0), (1.0, 0.0, 2.0), (0.0, 0.0, 2.0), (0.0, 0.0, 0.0)]
    poly = m.Polygon(tuple(m.Line(a, b) for a, b in zip(pts, pts[1:] + pts[:1])))
    axis_z = m.Line((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    assert drum.name == "drum" and drum.solid == m.RevSolid(axis_z, poly, 0.0, 0.0)
    # form 1: the closed circle revolved a quarter turn (fraction 0.25) about y; its plane holds
    # the axis, but its normal (+z) is opposite to the implied one (y x (3, 0, 0) = -z): explicit
    axis_y = m.Line((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    assert ring.name == "ring"
    assert ring.solid == m.RevSolid(axis_y, m.Circle((3.0, 0.0, 0.0), 1.0, (0.0, 0.0, 1.0)), 0.0, math.pi / 2)


def test_164_direction_is_normalised_and_scaled_by_length():
    recs = [(100, "0.,0.,0.,1.,0.,1.,0.", {"status": "00010000"}),
            (164, "1,3.,0.,0.,2.", {"label": "ROD"})]
    (p,) = iges.reads(build(recs)).parts
    assert p.solid == m.LexSolid(m.Circle((0.0, 0.0, 0.0), 1.0), (0.0, 0.0, 3.0))


def test_180_all_three_operators_and_nested_tree():
    (p,) = iges.read(DATA / "tree_180.igs").parts
    A = m.Block((2.0, 2.0, 2.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    B = m.Sphere(1.0, (2.0, 2.0, 2.0))
    C = m.Cylinder(4.0, 1.5, (1.0, 1.0, -1.0), (0.0, 0.0, 1.0))
    D = m.Cylinder(5.0, 0.25, (1.0, 1.0, -1.0), (0.0, 0.0, 1.0))
    cone = m.ConeFrustum(1.0, 0.5, 0.0, (1.0, 1.0, 2.0), (0.0, 0.0, 1.0))
    # 7,-A,-B,1,-C,2,-D,3 is ((A u B) n C) - D; the top tree unites it with the cone
    assert p.name == "top"
    assert p.solid == m.Union(m.Difference(m.Intersection(m.Union(A, B), C), D), cone)
    assert isinstance(p.solid.a, m.Difference) and isinstance(p.solid.a.a, m.Intersection)


def test_184_items_are_parts_placed_by_their_matrices():
    asm = iges.read(DATA / "assembly_184.igs")
    assert asm.names == ("ball", "box")
    assert asm.parts[0].solid == m.Sphere(1.0, (5.0, 0.0, 0.0))
    assert asm.parts[1].solid == m.Block((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def test_430_instance_with_its_matrix():
    (p,) = iges.read(DATA / "instance_430.igs").parts
    # half a turn about z and +1 in z: corner (1, 0, 0) -> (-1, 0, 1), x -> -x
    assert p.name == "wedge"
    assert p.solid == m.Wedge((2.0, 1.0, 1.0), 1.0, (-1.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def test_308_408_scale_translation_and_matrix():
    asm = iges.read(DATA / "subfigure_408.igs")
    assert asm.names == ("cube", "cube_2", "cube_3")
    X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    # S = 2, (1, 2, 3): the unit cube becomes a 2-cube at (1, 2, 3)
    assert_close(asm.parts[0].solid, m.Block((2.0, 2.0, 2.0), (1.0, 2.0, 3.0), X, Z))
    # S = 0.5 under the 124 (quarter turn about z, +(10, 0, 0))
    assert_close(asm.parts[1].solid, m.Block((0.5, 0.5, 0.5), (10.0, 0.0, 0.0), Y, Z))
    # the same 124 and (1, 0, 0): x = M(S x) + (X, Y, Z), the translation is not turned
    assert asm.parts[2].solid == m.Block((1.0, 1.0, 1.0), (11.0, 0.0, 0.0), Y, Z)


def test_nested_subfigures_compose():
    (p,) = iges.read(DATA / "nested_408.igs").parts
    # inner: +1 x; outer: scale 3, +10 x: the unit cylinder at 0 -> 3 * (1, 0, 0) + (10, 0, 0)
    assert p.name == "outer"
    assert_close(p.solid, m.Cylinder(3.0, 3.0, (13.0, 0.0, 0.0), (0.0, 0.0, 1.0)))


def test_csg_primitives_with_defaults():
    asm = iges.read(DATA / "primitives.igs")
    X, Y, Z, ORIGIN = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0)
    want = {
        "block": m.Block((1.0, 2.0, 3.0), ORIGIN, X, Z),
        "wedge": m.Wedge((4.0, 2.0, 1.0), 1.0, (0.0, 5.0, 0.0), X, Z),
        "cyl": m.Cylinder(3.0, 0.5, (10.0, 0.0, 0.0), X),
        "cone": m.ConeFrustum(2.0, 1.0, 0.0, ORIGIN, Z),
        "sphere_9": m.Sphere(2.5, (0.0, 0.0, -5.0)),
        "torus": m.Torus(3.0, 1.0, ORIGIN, Y),
        "egg": m.Ellipsoid((3.0, 2.0, 1.0), (1.0, 1.0, 1.0), Y, Z),
    }
    assert asm.names == tuple(want)
    for p in asm.parts:
        assert p.solid == want[p.name], p.name


def test_seed_appendix_b_style_tree_of_subfigure_instances():
    (p,) = iges.read(DATA / "seed_style.igs").parts
    pts = [(0.0, 0.0, 0.0), (5.0, 0.0, 0.0), (5.0, 5.0, 0.0), (0.0, 5.0, 0.0)]
    block = m.LexSolid(m.Polygon(tuple(m.Line(a, b) for a, b in zip(pts, pts[1:] + pts[:1]))),
                       (0.0, 0.0, 1.0))
    # the circle's 124 puts it at (1, 1); the 408 moves the hole by another (1, 1)
    hole = m.LexSolid(m.Circle((2.0, 2.0, 0.0), 0.25), (0.0, 0.0, 1.0))
    assert p.name == "sblock" and p.solid == m.Difference(block, hole)


# ------------------------------------------------------------------------------------------ units


@pytest.mark.parametrize("flag,name,scale,unit,factor", [
    (1, "INCH", "1.0", "inch", 1.0),
    (2, "MM", "1.0", "mm", 1.0),
    (6, "M", "1.0", "m", 1.0),
    (10, "CM", "1.0", "cm", 1.0),
    (4, "FT", "1.0", "inch", 12.0),
    (5, "MI", "1.0", "m", 1609.344),
    (7, "KM", "1.0", "m", 1000.0),
    (8, "MIL", "1.0", "inch", 0.001),
    (9, "UM", "1.0", "mm", 0.001),
    (11, "UIN", "1.0", "inch", 1e-6),
    (3, "CM", "1.0", "cm", 1.0),
    (3, "UNITLESS", "1.0", None, 1.0),
    (2, "MM", "0.5", "mm", 2.0),          # model-space scale: real = model / scale
])
def test_units_and_model_space_scale(flag, name, scale, unit, factor):
    asm, rep = iges.reads_report(build([(158, "2.,1.,0.,0.")], units=(flag, name), scale=scale))
    assert asm.units == unit and rep.units == unit and rep.scale == factor
    assert_close(asm.parts[0].solid, m.Sphere(2.0 * factor, (1.0 * factor, 0.0, 0.0)))
    if factor != 1.0:
        assert rep.warnings


def test_unknown_unit_reads_unitless_with_a_warning():
    asm, rep = iges.reads_report(build([(158, "2.")], units=(3, "FURLONG")))
    assert asm.units is None and any("FURLONG" in w for w in rep.warnings)


# ----------------------------------------------------------------------------------------- errors


@pytest.mark.parametrize("records,match,entity", [
    ([(124, "1.,0.,0.,0.,0.,1.,0.,0.,0.,0.,1.,0.", {"transform": 3}),
      (124, "1.,0.,0.,0.,0.,1.,0.,0.,0.,0.,1.,0.", {"transform": 1}),
      (158, "1.", {"transform": 1})], "cycle", None),
    ([(180, "3,-1,-3,1")] + SPHERE, "itself", "DE 1"),
    ([(158, "1.", {"status": "00010000"}), (180, "3,-1,-4,1")], "not the DE number", "DE 3"),
    ([(158, "1.", {"status": "00010000"}), (180, "999999999,-1,-1,1")], "only 3 parameter", "DE 3"),
    ([(158, "1.", {"status": "00010000"}), (180, "3,-1,1,-1")], "needs two operands", "DE 3"),
    ([(158, "1.", {"status": "00010000"}), (180, "3,-1,-1,7")], "operator is 1", "DE 3"),
    ([(158, "1.", {"status": "00010000"}), (180, "2,-1,-1")], "2 results", "DE 3"),
    ([(110, "0.,0.,0.,1.,0.,0.", {"status": "00010000"}), (180, "3,-1,-1,1")], "where a solid", "DE 1"),
    ([(158, "-1.")], "greater than 0", "DE 1"),
    ([(158, "1.,2HAB")], "finite real", "DE 1"),
    ([(154, "1.,1.,0.,0.,0.,0.,0.,0.")], "zero vector", "DE 1"),
    ([(124, "2.,0.,0.,0.,0.,1.,0.,0.,0.,0.,1.,0."), (158, "1.", {"transform": 1})], "uniform scale", "DE 1"),
    ([(158, "1.", {"transform": 4})], "transformation matrix", "DE 1"),
    ([(308, "0,1HA,1,3", {"status": "00000200"}), (408, "1,0.,0.,0.,1.", {"status": "00010000"}),
      (308, "0,1HB,1,3"), (408, "5,0.,0.,0.,1.")], "itself", None),
    ([(160, "1.,2.")], "smaller", "DE 1"),
])
def test_bad_entities_give_errors_that_name_the_entity(records, match, entity):
    with pytest.raises(IgesError, match=match) as e:
        iges.reads(build(records), "bad.igs")
    assert e.value.path == "bad.igs"
    assert e.value.line is not None or e.value.entity is not None
    if entity:
        assert e.value.entity == entity


def test_layout_errors_name_the_line():
    text = build(SPHERE)
    lines = text.splitlines()

    def edit(i, col, new):
        return "\n".join(lines[:i] + [lines[i][:col] + new + lines[i][col + len(new):]] + lines[i + 1:])

    cases = {
        "dropped D line": ("\n".join(lines[:3] + lines[4:]), "line"),
        "section out of order": ("\n".join(lines[:3] + lines[5:6] + lines[3:5] + lines[6:]), "order"),
        "bad column 73": (edit(3, 72, "X"), "column 73"),
        "pointer past the P section": (edit(3, 8, f"{9:>8}"), "outside"),
        "wrong P count": (edit(4, 24, f"{2:>8}"), "runs past"),
        "compressed": ("C" * 72 + "C      1\n" + text, "compressed"),
        "empty": ("", "empty"),
        "no directory": ("\n".join(lines[:3]), "no Directory"),
    }
    for name, (bad, match) in cases.items():
        with pytest.raises(IgesError, match=match) as e:
            iges.reads(bad, "bad.igs")
        assert e.value.path == "bad.igs", name
        if name != "empty":
            assert e.value.line is not None, name
    with pytest.raises(IgesError, match="binary"):
        iges.reads(b"B\x00\x01\x02" * 40)


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="cannot read"):
        iges.read(tmp_path / "nope.igs")


def test_deep_trees_and_long_chains_do_not_recurse():
    n = 3000
    recs = [(158, "1.", {"status": "00010000"})]
    for k in range(n):       # each tree unites the previous one with the sphere
        recs.append((180, f"3,-{2 * k + 1},-1,1", {"status": "00010000" if k < n - 1 else "00000000"}))
    asm = iges.reads(build(recs))
    depth, node = 0, asm.parts[0].solid
    while isinstance(node, m.Union):
        node, depth = node.a, depth + 1
    assert depth == n
    recs = [(124, "1.,0.,0.,1.,0.,1.,0.,0.,0.,0.,1.,0.", {"transform": 2 * k + 3 if k < 299 else 0})
            for k in range(300)] + [(158, "1.", {"transform": 1})]
    with pytest.raises(IgesError, match="longer than"):
        iges.reads(build(recs))


def test_exponential_sharing_is_refused():
    recs = [(158, "1.", {"status": "00010000"})]
    for k in range(30):      # tree k unites tree k-1 with itself: 2^30 primitives
        recs.append((180, f"3,-{2 * k + 1},-{2 * k + 1},1", {"status": "00010000" if k < 29 else "00000000"}))
    with pytest.raises(IgesError, match="expands to more than"):
        iges.reads(build(recs))


# ------------------------------------------------------------------------------- skipped entities


def test_read_logs_one_summary_line_of_what_was_skipped(caplog):
    recs = SPHERE + [(212, "1,5,1.,1.,0.,0.,0.,0,0,0.,0.,0.,5HHELLO"),
                     (212, "1,2,1.,1.,0.,0.,0.,0,0,0.,0.,0.,2HHI"), (314, "10.,20.,30.")]
    with caplog.at_level(logging.WARNING, logger="sp"):
        asm = iges.reads(build(recs), "notes.igs")
    assert asm.names == ("ball",)
    recs_ = [r for r in caplog.records if r.name == "sp"]
    assert len(recs_) == 1
    msg = recs_[0].getMessage()
    assert "2 x 212 general note (DE 3, ...): annotation" in msg and "314 colour" in msg
    _, rep = iges.reads_report(build(recs))
    assert [(s.type, s.de, s.count, s.des) for s in rep.skipped] == [(212, 3, 2, (3, 5)), (314, 7, 1, (7,))]


def test_a_part_that_depends_on_a_brep_solid_is_an_error():
    recs = [(514, "1,3,1", {"status": "00010000"}), (510, "1,0,1,5", {"status": "00010000"}),
            (186, "1,1,0", {"status": "00010000"}), (308, "0,4HBODY,1,5", {"status": "00000200"}),
            (408, "7,0.,0.,0.,1.")] + [(158, "1.,5.,0.,0.", {"label": "OK"})]
    msg = r"'body' \(DE 9\): it uses manifold solid B-rep object \(186\) at DE 5"
    with pytest.raises(IgesError, match=msg) as e:
        iges.reads(build(recs))
    assert e.value.entity == "DE 5"
    c = iges.reads_entities(build(recs))
    assert c.parts[0].name == "ok" and c.unreadable[0].entity_type == 186


# ---------------------------------------------------------------------------------------- writer


def _blocks():
    return kr().read(SCENES / "blocks_model.sp")


def test_writer_layout_is_valid_fixed_format():
    asm = _blocks()
    text = iges.dumps(asm)
    lines = text.splitlines()
    assert all(len(ln) == 80 for ln in lines)
    secs = [ln[72] for ln in lines]
    assert secs == sorted(secs, key="SGDPT".index) and secs[-1] == "T" and secs.count("T") == 1
    for s in "SGDP":
        seqs = [int(ln[73:]) for ln in lines if ln[72] == s]
        assert seqs == list(range(1, len(seqs) + 1)), s
    t = lines[-1]
    assert [int(t[k + 1:k + 8]) for k in (0, 8, 16, 24)] == [secs.count(s) for s in "SGDP"]
    f = layout.parse(text)
    p_lines = [ln for ln in lines if ln[72] == "P"]
    for de, e in f.entries.items():
        own = p_lines[e.pd_pointer - 1: e.pd_pointer - 1 + e.pd_count]
        assert all(int(ln[64:72]) == de and ln[64] == " " for ln in own)
        rec = f.record(e)
        assert rec.terminated and int(rec.tokens[0]) == e.type
    assert f.header.units_flag == 1 and f.header.units_name == "INCH" and f.header.scale == 1.0
    assert {e.type for e in f.entries.values()} <= {100, 102, 110, 124, 164, 180, 308, 406, 408}
    assert iges.dumps(asm) == text       # the same model gives the same bytes


def test_blocks_model_round_trip_sp_igs_sp():
    asm = _blocks()
    back = iges.reads(iges.dumps(asm))
    assert back == asm
    assert back.units == "inch" and back.parts[5].attributes == (m.Attribute("fastener"),)
    # names travel as 406 form 15 properties: writing .sp again gives the same text
    assert kr().dumps(back) == kr().dumps(asm)


def test_kept_blocks_model_igs_is_the_writers_output():
    path = SCENES / "blocks_model.igs"
    asm = _blocks()
    assert path.read_text() == iges.dumps(asm)
    assert iges.read(path) == asm


@pytest.mark.slow
def test_plan_of_blocks_model_igs_is_the_plan_of_blocks_model_sp():
    """The issue's first "must show": the same plan from the .igs as from the .sp (the fast tests
    show the models are equal; this one plans both)."""
    import sp
    igs = SCENES / "blocks_model.igs"
    a = sp.plan(sp.load(SCENES / "blocks_model.sp")).to_json()
    b = sp.plan(sp.load(igs)).to_json()
    assert a["steps"] and a["steps"] == b["steps"] and a["complete"] == b["complete"]
    assert a["units"] == b["units"] == "inch"


ROUND_TRIP_SCENES = {
    "polygon and circles": """
        units(mm).
        plate(difference(slab, hole)).
        slab(lexsolid(sq, 0.0, 0.0, 0.5)).
        sq(polygon([l1, l2, l3, l4])).
        l1(start(0.0, 0.0, 0.0), end(3.0, 0.0, 0.0)).
        l2(start(3.0, 0.0, 0.0), end(3.0, 2.0, 0.0)).
        l3(start(3.0, 2.0, 0.0), end(0.0, 2.0, 0.0)).
        l4(start(0.0, 2.0, 0.0), end(0.0, 0.0, 0.0)).
        hole(lexsolid(circarc(center(1.1, 0.7, 0.5), radius(0.3)), 0.0, 0.0, -0.5)).
        pin(lexsolid(circarc(center(1.1, 0.7, 0.5), radius(0.3), normal(0.0, 0.0, -1.0)),
                     0.0, 0.0, 2.5),
            attributes([fastener, tool(socket_10), mass(0.2)])).
        peg(lexsolid(circarc(center(0.1, 0.2, 0.3), radius(0.7), normal(0.6, 0.0, 0.8)),
                     0.3, 0.4, 5.0)).
        stub(lexsolid(circarc(center(0.0, 0.0, 9.0), radius(0.7), normal(0.0, 0.0, 2.0)),
                      0.0, 0.0, 1.0)).
    """,
    "conics": """
        units(cm).
        oval(lexsolid(conicarc(type(ellipse), coefficients(1.0, 0.0, 4.0, 0.0, 0.0, -4.0),
                               locus(2.5, 1.0, 0.0)), 0.0, 0.0, 1.0)).
        tilted(lexsolid(conicarc(type(ellipse), coefficients(1.0, 0.0, 4.0, 0.0, 0.0, -4.0),
                                 locus(0.1, 0.2, 0.3), normal(0.0, -1.0, 0.0)), 0.0, -1.5, 0.0)).
        cap(lexsolid(conicarc(type(ellipse), coefficients(1.0, 0.0, 1.0, 0.0, 0.0, -1.0),
                              locus(0.3, 0.7, 0.1), start(1.3, 0.7, 0.1), end(-0.7, 0.7, 0.1)),
                     0.0, 0.0, 0.25)).
        dish(lexsolid(conicarc(type(parabola), coefficients(1.0, 0.0, 0.0, 0.0, -1.0, 0.0),
                               locus(0.1, 0.0, 0.0), start(-0.9, 1.0, 0.0), end(1.1, 1.0, 0.0)),
                      0.0, 0.0, 2.0)).
        trough(lexsolid(conicarc(type(parabola), coefficients(0.0, 0.0, 2.0, -1.0, 0.0, 0.0),
                                 locus(0.0, 0.0, 5.0), start(2.0, -1.0, 5.0), end(2.0, 1.0, 5.0)),
                        0.0, 0.0, 1.0)).
        horn(lexsolid(conicarc(type(hyperbola), coefficients(1.0, 0.0, -1.0, 0.0, 0.0, -1.0),
                               locus(0.0, 0.0, 0.0), start(1.25, -0.75, 0.0), end(1.25, 0.75, 0.0)),
                      0.0, 0.0, 1.0)).
        dshape(lexsolid(composite([line(start(1.0, 0.0, 0.0), end(1.0, 2.0, 0.0)),
                                   conicarc(type(ellipse), coefficients(1.0, 0.0, 1.0, 0.0, 0.0, -1.0),
                                            locus(1.0, 1.0, 0.0), start(1.0, 2.0, 0.0),
                                            end(1.0, 0.0, 0.0))]),
                        0.0, 0.0, 1.0)).
    """,
    "revsolids": """
        drum(revsolid(line(start(0.0, 0.0, 0.0), end(0.0, 0.0, 1.0)),
                      polygon([line(start(0.0, 0.0, 0.0), end(1.0, 0.0, 0.0)),
                               line(start(1.0, 0.0, 0.0), end(1.0, 0.0, 2.0)),
                               line(start(1.0, 0.0, 2.0), end(0.0, 0.0, 2.0)),
                               line(start(0.0, 0.0, 2.0), end(0.0, 0.0, 0.0))]), 0.0, 0.0)).
        ring(revsolid(line(start(0.0, 0.0, 0.0), end(0.0, 5.0, 0.0)),
                      circarc(center(3.0, 1.0, 0.0), radius(1.0)), 0.0, 0.0)).
        elbow(revsolid(line(start(0.1, 0.2, 0.3), end(0.1, 1.2, 0.3)),
                       circarc(center(2.1, 0.2, 0.3), radius(0.5)), 0.0, 1.0)).
        lens(revsolid(line(start(0.0, 0.0, 0.0), end(0.0, 0.0, 1.0)),
                      conicarc(type(ellipse), coefficients(4.0, 0.0, 1.0, 0.0, 0.0, -1.0),
                               locus(2.0, 0.0, 0.0), normal(0.0, -1.0, 0.0)), 0.0, 0.0)).
    """,
    "primitives": """
        units(m).
        partlist([box, ramp, can, cone1, ball, donut, egg]).
        box(block(size(1.0, 2.0, 3.0), corner(0.1, 0.2, 0.3), xaxis(0.0, 1.0, 0.0),
                  zaxis(0.0, 0.0, 1.0))).
        ramp(wedge(size(4.0, 2.0, 1.0), topx(1.5), corner(0.0, 5.0, 0.0), xaxis(1.0, 0.0, 0.0),
                   zaxis(0.0, 0.0, 1.0))).
        can(cylinder(height(3.0), radius(0.5), center(10.0, 0.0, 0.0), axis(1.0, 0.0, 0.0))).
        cone1(cone(height(2.0), radius(1.0), topradius(0.25), center(0.0, 0.0, 0.0),
                   axis(0.0, 0.0, 1.0))).
        ball(sphere(radius(2.5), center(0.0, 0.0, -5.0))).
        donut(torus(major(3.0), minor(1.0), center(0.0, 0.0, 0.0), axis(0.0, 1.0, 0.0))).
        egg(ellipsoid(lengths(3.0, 2.0, 1.0), center(1.0, 1.0, 1.0), xaxis(0.0, 1.0, 0.0),
                      zaxis(0.0, 0.0, 1.0))).
    """,
    "booleans": """
        units(inch).
        thing(union(a, b)).
        a(intersection(sphere(radius(1.0), center(0.0, 0.0, 0.0)),
                       block(size(1.0, 1.0, 1.0), corner(0.0, 0.0, 0.0), xaxis(1.0, 0.0, 0.0),
                             zaxis(0.0, 0.0, 1.0)))).
        b(difference(cylinder(height(2.0), radius(0.5), center(3.0, 0.0, 0.0), axis(0.0, 0.0, 1.0)),
                     cylinder(height(2.0), radius(0.25), center(3.0, 0.0, 0.0), axis(0.0, 0.0, 1.0)))).
    """,
}


@pytest.mark.parametrize("name", list(ROUND_TRIP_SCENES))
def test_round_trip_small_scenes(name):
    asm = kr().loads(ROUND_TRIP_SCENES[name], path=f"<{name}>")
    text = iges.dumps(asm)
    back = iges.reads(text)
    assert back == asm
    assert kr().loads(kr().dumps(back)) == asm


def test_round_trip_every_scene_in_scenes():
    scenes = sorted(SCENES.glob("*.sp"))
    assert len(scenes) >= 3, scenes  # the project ships its example scenes
    for path in scenes:
        asm = kr().read(path)
        if any(p.solid is None for p in asm.parts):
            continue
        assert iges.reads(iges.dumps(asm)) == asm, path.name


def test_conic_not_in_standard_position_is_written_in_standard_position():
    c = m.Conic("ellipse", (2.0, 1.0, 3.0, 0.4, -0.2, -5.0), (0.0, 0.0, 0.0), (0.3, -0.4, 0.866))
    asm = m.Assembly((m.Part("e", solid=m.LexSolid(c, (0.3, -0.4, 0.866))),))
    text = iges.dumps(asm)
    f = layout.parse(text)
    (e104,) = [e for e in f.entries.values() if e.type == 104]
    toks = f.record(e104).tokens
    assert float(toks[2]) == 0.0 and float(toks[4]) == 0.0 and float(toks[5]) == 0.0   # B = D = E = 0
    back = iges.reads(text).parts[0].solid.curve
    from sp import geometry as g
    n = g.curve_normal(c, (0.3, -0.4, 0.866))
    pts = g.curve_loop(back, n, 64)
    x, y, _ = g.plane_frame(n)
    u, v = (pts - c.locus) @ x, (pts - c.locus) @ y
    A, B, C, D, E, F = c.coefficients
    assert np.max(np.abs(A * u * u + B * u * v + C * v * v + D * u + E * v + F)) < 1e-9


def test_writer_refuses_what_iges_cannot_hold():
    mesh = m.Part("blob", mesh=m.MeshData(np.zeros((3, 3)), np.array([[0, 1, 2]])))
    with pytest.raises(IgesError, match="mesh"):
        iges.dumps(m.Assembly((mesh,)))
    with pytest.raises(IgesError, match="ASCII"):
        iges.dumps(m.Assembly((m.Part("bällchen", solid=m.Sphere(1.0, (0, 0, 0))),)))
    with pytest.raises(IgesError, match="non-finite"):
        iges.dumps(m.Assembly((m.Part("big", solid=m.Sphere(math.inf, (0, 0, 0))),)))


def test_write_to_a_file(tmp_path):
    asm = kr().loads(ROUND_TRIP_SCENES["booleans"])
    out = tmp_path / "out.igs"
    iges.write(asm, out)
    assert "7Hout.igs" in out.read_text()
    assert iges.read(out) == asm
    from sp import formats
    formats.save(asm, tmp_path / "saved.iges")
    assert formats.load(tmp_path / "saved.iges") == asm


@pytest.mark.skipif(importlib.util.find_spec("gmsh") is None, reason="gmsh (OpenCASCADE) is not installed")
def test_opencascade_reads_our_curves_where_we_do(tmp_path):
    """OpenCASCADE's IGES reader does not build CSG solids, but it reads curves: our circle and
    conic encodings (a 124 plane frame) must give the curves we mean."""
    import gmsh
    from sp import geometry as g
    from sp.formats.iges import writer as W
    curves = [(m.Circle((5.0, 2.0, 2.0), 0.5, (1.0, 1.0, 1.0)), None),
              (m.Conic("ellipse", (1.0, 0.0, 4.0, 0.0, 0.0, -4.0), (1.0, 2.0, 3.0), (0.0, 0.0, 1.0),
                       (3.0, 2.0, 3.0), (1.0, 3.0, 3.0)), None),
              (m.Conic("ellipse", (2.0, 1.0, 3.0, 0.0, 0.0, -5.0), (0.0, 0.0, 0.0), (0.3, -0.4, 0.866)),
               None)]
    w = W.Writer()
    for cv, ctx in curves:
        w.curve(cv, ctx)
    for e in w.ents:
        e.status = "00000000"
    path = tmp_path / "curves.igs"
    path.write_text(w.text(m.Assembly((m.Part("x", solid=m.Sphere(1.0, (0, 0, 0))),), units="mm"), "", "x"))
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        ents = gmsh.model.getEntities(1)
        assert len(ents) == len(curves)
        for (d, t), (cv, _) in zip(ents, curves):
            lo, hi = gmsh.model.getParametrizationBounds(d, t)
            pts = np.array([gmsh.model.getValue(d, t, [lo[0] + (hi[0] - lo[0]) * k / 8]) for k in range(9)])
            n = g.curve_normal(cv, None)
            x, y, n = g.plane_frame(n)
            ctr = cv.center if isinstance(cv, m.Circle) else cv.locus
            u, v, wn = (pts - ctr) @ x, (pts - ctr) @ y, (pts - ctr) @ n
            co = (1.0, 0.0, 1.0, 0.0, 0.0, -cv.radius ** 2) if isinstance(cv, m.Circle) else cv.coefficients
            A, B, C, D, E, F = co
            assert np.max(np.abs(A * u * u + B * u * v + C * v * v + D * u + E * v + F)) < 1e-9
            assert np.max(np.abs(wn)) < 1e-9
    finally:
        gmsh.finalize()


# ------------------------------------------------------------------------------------ real files


def shared_files():
    if not SHARED.is_dir():
        return []
    return sorted(str(p.relative_to(SHARED)) for p in SHARED.rglob("*.igs"))


@pytest.mark.parametrize("rel", shared_files() or ["(none)"])
def test_every_real_file_parses_or_fails_cleanly(rel):
    need_shared()
    path = SHARED / rel
    c = iges.read_entities(path)          # never an unexpected exception
    assert c.report.path == str(path)
    try:
        asm = iges.read(path)
    except IgesError as e:
        assert str(path) in str(e)
        assert "no solids" in str(e) or "cannot be read" in str(e)
    else:
        assert len(asm.parts) > 0


def test_real_100_arc_numbers():
    need_shared()
    # 100,0.,1.5,9.5,1.5,9.,1.,9.5; : centre (1.5, 9.5), from (1.5, 9) counter-clockwise to (1, 9.5)
    c = iges.read_entities(SHARED / "pyiges-benchmarks/100_0/100-000.igs")
    assert c.report.units == "inch"
    assert c.curve(1) == m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -0.25), (1.5, 9.5, 0.0),
                                 (0.0, 0.0, 1.0), (1.5, 9.0, 0.0), (1.0, 9.5, 0.0))


def test_real_104_conic_numbers():
    need_shared()
    b = SHARED / "pyiges-benchmarks"
    # 104-001: 0.0625 x^2 + 0.25 y^2 = 0.015625 (a full ellipse: start = end) at (7.5, 9.5)
    e = iges.read_entities(b / "104_1/104-001.igs").curve(3)
    assert e == m.Conic("ellipse", (0.0625, 0.0, 0.25, 0.0, 0.0, -0.015625), (7.5, 9.5, 0.0), (0.0, 0.0, 1.0))
    # 104-002: 16 x^2 - 64 y^2 = 1 turned half a turn (124 R = diag(-1, -1, 1), T = (9.75, 9.5, 0)):
    # the coefficients keep (D = E = 0), the end points (0.5, -+0.22) go to (9.25, 9.5 +- 0.22)
    h = iges.read_entities(b / "104_2/104-002.igs").curve(3)
    assert h.kind == "hyperbola" and np.array_equal(h.coefficients, [16.0, 0.0, -64.0, 0.0, 0.0, -1.0])
    assert np.allclose(h.locus, (9.75, 9.5, 0.0)) and np.allclose(h.normal, (0.0, 0.0, 1.0))
    assert np.allclose(h.start, (9.25, 9.72, 0.0), atol=1e-12)
    assert np.allclose(h.end, (9.25, 9.28, 0.0), atol=1e-12)
    # 104-003: y^2 - x = 0 turned a quarter (124 R = [[0,-1,0],[1,0,0],[0,0,1]], T = (11.5, 9.5, 0)):
    # in the model frame x^2 - y = 0; (0.25, -+0.5) -> (11.5 +- 0.5, 9.75)
    p = iges.read_entities(b / "104_3/104-003.igs").curve(3)
    assert p.kind == "parabola" and np.allclose(p.coefficients, (1.0, 0.0, 0.0, 0.0, -1.0, 0.0), atol=1e-15)
    assert np.allclose(p.start, (12.0, 9.75, 0.0)) and np.allclose(p.end, (11.0, 9.75, 0.0))


def test_real_124_subfigure_transforms():
    need_shared()
    # 408 (DE 13) of the 308 ARROW under the 124 form 1 (a mirror): x -> (4 - y, 9 - x, z)
    c = iges.read_entities(SHARED / "pyiges-benchmarks/124_1/124-001.igs")
    got = {cv.path: cv.value for cv in c.curves}
    want = {(13, 3): ((4.5, 9.0, 0.0), (3.5, 9.0, 0.0)), (13, 5): ((4.5, 9.0, 0.0), (4.0, 8.7, 0.0)),
            (13, 7): ((4.5, 9.0, 0.0), (4.0, 9.3, 0.0)), (13, 9): ((4.0, 8.7, 0.0), (4.0, 9.3, 0.0))}
    assert set(got) == set(want)
    for k, (a, b) in want.items():
        assert isinstance(got[k], m.Line)
        assert np.allclose(got[k].start, a, atol=1e-12) and np.allclose(got[k].end, b, atol=1e-12)


def test_real_408_scale_and_matrix():
    need_shared()
    # f408x: the triangle (0,0)-(2,1.5)-(2,0) instanced at (3,2) turned 45 deg, at (3,7), at
    # (12,7) scale 2 turned 180 deg, at (10,2) scale 0.5 turned 90 deg (the points 116 mark them)
    c = iges.read_entities(SHARED / "pyiges-benchmarks/408_x/f408x.igs")
    first = {cv.path[0]: cv.value.start for cv in c.curves if cv.path[1] == 1}
    assert np.allclose(first[21], (3.0, 2.0, 0.0)) and np.allclose(first[23], (3.0, 7.0, 0.0))
    second = {cv.path[0]: cv.value.start for cv in c.curves if cv.path[1] == 3}
    r = math.sqrt(0.5)
    assert np.allclose(second[21], (3.0 + r * 2.0 - r * 1.5, 2.0 + r * 2.0 + r * 1.5, 0.0), atol=1e-9)
    assert np.allclose(second[27], (12.0 - 4.0, 7.0 - 3.0, 0.0))
    assert np.allclose(second[31], (10.0 - 0.75, 2.0 + 1.0, 0.0))


def test_real_nentity_lists_what_was_skipped():
    need_shared()
    c = iges.read_entities(SHARED / "pyiges-benchmarks/nentity/nentity.igs")
    by_type = {s.type: s for s in c.report.skipped}
    assert by_type[212].count == 108 and by_type[212].reason == "annotation"
    assert "surface" in by_type[128].reason and by_type[128].count == 6
    assert by_type[116].reason == "point or direction"
    assert {100, 104, 110} & {cv.type for cv in c.curves} == {100, 104, 110}
    with pytest.raises(IgesError, match="no solids in the file: it holds 81 curve") as e:
        iges.read(SHARED / "pyiges-benchmarks/nentity/nentity.igs")
    assert "108 x 212 general note" in str(e.value)


@pytest.mark.parametrize("name", ["OCC8842_cylinder_Ideas.igs", "OCC8842_cone_Ideas.igs", "bug33327.igs"])
def test_real_occt_brep_files_name_entity_186(name, monkeypatch):
    """Without the extra sp[cad], sp's own reader names the B-rep entities it cannot translate
    (with OpenCASCADE they are read: tests/test_cad.py)."""
    need_shared()
    from sp.formats import occ
    monkeypatch.setattr(occ.kernel, "available", lambda: False)
    with pytest.raises(SceneError, match=r"manifold solid B-rep object \(186\)") as e:
        iges.read(SHARED / "occt" / name)
    assert "cannot be read" in str(e.value) and e.value.entity.startswith("DE ")
    if name == "bug33327.igs":
        assert "'bann' (DE 353), 'bann_2' (DE 357), 'bann_3' (DE 361), 'bann_4' (DE 365)" in str(e.value)


def test_real_catia_surface_file_says_what_it_holds(monkeypatch):
    need_shared()
    from sp.formats import occ
    monkeypatch.setattr(occ.kernel, "available", lambda: False)  # without the extra sp[cad]
    with pytest.raises(IgesError, match="no solids.*144 trimmed surface"):
        iges.read(SHARED / "occt/OCC8842_cylinder_CATIA.igs")


def test_real_disc_without_line_breaks_reads():
    need_shared()
    path = SHARED / "occt/Disc.igs"
    assert b"\n" not in path.read_bytes()[:-1]
    c = iges.read_entities(path)
    assert c.report.units == "mm"
    kinds = [type(cv.value).__name__ for cv in c.curves]
    assert len(c.curves) == 46 and kinds.count("Line") == 8
    assert all(cv.path[0] in (c.curves[0].path[0], c.curves[-1].path[0]) for cv in c.curves)
    assert [(s.type, s.count) for s in c.report.skipped] == [(406, 1)]


# ------------------------------------------------------------------------- mutations (property)


def _valid_files() -> list[str]:
    files = [(DATA / n).read_text() for n in ("tree_180.igs", "seed_style.igs", "revolution_162.igs",
                                              "subfigure_408.igs", "conic_104.igs")]
    if SHARED.is_dir():
        files.append((SHARED / "pyiges-benchmarks/124_1/124-001.igs").read_text())
    return files


VALID = _valid_files()


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(VALID))
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 3))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        ln = lines[i]
        kind = draw(st.sampled_from(["drop", "dup", "shift", "unshift", "char", "field", "count",
                                     "pointer", "swap", "truncate"]))
        if kind == "drop":
            del lines[i]
        elif kind == "dup":
            lines.insert(i, ln)
        elif kind == "shift":
            lines[i] = " " + ln
        elif kind == "unshift":
            lines[i] = ln[1:]
        elif kind == "char" and ln:
            j = draw(st.integers(0, len(ln) - 1))
            lines[i] = ln[:j] + draw(st.sampled_from(list("0123456789,;-.HDE ()x"))) + ln[j + 1:]
        elif kind in ("field", "count", "pointer") and len(ln) >= 80 and ln[72] in "DP":
            if ln[72] == "D":
                k = {"field": draw(st.integers(0, 8)), "count": 3,
                     "pointer": draw(st.sampled_from([1, 6]))}[kind]
                v = draw(st.sampled_from([0, 1, 2, 3, 4, 5, 7, 9, 13, -1, -3, 99, 9999999]))
                lines[i] = ln[:8 * k] + f"{v:>8}"[-8:] + ln[8 * k + 8:]
            else:
                toks = ln[:64].split(",")
                j = draw(st.integers(0, len(toks) - 1))
                toks[j] = str(draw(st.sampled_from([-1, 0, 1, 3, 5, 7, -7, 999999999, 2, 6])))
                lines[i] = ",".join(toks)[:64].ljust(64) + ln[64:]
        elif kind == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif kind == "truncate":
            lines = lines[:i]
    return "\n".join(lines)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_files_give_only_scene_errors_with_a_place(text):
    try:
        iges.reads(text, "mutated.igs")
    except SceneError as e:
        assert e.path == "mutated.igs"
        placed = e.line is not None or e.entity is not None
        assert placed or "no solids" in str(e) or "empty" in str(e), str(e)
    try:
        iges.reads_entities(text, "mutated.igs")
    except SceneError:
        pass


# ------------------------------------------------------------------------- names a user may choose

CAD_NAMES = ("block", "model", "union", "part", "partlist", "Bolt M6", "it's", "x(y),z;", "Part-1.2")


def test_part_and_subpart_names_of_any_text_round_trip(tmp_path):
    """Part names come from CAD: reserved words of .sp (block, union), capitals, spaces, quotes and
    the IGES delimiters all survive IGES and then .sp (issue 16)."""
    asm = _blocks()
    renamed = m.Assembly(tuple(m.Part(n, solid=p.solid, attributes=p.attributes)
                               for n, p in zip(CAD_NAMES + tuple(asm.names[len(CAD_NAMES):]), asm.parts)),
                         units=asm.units)
    back = iges.reads(iges.dumps(renamed))
    assert back.names == renamed.names and back == renamed
    # and on through .sp: the names read back as they were
    again = kr().loads(kr().dumps(back))
    assert again.names == renamed.names and again == renamed
    f = tmp_path / "named.igs"
    iges.write(renamed, f)
    assert iges.read(f).names[:len(CAD_NAMES)] == CAD_NAMES
