"""``.sp`` facts to :mod:`sp.model`: references resolved, every solid, curve and line checked
(geometric checks with the model-size tolerance, reference cycles, the limits of nesting and of
primitives), the parts and their attributes. The format: :mod:`sp.formats.kr`."""

from __future__ import annotations

import logging
import math

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import SceneError
from ...mesh import MAX_CSG_DEPTH, MAX_CSG_PRIMITIVES
from .syntax import BOOLEANS, CURVES, NOT_NUMBERS, PRIMS, RESERVED, Fact, Source, Term, quote

__all__ = ["Builder", "model_size", "MAX_CURVE_DEPTH"]

log = logging.getLogger("sp")

#: Curves nest (composites of composites) at most this deep.
MAX_CURVE_DEPTH = 64

#: Terms whose numbers are no lengths: they do not set the model's size (and so its tolerance).
_NOT_LENGTHS = {"attributes", "envelope", "coefficients", "type", "partlist", "units"}


def model_size(facts: list[Fact]) -> float:
    """The largest coordinate or length in the file: the scale of the geometric tolerance
    (sp-format.md: "1e-9 times the model size"). Attribute values, envelopes (ignored), conic
    coefficients and revsolid angles do not count: a part's mass(1e22) must not make every line
    of the model "zero length"."""
    size = 0.0
    stack: list = []
    for f in facts:
        if f.quoted or f.name not in _NOT_LENGTHS:
            stack.extend(f.args)
    while stack:
        t = stack.pop()
        if t.kind == "num":
            size = max(size, abs(t.value))
        elif t.kind == "list" or (t.kind == "term" and t.value not in _NOT_LENGTHS):
            args = t.args[:2] if t.kind == "term" and t.value == "revsolid" else t.args
            stack.extend(args)
    return size


class Builder:
    def __init__(self, src: Source, facts: list[Fact]):
        self.src = src
        self.facts: dict[str, Fact] = {}
        self.order: list[Fact] = []
        scale = max(model_size(facts), 1e-300)
        self.tol = 1e-9 * 2 * scale  # sp-format.md: 1e-9 times the model size
        self.partlist: Fact | None = None
        self.units: str | None = None
        self.units_fact: Fact | None = None
        for f in facts:
            self._register(f)
        self.lines: dict[str, m.Line] = {}
        self.curves: dict[str, object] = {}
        self.curve_busy: set[str] = set()
        self.solids: dict[str, object] = {}
        #: how deep Boolean operations nest under each Boolean node built (by id; primitives: 0)
        self.depth: dict[int, int] = {}
        self.referenced: set[str] = set()
        self.attrs: dict[str, tuple] = {}
        #: where each conic and composite was defined: id -> (curve, term, fact), for the errors
        #: found only where a solid gives the curve its plane
        self.origin: dict[int, tuple] = {}

    # --- helpers

    def err(self, msg, t: Term | Fact | None, fact: Fact | str | None):
        fname = fact.name if isinstance(fact, Fact) else fact
        if t is None:
            return self.src.error(msg, None, None, fname)
        return self.src.error(msg, t.line, t.col, fname)

    def _register(self, f: Fact):
        if f.name == "partlist" and not f.quoted:
            if self.partlist is not None:
                raise self.err(f"second partlist (the first is on line {self.partlist.line})", f, f)
            if len(f.args) != 1 or f.args[0].kind != "list":
                raise self.err("partlist takes one list of part names: partlist([a, b]).", f, f)
            for a in f.args[0].args:
                if a.kind != "atom":
                    raise self.err(f"partlist holds part names, not {a.describe()}", a, f)
            f.kind = "partlist"
            self.partlist = f
            return
        if f.name == "units" and not f.quoted:
            if self.units_fact is not None:
                raise self.err(f"second units fact (the first is on line {self.units_fact.line})", f, f)
            if len(f.args) != 1 or f.args[0].kind != "atom":
                raise self.err(f"units takes one of {', '.join(m.UNITS)}: units(mm).", f, f)
            if f.args[0].value not in m.UNIT_METRES:
                raise self.err(f"unknown unit '{f.args[0].value}'; use one of {', '.join(m.UNITS)}",
                               f.args[0], f)
            f.kind = "units"
            self.units_fact = f
            self.units = f.args[0].value
            return
        if f.name in RESERVED and not f.quoted:
            raise self.err(f"'{f.name}' is a reserved word and names a fact only in quotes: "
                           f"{quote(f.name)}(...)", f, f)
        if f.name in self.facts:
            first = self.facts[f.name]
            raise self.err(f"'{f.name}' is defined twice (first on line {first.line})", f, f)
        a0 = f.args[0]
        if len(f.args) == 2 and all(a.kind == "term" for a in f.args) and \
                f.args[0].value == "start" and f.args[1].value == "end":
            f.kind = "line"
        elif a0.kind == "term" and a0.value in CURVES:
            if len(f.args) != 1:
                raise self.err(f"curve fact '{f.name}' takes one curve", f.args[1], f)
            f.kind = "curve"
        elif a0.kind == "term" and a0.value in ("start", "end"):
            raise self.err("a line is name(start(x, y, z), end(x, y, z)).", a0, f)
        else:
            f.kind = "solid"
        self.facts[f.name] = f
        self.order.append(f)

    def nums(self, t: Term, n: int, fact, what: str) -> list[float]:
        if t.kind == "term":
            for a in t.args:
                self.not_a_number(a, fact)
        if t.kind != "term" or len(t.args) != n or any(a.kind != "num" for a in t.args):
            got = f", got {len(t.args)}" if t.kind == "term" and len(t.args) != n else ""
            raise self.err(f"{what} takes {n} number{'s' if n > 1 else ''}{got}", t, fact)
        return [a.value for a in t.args]

    def not_a_number(self, a: Term, fact) -> None:
        """The error for ``nan``, ``inf`` and the like where a number is expected."""
        if a.kind == "atom" and a.value.lower() in NOT_NUMBERS:
            raise self.err(f"'{a.value}' is not a number: .sp numbers are finite decimals such as "
                           "1.5 or 0.15E+01", a, fact)

    def vec(self, t: Term, fact, what: str) -> np.ndarray:
        return np.array(self.nums(t, 3, fact, what))

    def fields(self, t: Term, fact, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict:
        """Named sub-terms of ``t`` (e.g. center(...), radius(...)), in the given order."""
        got: dict[str, Term] = {}
        allowed = required + optional
        for a in t.args:
            if a.kind != "term" or a.value not in allowed:
                raise self.err(f"{t.value}(...) takes {', '.join(f'{k}(...)' for k in allowed)}; "
                               f"got {a.describe()}", a, fact)
            if a.value in got:
                raise self.err(f"{a.value}(...) given twice in {t.value}", a, fact)
            got[a.value] = a
        for k in required:
            if k not in got:
                raise self.err(f"{t.value}(...) needs {k}(...)", t, fact)
        # the seed's order: fields must come in the documented order
        keys = [a.value for a in t.args]
        if keys != [k for k in allowed if k in got]:
            raise self.err(f"{t.value}(...) fields go in the order {', '.join(allowed)}", t, fact)
        return got

    def finite_pos(self, v: float, t, fact, what) -> float:
        if not v > 0:
            raise self.err(f"{what} must be positive, got {v!r}", t, fact)
        return v

    def nonzero(self, v: np.ndarray, t, fact, what) -> np.ndarray:
        if not np.linalg.norm(v) > self.tol:
            raise self.err(f"{what} has zero length", t, fact)
        return v

    # --- lines and curves

    def line_ref(self, t: Term, fact, depth=0) -> m.Line:
        if t.kind == "atom":
            f = self.facts.get(t.value)
            if f is None:
                raise self.err(f"undefined name '{t.value}'", t, fact)
            if f.kind != "line":
                raise self.err(f"'{t.value}' is not a line (defined on line {f.line})", t, fact)
            self.referenced.add(t.value)
            return self.line_fact(f)
        if t.kind == "term" and t.value == "line":
            if len(t.args) != 2 or any(a.kind != "term" for a in t.args) or \
                    t.args[0].value != "start" or t.args[1].value != "end":
                raise self.err("a line is line(start(x, y, z), end(x, y, z))", t, fact)
            return self._line(t.args[0], t.args[1], None, fact, t)
        raise self.err(f"expected a line, got {t.describe()}", t, fact)

    def line_fact(self, f: Fact) -> m.Line:
        ln = self.lines.get(f.name)
        if ln is None:
            ln = self._line(f.args[0], f.args[1], f.name, f, f)
            self.lines[f.name] = ln
        return ln

    def _line(self, ts: Term, te: Term, name, fact, where) -> m.Line:
        a = self.vec(ts, fact, "start")
        b = self.vec(te, fact, "end")
        if not np.linalg.norm(b - a) > self.tol:
            raise self.err("line has zero length", where, fact)
        return m.Line(a, b, name=name)

    def curve_ref(self, t: Term, fact, depth=0):
        if depth > MAX_CURVE_DEPTH:
            raise self.err(f"curves nested more than {MAX_CURVE_DEPTH} deep", t, fact)
        if t.kind == "atom":
            f = self.facts.get(t.value)
            if f is None:
                raise self.err(f"undefined name '{t.value}'", t, fact)
            if f.kind == "line":
                raise self.err(f"'{t.value}' is a line, not a closed curve", t, fact)
            if f.kind != "curve":
                raise self.err(f"'{t.value}' is a solid where a curve is expected (defined on line "
                               f"{f.line})", t, fact)
            self.referenced.add(t.value)
            return self.curve_fact(f, t, depth)
        if t.kind == "term" and t.value in CURVES:
            return self._curve(t, None, fact, depth)
        if t.kind == "term" and (t.value in PRIMS or t.value in BOOLEANS):
            raise self.err(f"a solid ({t.value}) where a curve is expected", t, fact)
        raise self.err(f"expected a curve (polygon, circarc, conicarc, composite or a name), "
                       f"got {t.describe()}", t, fact)

    def curve_fact(self, f: Fact, at: Term | None = None, depth=0):
        c = self.curves.get(f.name)
        if c is not None:
            return c
        if f.name in self.curve_busy:
            raise self.err(f"reference cycle through curve '{f.name}'", at or f, f)
        self.curve_busy.add(f.name)
        c = self._curve(f.args[0], f.name, f, depth)
        self.curve_busy.discard(f.name)
        self.curves[f.name] = c
        return c

    def _curve(self, t: Term, name, fact, depth):
        kind = t.value
        if kind == "polygon":
            if len(t.args) != 1 or t.args[0].kind != "list":
                raise self.err("polygon takes one list of lines: polygon([l1, l2, l3])", t, fact)
            items = t.args[0].args
            if len(items) < 3:
                raise self.err(f"a polygon needs at least 3 lines, got {len(items)}", t, fact)
            lines = tuple(self.line_ref(a, fact) for a in items)
            poly = m.Polygon(lines, name=name)
            self.check_polygon(poly, t, fact)
            return poly
        if kind == "circarc":
            fs = self.fields(t, fact, ("center", "radius"), ("normal",))
            c = self.vec(fs["center"], fact, "center")
            r = self.nums(fs["radius"], 1, fact, "radius")[0]
            self.finite_pos(r, fs["radius"], fact, "radius")
            nrm = None
            if "normal" in fs:
                nrm = self.nonzero(self.vec(fs["normal"], fact, "normal"), fs["normal"], fact, "normal")
            return m.Circle(c, r, nrm, name=name)
        if kind == "conicarc":
            fs = self.fields(t, fact, ("type", "coefficients", "locus"), ("normal", "start", "end"))
            ty = fs["type"]
            if len(ty.args) != 1 or ty.args[0].kind != "atom" or \
                    ty.args[0].value not in ("ellipse", "parabola", "hyperbola"):
                raise self.err("type(...) is one of ellipse, parabola, hyperbola", ty, fact)
            coeffs = self.nums(fs["coefficients"], 6, fact, "coefficients")
            if not any(abs(c) > 0 for c in coeffs[:3]):
                raise self.err("conic coefficients A, B, C are all zero", fs["coefficients"], fact)
            locus = self.vec(fs["locus"], fact, "locus")
            nrm = None
            if "normal" in fs:
                nrm = self.nonzero(self.vec(fs["normal"], fact, "normal"), fs["normal"], fact, "normal")
            if ("start" in fs) != ("end" in fs):
                raise self.err("a conic arc needs both start(...) and end(...)", t, fact)
            st = self.vec(fs["start"], fact, "start") if "start" in fs else None
            en = self.vec(fs["end"], fact, "end") if "end" in fs else None
            kindname = ty.args[0].value
            if kindname != "ellipse" and st is None:
                raise self.err(f"a {kindname} needs start(...) and end(...)", t, fact)
            self.check_conic_type(kindname, coeffs, fs["coefficients"], fact)
            con = m.Conic(kindname, coeffs, locus, nrm, st, en, name=name)
            self.origin[id(con)] = (con, t, fact)
            if nrm is not None:
                self.check_conic(con, nrm, None)
            return con
        if kind == "composite":
            if len(t.args) != 1 or t.args[0].kind != "list" or not t.args[0].args:
                raise self.err("composite takes one list of lines and conic arcs", t, fact)
            segs = []
            for a in t.args[0].args:
                if a.kind == "atom" and a.value in self.facts and self.facts[a.value].kind == "line":
                    segs.append(self.line_ref(a, fact))
                elif a.kind == "term" and a.value == "line":
                    segs.append(self.line_ref(a, fact))
                else:
                    c = self.curve_ref(a, fact, depth + 1)
                    if not (isinstance(c, m.Conic) and c.is_arc):
                        raise self.err("a composite curve holds lines and conic arcs (with start and end)",
                                       a, fact)
                    segs.append(c)
            comp = m.Composite(tuple(segs), name=name)
            self.origin[id(comp)] = (comp, t, fact)
            self.check_composite(comp, t, fact)
            return comp
        raise self.err(f"unknown curve {kind}", t, fact)  # pragma: no cover

    def check_polygon(self, poly: m.Polygon, t, fact):
        lines = poly.lines
        for i, ln in enumerate(lines):
            nxt = lines[(i + 1) % len(lines)]
            if np.linalg.norm(ln.end - nxt.start) > self.tol:
                which = "the first" if i == len(lines) - 1 else f"line {i + 2}"
                raise self.err(f"polygon is open: line {i + 1} ends at {_fmt(ln.end)} but {which} "
                               f"starts at {_fmt(nxt.start)}", t, fact)
        pts = poly.points
        # the best-fit plane (not Newell's normal, which vanishes for a figure eight whose lobes
        # cancel): collinear points, then planarity, then crossings, then the area
        rel = pts - pts.mean(axis=0)
        _, sv, vt = np.linalg.svd(rel, full_matrices=False)
        if not sv[1] > self.tol:
            raise self.err("polygon has no area (its points are collinear)", t, fact)
        n = vt[2]
        off = float(np.max(np.abs(rel @ n)))
        if off > self.tol * 10:
            raise self.err(f"polygon is not planar (a point is {off:.3g} off its plane)", t, fact)
        x, y, _ = g.plane_frame(n)
        p2 = np.stack([(pts - pts[0]) @ x, (pts - pts[0]) @ y], axis=1)
        try:
            hit = g.polygon_self_intersection(p2, self.tol)
        except SceneError as e:
            raise self.err(e.message, t, fact) from None
        if hit is not None:
            i, j = hit
            raise self.err(f"polygon intersects itself (lines {i + 1} and {j + 1})", t, fact)
        area = 0.5 * float(np.sum(p2[:, 0] * np.roll(p2[:, 1], -1) - np.roll(p2[:, 0], -1) * p2[:, 1]))
        if abs(area) <= self.tol * self.tol:
            raise self.err("polygon has no area", t, fact)

    def check_conic_type(self, kind: str, c: list[float], t: Term, fact) -> None:
        """Coefficients that do not describe ``kind`` (the sign of B^2 - 4AC, with the thresholds
        of :func:`sp.geometry.conic_points`), checked where the conic is defined: this needs no
        plane."""
        A, B, C = c[:3]
        scale = max(abs(v) for v in c) or 1.0
        disc = B * B - 4 * A * C
        if kind == "ellipse" and not disc < -1e-9 * scale * scale:
            raise self.err("coefficients do not describe an ellipse (B^2 - 4AC must be < 0)", t, fact)
        if kind == "parabola" and abs(disc) > 1e-6 * scale * scale:
            raise self.err("coefficients do not describe a parabola (B^2 - 4AC must be 0)", t, fact)
        if kind == "hyperbola" and not disc > 1e-9 * scale * scale:
            raise self.err("coefficients do not describe a hyperbola (B^2 - 4AC must be > 0)", t, fact)
        if kind == "ellipse":
            try:  # an empty or degenerate ellipse, whatever its plane
                g.conic_points(m.Conic("ellipse", c, (0.0, 0.0, 0.0)), (0.0, 0.0, 1.0), 8)
            except ValueError as e:
                raise self.err(str(e), t, fact) from None

    def curve_err(self, msg: str, curve, user: tuple | None) -> SceneError:
        """An error about ``curve`` itself, at the place where the curve is defined; ``user`` is
        ``(term, fact)`` of the solid whose plane the curve takes (named in the message)."""
        obj, t, fact = self.origin.get(id(curve), (None, None, None))
        if obj is not curve:
            t, fact = None, None
        if user is not None:
            ut, uf = user
            fname = uf.name if isinstance(uf, Fact) else uf
            if t is None:
                t, fact = ut, uf
            elif fact is not uf:
                msg += f" (in the plane that '{fname}' on line {ut.line} gives it)"
        return self.err(msg, t, fact)

    def check_conic(self, con: m.Conic, normal, user: tuple | None):
        try:
            g.conic_points(con, normal, 64)
        except ValueError as e:
            raise self.curve_err(str(e), con, user) from None

    def check_composite(self, comp: m.Composite, t, fact):
        ends = []
        for s in comp.curves:
            ends.append((s.start, s.end))
        for i, (a, b) in enumerate(ends):
            nxt = ends[(i + 1) % len(ends)][0]
            if np.linalg.norm(b - nxt) > self.tol * 10:
                raise self.err(f"composite curve is open after its item {i + 1}", t, fact)

    # --- solids

    def solid_fact(self, f: Fact):
        """The node a solid fact defines, evaluated with an explicit stack."""
        if f.name in self.solids:
            return self.solids[f.name]
        busy: dict[str, Fact] = {}
        values: list = []
        # ops: ('eval', term, fact, is_top) | ('bool', term, fact, is_top) | ('done', fact)
        stack: list[tuple] = [("fact", f, None)]
        while stack:
            op = stack.pop()
            kind = op[0]
            if kind == "fact":
                ff = op[1]
                if ff.name in self.solids:
                    values.append(self.solids[ff.name])
                    continue
                if ff.name in busy:
                    names = list(busy)
                    loop = names[names.index(ff.name):] + [ff.name]
                    if len(loop) > 12:  # a long cycle: its ends are enough to find it
                        loop = loop[:5] + [f"... ({len(loop) - 10} more) ..."] + loop[-5:]
                    chain = " -> ".join(loop)
                    at = op[2] or ff
                    raise self.err(f"reference cycle: {chain}", at, op[3] if len(op) > 3 else ff)
                busy[ff.name] = ff
                self.attrs[ff.name] = self.extras(ff)
                stack.append(("done", ff))
                stack.append(("eval", ff.args[0], ff, True))
            elif kind == "done":
                ff = op[1]
                node = values[-1]
                self.solids[ff.name] = node
                del busy[ff.name]
            elif kind == "eval":
                t, ff, top = op[1], op[2], op[3]
                name = ff.name if top else None
                if t.kind == "atom":
                    ref = self.facts.get(t.value)
                    if ref is None:
                        raise self.err(f"undefined name '{t.value}'", t, ff)
                    if ref.kind != "solid":
                        what = "a line" if ref.kind == "line" else "a curve"
                        raise self.err(f"'{t.value}' is {what} where a solid is expected "
                                       f"(defined on line {ref.line})", t, ff)
                    self.referenced.add(t.value)
                    stack.append(("fact", ref, t, ff))
                elif t.kind == "term" and t.value in BOOLEANS:
                    if len(t.args) != 2:
                        raise self.err(f"{t.value} takes 2 operands, got {len(t.args)}", t, ff)
                    stack.append(("bool", t, ff, name))
                    stack.append(("eval", t.args[1], ff, False))
                    stack.append(("eval", t.args[0], ff, False))
                elif t.kind == "term" and t.value in PRIMS:
                    values.append(self.primitive(t, ff, name))
                elif t.kind == "term" and (t.value in CURVES or t.value == "line"):
                    raise self.err(f"a curve ({t.value}) where a solid is expected", t, ff)
                else:
                    raise self.err("expected a solid (union, intersection, difference, lexsolid, "
                                   f"revsolid or a name), got {t.describe()}", t, ff)
            elif kind == "bool":
                t, ff, name = op[1], op[2], op[3]
                b = values.pop()
                a = values.pop()
                d = 1 + max(self.depth.get(id(a), 0), self.depth.get(id(b), 0))
                if d > MAX_CSG_DEPTH:
                    raise self.err(f"Boolean operations nest more than {MAX_CSG_DEPTH} deep (counted "
                                   "through references); sp reads trees up to that depth", t, ff)
                node = BOOLEANS[t.value](a, b, name=name)
                self.depth[id(node)] = d
                values.append(node)
        return values[-1]

    def extras(self, f: Fact) -> tuple:
        attrs: list[m.Attribute] = []
        seen_attr = False
        for e in f.args[1:]:
            if e.kind == "term" and e.value == "envelope":
                continue
            if e.kind == "term" and e.value == "attributes":
                if seen_attr:
                    raise self.err("attributes(...) given twice", e, f)
                seen_attr = True
                if len(e.args) != 1 or e.args[0].kind != "list":
                    raise self.err("attributes takes one list: attributes([fastener, tool(socket_10)])",
                                   e, f)
                for a in e.args[0].args:
                    if a.kind == "atom":
                        attrs.append(m.Attribute(a.value))
                    elif a.kind == "term":
                        args = []
                        for x in a.args:
                            if x.kind == "atom":
                                args.append(x.value)
                            elif x.kind == "num":
                                args.append(float(x.value))
                            else:
                                raise self.err("an attribute's arguments are names or numbers", x, f)
                        attrs.append(m.Attribute(a.value, tuple(args)))
                    else:
                        raise self.err(f"an attribute is a name or name(args), not {a.describe()}", a, f)
                continue
            raise self.err(f"after the solid, a fact may hold envelope(...) and attributes([...]); "
                           f"got {e.describe()}", e, f)
        return tuple(attrs)

    def primitive(self, t: Term, fact: Fact, name):
        k = t.value
        a = t.args
        if k == "lexsolid":
            if len(a) != 4:
                raise self.err(f"lexsolid takes 4 arguments (a curve and the 3 numbers of its vector), "
                               f"got {len(a)}", t, fact)
            for x in a[1:]:
                self.not_a_number(x, fact)
                if x.kind != "num":
                    raise self.err(f"lexsolid's vector takes numbers, got {x.describe()}", x, fact)
            v = np.array([x.value for x in a[1:]])
            if not np.linalg.norm(v) > self.tol:
                raise self.err("extrusion vector has zero length", t, fact)
            curve = self.curve_ref(a[0], fact)
            self.check_lex_curve(curve, v, a[0], a[1], fact)
            return m.LexSolid(curve, v, name=name)
        if k == "revsolid":
            if len(a) != 4:
                raise self.err(f"revsolid takes 4 arguments (a line, a curve and 2 angles), got {len(a)}",
                               t, fact)
            axis = self.line_ref(a[0], fact)
            for x in a[2:]:
                self.not_a_number(x, fact)
                if x.kind != "num":
                    raise self.err(f"revsolid's angles are numbers, got {x.describe()}", x, fact)
            A, B = a[2].value, a[3].value
            if abs(B - A) > 2 * math.pi * (1 + 1e-12):
                raise self.err("revsolid turns more than a full revolution", t, fact)
            curve = self.curve_ref(a[1], fact)
            rs = m.RevSolid(axis, curve, A, B, name=name)
            self.check_rev(rs, t, fact)
            return rs
        if k == "block":
            fs = self.fields(t, fact, ("size", "corner", "xaxis", "zaxis"))
            size = self.vec(fs["size"], fact, "size")
            if not np.all(size > 0):
                raise self.err("block sizes must be positive", fs["size"], fact)
            x, z = self.axes_xz(fs, fact)
            return m.Block(size, self.vec(fs["corner"], fact, "corner"), x, z, name=name)
        if k == "wedge":
            fs = self.fields(t, fact, ("size", "topx", "corner", "xaxis", "zaxis"))
            size = self.vec(fs["size"], fact, "size")
            top = self.nums(fs["topx"], 1, fact, "topx")[0]
            if not np.all(size > 0) or not 0 <= top <= size[0]:
                raise self.err("wedge sizes must be positive and 0 <= topx <= size x", t, fact)
            x, z = self.axes_xz(fs, fact)
            return m.Wedge(size, top, self.vec(fs["corner"], fact, "corner"), x, z, name=name)
        if k == "cylinder":
            fs = self.fields(t, fact, ("height", "radius", "center", "axis"))
            h = self.finite_pos(self.nums(fs["height"], 1, fact, "height")[0], fs["height"], fact, "height")
            r = self.finite_pos(self.nums(fs["radius"], 1, fact, "radius")[0], fs["radius"], fact, "radius")
            ax = self.nonzero(self.vec(fs["axis"], fact, "axis"), fs["axis"], fact, "axis")
            return m.Cylinder(h, r, self.vec(fs["center"], fact, "center"), ax, name=name)
        if k == "cone":
            fs = self.fields(t, fact, ("height", "radius", "topradius", "center", "axis"))
            h = self.finite_pos(self.nums(fs["height"], 1, fact, "height")[0], fs["height"], fact, "height")
            r = self.finite_pos(self.nums(fs["radius"], 1, fact, "radius")[0], fs["radius"], fact, "radius")
            r2 = self.nums(fs["topradius"], 1, fact, "topradius")[0]
            if not 0 <= r2 <= r:
                raise self.err("cone topradius must be between 0 and radius", fs["topradius"], fact)
            ax = self.nonzero(self.vec(fs["axis"], fact, "axis"), fs["axis"], fact, "axis")
            return m.ConeFrustum(h, r, r2, self.vec(fs["center"], fact, "center"), ax, name=name)
        if k == "sphere":
            fs = self.fields(t, fact, ("radius", "center"))
            r = self.finite_pos(self.nums(fs["radius"], 1, fact, "radius")[0], fs["radius"], fact, "radius")
            return m.Sphere(r, self.vec(fs["center"], fact, "center"), name=name)
        if k == "torus":
            fs = self.fields(t, fact, ("major", "minor", "center", "axis"))
            R = self.finite_pos(self.nums(fs["major"], 1, fact, "major")[0], fs["major"], fact, "major")
            r = self.finite_pos(self.nums(fs["minor"], 1, fact, "minor")[0], fs["minor"], fact, "minor")
            if not r < R:
                raise self.err("torus minor radius must be smaller than the major radius", t, fact)
            ax = self.nonzero(self.vec(fs["axis"], fact, "axis"), fs["axis"], fact, "axis")
            return m.Torus(R, r, self.vec(fs["center"], fact, "center"), ax, name=name)
        if k == "ellipsoid":
            fs = self.fields(t, fact, ("lengths", "center", "xaxis", "zaxis"))
            L = self.vec(fs["lengths"], fact, "lengths")
            if not np.all(L > 0):
                raise self.err("ellipsoid lengths must be positive", fs["lengths"], fact)
            x, z = self.axes_xz(fs, fact)
            return m.Ellipsoid(L, self.vec(fs["center"], fact, "center"), x, z, name=name)
        raise self.err(f"unknown solid {k}", t, fact)  # pragma: no cover

    def axes_xz(self, fs, fact):
        x = self.nonzero(self.vec(fs["xaxis"], fact, "xaxis"), fs["xaxis"], fact, "xaxis")
        z = self.nonzero(self.vec(fs["zaxis"], fact, "zaxis"), fs["zaxis"], fact, "zaxis")
        if np.linalg.norm(np.cross(g.unit(x), g.unit(z))) < 1e-9:
            raise self.err("xaxis and zaxis are parallel", fs["xaxis"], fact)
        return x, z

    def check_segments(self, curve, normal, user) -> None:
        """A composite's conic arcs one by one, so that an arc that is wrong in the plane the solid
        gives it is named itself."""
        if isinstance(curve, m.Composite):
            for seg in curve.curves:
                if isinstance(seg, m.Conic):
                    self.check_conic(seg, g.unit(seg.normal if seg.normal is not None else normal), user)

    def check_lex_curve(self, curve, v, t, vt, fact):
        """``t``: the curve argument of the lexsolid, ``vt``: the first number of its vector."""
        user = (t, fact)
        self.check_segments(curve, v, user)
        try:
            n = g.curve_normal(curve, v)
        except ValueError as e:
            raise self.curve_err(str(e), curve, user) from None
        if abs(float(np.dot(g.unit(v), n))) < 1e-9:
            raise self.err("extrusion vector lies in the curve's plane", vt, fact)
        if isinstance(curve, m.Conic):
            self.check_conic(curve, n, user)
        if isinstance(curve, m.Composite):
            try:
                pts = g.curve_loop(curve, n, 64)
            except ValueError as e:
                raise self.curve_err(str(e), curve, user) from None
            d = (pts - pts[0]) @ n
            if np.max(np.abs(d)) > self.tol * 10 + 1e-9 * np.ptp(pts):
                raise self.curve_err("composite curve is not planar", curve, user)
            self.check_simple_loop(pts, n, curve, user)

    def check_simple_loop(self, pts, n, curve, user) -> None:
        """A composite curve (sampled) must not cross itself."""
        x, y, _ = g.plane_frame(n)
        rel = pts - pts[0]
        try:
            hit = g.polygon_self_intersection(np.stack([rel @ x, rel @ y], axis=1), self.tol)
        except SceneError as e:
            raise self.curve_err(e.message, curve, user) from None
        if hit is not None:
            raise self.curve_err("composite curve intersects itself", curve, user)

    def check_rev(self, rs: m.RevSolid, t, fact):
        d = rs.axis.vector / np.linalg.norm(rs.axis.vector)
        try:
            n = g.revsolid_plane_normal(rs)
        except ValueError as e:
            raise self.err(str(e), t, fact) from None
        c = rs.curve
        if isinstance(c, (m.Circle, m.Conic)) and c.normal is not None:
            if abs(float(np.dot(g.unit(c.normal), d))) > 1e-9:
                raise self.err("revolved curve's plane does not contain the axis", t, fact)
        self.check_segments(c, n, (t, fact))
        try:
            cn = g.curve_normal(c, n)
            pts = g.curve_loop(c, n, 128)
        except ValueError as e:
            raise self.curve_err(str(e), c, (t, fact)) from None
        if abs(float(np.dot(cn, d))) > 1e-9 or abs(float(np.dot(pts[0] - rs.axis.start, cn))) > self.tol * 10:
            raise self.err("revolved curve's plane does not contain the axis", t, fact)
        if isinstance(c, m.Composite):
            self.check_simple_loop(pts, cn, c, (t, fact))
        rel = pts - rs.axis.start
        side = rel @ np.cross(cn, d)
        if np.min(side) < -self.tol * 10 and np.max(side) > self.tol * 10:
            raise self.err("revolved curve crosses its axis", t, fact)

    # --- assembly

    def assembly(self) -> m.Assembly:
        for f in self.order:
            if f.kind == "line":
                self.line_fact(f)
        for f in self.order:
            if f.kind == "curve" and isinstance(f.args[0], Term) and f.args[0].value == "polygon":
                self.curve_fact(f)
        for f in self.order:
            if f.kind == "solid":
                self.solid_fact(f)
        for f in self.order:  # curves no solid uses are still checked (as far as they go alone)
            if f.kind == "curve" and f.name not in self.curves:
                self.curve_fact(f)
        if self.partlist is not None:
            names = []
            for a in self.partlist.args[0].args:
                f = self.facts.get(a.value)
                if f is None:
                    raise self.err(f"partlist names '{a.value}', which is not defined", a, self.partlist)
                if f.kind != "solid":
                    raise self.err(f"partlist names '{a.value}', which is not a solid", a, self.partlist)
                if a.value in names:
                    raise self.err(f"partlist names '{a.value}' twice", a, self.partlist)
                names.append(a.value)
            if not names:
                raise self.err("partlist is empty", self.partlist, self.partlist)
        else:
            names = [f.name for f in self.order if f.kind == "solid" and f.name not in self.referenced]
        if not names:
            raise SceneError("no parts: the file defines no solid", path=self.src.path)
        for f in self.order:
            if f.kind == "solid" and f.name not in names and self.attrs.get(f.name):
                log.warning("%s:%d: attributes of '%s' are ignored (it is not a part)",
                            self.src.path, f.line, f.name)
        for n in names:
            k = len(m.primitives(self.solids[n]))
            if k > MAX_CSG_PRIMITIVES:
                raise self.err(f"part '{n}' has {k} primitives; sp reads up to {MAX_CSG_PRIMITIVES} per part",
                               self.facts[n], self.facts[n])
        parts = tuple(m.Part(n, solid=self.solids[n], attributes=self.attrs.get(n, ())) for n in names)
        return m.Assembly(parts, units=self.units, source=self.src.path)


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"

