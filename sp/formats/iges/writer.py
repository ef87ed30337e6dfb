"""Write an :class:`~sp.model.Assembly` as fixed-format ASCII IGES (the CSG subset that
:mod:`sp.formats.iges.translate` reads).

The file: 80-column records; Start, Global (all 26 fields, units, scale 1.0), Directory Entry,
Parameter Data (lines wrapped after a delimiter at column 64, the DE back pointer in columns 65-72)
and Terminate sections; children are written before the entities that use them.

What is written:

- each part as a 308 subfigure definition named after the part, holding the part's tree, and a 408
  instance of it (translation 0, scale 1) carrying the part's attributes as 406 form 27 (generic
  data) properties;
- every named entity of the tree with a 406 form 15 name property, so names survive a round trip;
- a named Boolean node as its own 180 (an unnamed one is folded into its parent's postfix list);
- primitives with their own numbers, in the model frame (no 124);
- a line as a 110; a polygon as a 102 of 110s; a circle as a 100 centred at the origin of a 124
  whose rotation is the plane frame of its normal (:func:`sp.geometry.plane_frame`) and whose
  translation is the centre; a conic as a 104 in IGES standard position (an ellipse or hyperbola
  ``A x^2 + C y^2 + F = 0``, a parabola ``C y^2 + D x = 0``) under a 124 that places that frame;
  a conic already in standard position in its plane frame keeps its own coefficients (a parabola
  ``A x^2 + E y = 0`` turns a quarter, exactly); a composite curve as a 102 of 110s and 104s. A
  curve without a normal gets the plane its solid implies (perpendicular to a lexsolid's vector,
  through a revsolid's axis);
- a lexsolid as a 164 (L = |vector|, unit direction), a revsolid as a 162 form 1 (closed curve)
  with the unit direction of its axis line;
- where IGES has no field for a model number, a 406 form 27 (generic data) property carries it:
  ``sp_normal`` on a circle or conic with an explicit normal (so that it does not read back as the
  implied normal, None), ``sp_axis`` on a 162 whose axis line is not of unit length (its end
  point). Other readers ignore them.

Numbers are written with full precision (``repr``, upper-case ``E``), and where the reader computes
a value from two written numbers (``L * direction``, ``fraction * 2 pi``, a conic end point in its
plane frame) the written number is chosen, to the last bit, so that the reader's arithmetic gives
the model's float back. A model without units is written with units flag 3 named ``UNITLESS``.
The date fields hold a fixed date unless ``timestamp`` is given, so that one model always gives
the same bytes.

What IGES cannot say, so that it reads back as the same geometry but not as an equal model: a
revsolid that starts at an angle other than 0 (its curve is turned to the start angle; IGES turns
from where the curve is) or turns a negative angle; a full turn written with equal non-zero
angles (it reads back as 0, 0); a conic that is not in standard position in its plane frame (it
reads back in standard position); a composite curve of lines only (it reads back as a polygon);
a mesh part (refused). The model conic plane rule and the exact normal are otherwise kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import IgesError
from .entities import SP_AXIS, SP_NORMAL, TWO_PI, UNITLESS

__all__ = ["dumps", "write"]

#: The CSG primitives: their IGES type and the model fields in IGES parameter order.
_PRIMITIVE_FIELDS = {
    m.Block: (150, ("size", "corner", "x_axis", "z_axis")),
    m.Wedge: (152, ("size", "top_x", "corner", "x_axis", "z_axis")),
    m.Cylinder: (154, ("height", "radius", "center", "axis")),
    m.ConeFrustum: (156, ("height", "radius", "top_radius", "center", "axis")),
    m.Sphere: (158, ("radius", "center")),
    m.Torus: (160, ("major", "minor", "center", "axis")),
    m.Ellipsoid: (168, ("lengths", "center", "x_axis", "z_axis")),
}
_UNITS = {"inch": (1, "INCH"), "mm": (2, "MM"), "cm": (10, "CM"), "m": (6, "M"), None: (3, UNITLESS)}
DEFAULT_TIMESTAMP = "19850101.000000"
_DEP = "00010000"      # physically dependent geometry
_INDEP = "00000000"
_DEF = "00000200"      # independent definition (308)
_PROP = "00010200"     # dependent definition (406)


@dataclass
class _Entity:
    type: int
    params: list[str]
    form: int = 0
    status: str = _DEP
    transform: int = 0
    label: str = ""
    props: list[int] = field(default_factory=list)


def _real(x) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise IgesError(f"cannot write the non-finite number {x!r} to IGES")
    r = repr(x)
    if "e" in r:
        mant, exp = r.split("e")
        if "." not in mant:
            mant += ".0"
        r = f"{mant}E{exp}"
    return r


def _holl(s: str) -> str:
    return f"{len(s)}H{s}"


def _exact(f, target: float, x0: float, steps: int = 64) -> float:
    """A float near ``x0`` for which ``f(x) == target`` exactly (``x0`` if none is near)."""
    if f(x0) == target:
        return x0
    lo = hi = x0
    for _ in range(steps):
        lo = math.nextafter(lo, -math.inf)
        if f(lo) == target:
            return lo
        hi = math.nextafter(hi, math.inf)
        if f(hi) == target:
            return hi
    return x0


def _unitish(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not n > 0 or not math.isfinite(n):
        raise IgesError("a normal or axis is a zero vector")
    if abs(n - 1.0) <= 4e-16:
        return v
    return v / n


def _is_signed_permutation(R) -> bool:
    return bool(np.all(np.isin(R, (-1.0, 0.0, 1.0))) and np.all(np.count_nonzero(R, axis=1) == 1))


def _plain_name(name: str) -> str | None:
    """The name the reader makes of a subfigure's name: a plain .sp name (see sp.model.plain_name)."""
    from ...model import plain_name
    return plain_name(name)


def _ascii(name: str, what: str) -> str:
    if not all(32 <= ord(ch) < 127 for ch in name):
        raise IgesError(f"{what} {name!r} is not plain ASCII, which IGES strings must be")
    return name


class Writer:
    """One file being written: its entities (``ents``), added solid by solid and curve by curve, then
    the text (:meth:`text`)."""

    def __init__(self):
        self.ents: list[_Entity] = []
        self.solid_de: dict[int, int] = {}
        self.curve_de: dict[tuple, int] = {}
        self.max_coord = 0.0

    # --- entities

    def add(self, e: _Entity) -> int:
        self.ents.append(e)
        return 2 * len(self.ents) - 1

    def r(self, x) -> str:
        x = float(x)
        if math.isfinite(x):
            self.max_coord = max(self.max_coord, abs(x))
        return _real(x)

    def generic(self, e: _Entity, key: str, values) -> _Entity:
        """Attach a 406 form 27 (generic data) property ``key`` holding real ``values``."""
        vals = [str(2 * len(values) + 2), _holl(key), str(len(values))]
        for v in values:
            vals += ["2", _real(v)]
        e.props.append(self.add(_Entity(406, vals, form=27, status=_PROP)))
        return e

    def named(self, e: _Entity, name: str | None) -> _Entity:
        if name:
            _ascii(name, "name")
            e.props.append(self.add(_Entity(406, ["1", _holl(name)], form=15, status=_PROP)))
            e.label = name[:8]
        return e

    # --- curves

    def curve(self, c, ctx) -> int:
        key = (id(c), None if ctx is None else np.asarray(ctx, dtype=np.float64).tobytes())
        de = self.curve_de.get(key)
        if de is not None:
            return de
        if isinstance(c, m.Line):
            de = self.add(self.named(_Entity(110, [self.r(v) for v in (*c.start, *c.end)]), c.name))
        elif isinstance(c, m.Polygon):
            kids = [self.curve(ln, None) for ln in c.lines]
            de = self.add(self.named(_Entity(102, [str(len(kids))] + [str(k) for k in kids]), c.name))
        elif isinstance(c, m.Composite):
            kids = []
            for s in c.curves:
                if not isinstance(s, (m.Line, m.Conic)):
                    raise IgesError(f"composite curve {c.name or ''!r} holds a {type(s).__name__}; a "
                                    "composite curve holds lines and conic arcs")
                kids.append(self.curve(s, ctx))
            de = self.add(self.named(_Entity(102, [str(len(kids))] + [str(k) for k in kids]), c.name))
        elif isinstance(c, m.Circle):
            if not c.radius > 0:
                raise IgesError(f"circle {c.name or ''!r} has radius {c.radius!r}")
            R = self.frame(c.normal, ctx, c)
            t = self.matrix(R, c.center)
            rr = self.r(c.radius)
            e = _Entity(100, ["0.0", "0.0", "0.0", rr, "0.0", rr, "0.0"], transform=t)
            if c.normal is not None:
                self.generic(e, SP_NORMAL, c.normal)
            de = self.add(self.named(e, c.name))
        elif isinstance(c, m.Conic):
            de = self.conic(c, ctx)
        else:
            raise IgesError(f"cannot write a {type(c).__name__} as an IGES curve")
        self.curve_de[key] = de
        return de

    def frame(self, normal, ctx, c) -> np.ndarray:
        n = normal if normal is not None else ctx
        if n is None:
            raise IgesError(f"{type(c).__name__.lower()} {c.name or ''!r} has no normal and no solid "
                            "gives it a plane")
        x, y, _ = g.plane_frame(n)
        return np.column_stack([x, y, _unitish(n)])

    def matrix(self, R, t) -> int:
        vals = []
        for i in range(3):
            vals += [self.r(R[i, 0]), self.r(R[i, 1]), self.r(R[i, 2]), self.r(t[i])]
        form = 0 if np.linalg.det(R) > 0 else 1
        return self.add(_Entity(124, vals, form=form, status=_INDEP))

    def conic(self, c: m.Conic, ctx) -> int:
        frame = self.frame(c.normal, ctx, c)
        try:
            R, T, coeffs = _standard_position(c, frame)
        except (ValueError, np.linalg.LinAlgError) as e:
            raise IgesError(f"conic {c.name or ''!r}: {e}") from None
        if c.start is None:
            if c.kind != "ellipse":
                raise IgesError(f"a {c.kind} conic needs start and end points")
            A, C, F = coeffs[0], coeffs[2], coeffs[5]
            if not (A > 0 and C > 0 and F < 0) and not (A < 0 and C < 0 and F > 0):
                raise IgesError(f"conic {c.name or ''!r}: the coefficients describe no ellipse")
            ends = [(math.sqrt(-F / A), 0.0)] * 2
        else:
            ends = [self.in_frame(R, T, q) for q in (c.start, c.end)]
        t = self.matrix(R, T)
        form = {"ellipse": 1, "hyperbola": 2, "parabola": 3}[c.kind]
        params = [self.r(v) for v in coeffs] + ["0.0"]
        for u, v in ends:
            params += [self.r(u), self.r(v)]
        e = _Entity(104, params, form=form, transform=t)
        if c.normal is not None:
            self.generic(e, SP_NORMAL, c.normal)
        return self.add(self.named(e, c.name))

    def in_frame(self, R, T, q) -> tuple[float, float]:
        """The plane-frame coordinates (u, v) of the world point ``q`` such that the reader's
        ``R @ (u, v, 0) + T`` gives ``q`` back, bit for bit where that is possible."""
        d = np.asarray(q, dtype=np.float64) - T
        uv = [float(d @ R[:, 0]), float(d @ R[:, 1])]
        if _is_signed_permutation(R):
            for i in range(3):
                j = int(np.flatnonzero(R[i])[0])
                if j < 2:
                    s, ti, qi = float(R[i, j]), float(T[i]), float(q[i])
                    uv[j] = _exact(lambda x, ti=ti, s=s: ti + s * x, qi, (qi - ti) * s)
        return uv[0], uv[1]

    # --- solids

    def solid(self, root) -> int:
        stack: list[tuple[object, bool]] = [(root, False)]
        while stack:
            n, ready = stack.pop()
            if id(n) in self.solid_de:
                continue
            if ready:
                self.solid_de[id(n)] = self.emit(n)
                continue
            stack.append((n, True))
            if isinstance(n, m.Boolean):
                for kind, x in reversed(self.postfix(n)):
                    if kind == "operand" and id(x) not in self.solid_de:
                        stack.append((x, False))
        return self.solid_de[id(root)]

    @staticmethod
    def postfix(n) -> list[tuple[str, object]]:
        """The postfix list of the Boolean node ``n`` with its unnamed Boolean descendants folded
        in: ("operand", node) and ("op", code) items."""
        out: list[tuple[str, object]] = []
        stack: list[tuple[object, bool]] = [(n, False)]
        while stack:
            x, done = stack.pop()
            if done:
                out.append(("op", {m.Union: 1, m.Intersection: 2, m.Difference: 3}[type(x)]))
            elif x is n or (isinstance(x, m.Boolean) and x.name is None):
                stack.extend(((x, True), (x.b, False), (x.a, False)))
            else:
                out.append(("operand", x))
        return out

    def emit(self, n) -> int:
        r = self.r
        if isinstance(n, m.Boolean):
            items = [str(-self.solid_de[id(x)]) if k == "operand" else str(x) for k, x in self.postfix(n)]
            return self.add(self.named(_Entity(180, [str(len(items))] + items), n.name))
        if isinstance(n, m.LexSolid):
            v = np.asarray(n.vector, dtype=np.float64)
            L = float(np.linalg.norm(v))
            if not L > 0 or not math.isfinite(L):
                raise IgesError(f"lexsolid {n.name or ''!r} has a zero extrusion vector")
            d = [_exact(lambda x, L=L: L * x, float(vi), float(vi) / L) for vi in v]
            c = self.curve(n.curve, v)
            return self.add(self.named(_Entity(164, [str(c), r(L)] + [r(x) for x in d]), n.name))
        if isinstance(n, m.RevSolid):
            return self.revsolid(n)
        fields = _PRIMITIVE_FIELDS.get(type(n))
        if fields is not None:
            etype, names = fields
            vals: list[float] = []
            for k in names:
                v = getattr(n, k)
                vals.extend(v if isinstance(v, np.ndarray) else (v,))
            return self.add(self.named(_Entity(etype, [r(x) for x in vals]), n.name))
        raise IgesError(f"cannot write a {type(n).__name__} as an IGES solid")

    def revsolid(self, n: m.RevSolid) -> int:
        axis, curve = n.axis, n.curve
        if n.full_turn:
            frac = 1.0
        else:
            a, b = sorted((n.start_angle, n.end_angle))
            sweep = b - a
            if a != 0.0 and sweep < TWO_PI:
                # IGES turns from where the curve is: turn the curve (and the axis) to angle a
                p0 = axis.start
                T = np.eye(4)
                T[:3, :3] = g.quat_matrix(g.quat_from_axis_angle(axis.vector, a))
                T[:3, 3] = p0 - T[:3, :3] @ p0
                moved = g.transformed(n, T)
                axis, curve = moved.axis, moved.curve
            frac = 1.0 if sweep >= TWO_PI else _exact(lambda f: f * TWO_PI, sweep, sweep / TWO_PI)
        try:
            ctx = g.revsolid_plane_normal(m.RevSolid(axis, curve, 0.0, 0.0))
        except ValueError as e:
            raise IgesError(f"revsolid {n.name or ''!r}: {e}") from None
        c = self.curve(curve, ctx)
        p0 = axis.start
        d = _unitish(axis.end - p0)
        r = self.r
        params = [str(c), r(frac)] + [r(x) for x in p0] + [r(x) for x in d]
        e = _Entity(162, params, form=1)
        if not np.array_equal(p0 + d, axis.end):
            self.generic(e, SP_AXIS, axis.end)
        return self.add(self.named(e, n.name))

    # --- parts

    def part(self, p: m.Part) -> None:
        _ascii(p.name, "part name")
        if p.solid is None:
            raise IgesError(f"part '{p.name}' is a mesh; IGES export holds CSG parts only (write the "
                            "assembly as meshes instead)")
        root = self.solid(p.solid)
        d308 = self.add(_Entity(308, ["0", _holl(p.name), "1", str(root)], status=_DEF, label=p.name[:8]))
        props = [self.attribute(a) for a in p.attributes]
        if _plain_name(p.name) != p.name:  # the reader keeps a 406 form 15 name as it is (issue 16)
            props.insert(0, self.add(_Entity(406, ["1", _holl(p.name)], form=15, status=_PROP)))
        self.add(_Entity(408, [str(d308), "0.0", "0.0", "0.0", "1.0"], status=_INDEP,
                         label=p.name[:8], props=props))

    def attribute(self, a: m.Attribute) -> int:
        _ascii(a.name, "attribute")
        vals: list[str] = []
        for x in a.args:
            if isinstance(x, str):
                vals += ["3", _holl(_ascii(x, "attribute argument"))]
            elif isinstance(x, (int, float)) and not isinstance(x, bool):
                vals += ["2", _real(x)]
            else:
                raise IgesError(f"attribute {a.name!r}: cannot write the argument {x!r}")
        n = len(a.args)
        return self.add(_Entity(406, [str(2 * n + 2), _holl(a.name), str(n)] + vals, form=27, status=_PROP))

    # --- the file

    def text(self, asm: m.Assembly, file_name: str, timestamp: str) -> str:
        flag, unit = _UNITS[asm.units]
        product = Path(asm.source).stem if asm.source else "sp model"
        _ascii(product, "product name")
        _ascii(file_name, "file name")
        s_lines = [f"sp strategy planner: {len(asm.parts)} CSG part(s) as IGES 5.3 fixed ASCII",
                   "(entities 100-168, 180, 308, 406, 408; one 308/408 pair per part)"]
        res = 1e-9 * max(1.0, self.max_coord)
        gfields = [
            _holl(","), _holl(";"), _holl(product), _holl(file_name) if file_name else "",
            _holl("sp strategy planner"), _holl("sp-iges 1.0"), "32", "38", "6", "308", "15",
            _holl(product), "1.0", str(flag), _holl(unit), "1", "1.0", _holl(timestamp), _real(res),
            _real(self.max_coord), _holl("sp"), "", "11", "0", _holl(timestamp), "",
        ]
        g_lines = _wrap([f + "," for f in gfields[:-1]] + [gfields[-1] + ";"], 72)
        d_lines: list[str] = []
        p_lines: list[str] = []
        for i, e in enumerate(self.ents):
            de = 2 * i + 1
            toks = [str(e.type)] + e.params
            if e.props:
                toks += ["0", str(len(e.props))] + [str(q) for q in e.props]
            rec = _wrap([t + "," for t in toks[:-1]] + [toks[-1] + ";"], 64)
            ptr = len(p_lines) + 1
            for ln in rec:
                p_lines.append(f"{ln:<64}{de:>8}P{len(p_lines) + 1:>7}")
            label = e.label[:8]
            d_lines.append(f"{e.type:>8}{ptr:>8}{0:>8}{0:>8}{0:>8}{0:>8}{e.transform:>8}{0:>8}"
                           f"{e.status:>8}D{de:>7}")
            d_lines.append(f"{e.type:>8}{0:>8}{0:>8}{len(rec):>8}{e.form:>8}{'':>8}{'':>8}{label:>8}"
                           f"{0:>8}D{de + 1:>7}")
        out = [f"{t:<72}S{k:>7}" for k, t in enumerate(s_lines, 1)]
        out += [f"{t:<72}G{k:>7}" for k, t in enumerate(g_lines, 1)]
        out += d_lines + p_lines
        out.append(f"S{len(s_lines):>7}G{len(g_lines):>7}D{len(d_lines):>7}P{len(p_lines):>7}"
                   f"{'':40}T{1:>7}")
        return "\n".join(out) + "\n"


def _standard_position(c: m.Conic, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple]:
    """The 124 rotation ``R`` (columns: definition x, y and the plane normal), translation ``T``
    and coefficients of ``c`` in IGES standard position: an ellipse or hyperbola centred at the
    definition origin with its axes along x and y (``A x^2 + C y^2 + F = 0``), a parabola with its
    vertex at the origin and its axis along x (``C y^2 + D x = 0``).

    A conic that is already in standard position in its plane frame keeps its coefficients (a
    parabola ``A x^2 + E y = 0`` is turned a quarter turn, exactly), so that it reads back bit for
    bit; any other is moved there numerically (the same curve, other numbers)."""
    A, B, C, D, E, F = (float(v) for v in c.coefficients)
    x, y, n = frame[:, 0], frame[:, 1], frame[:, 2]
    if c.kind != "parabola" and B == 0 and D == 0 and E == 0:
        return frame, c.locus, (A, 0.0, C, 0.0, 0.0, F)
    if c.kind == "parabola" and B == 0 and F == 0:
        if A == 0 and E == 0 and C != 0 and D != 0:
            return frame, c.locus, (0.0, 0.0, C, D, 0.0, 0.0)
        if C == 0 and D == 0 and A != 0 and E != 0:
            # axes x' = y, y' = -x: a point u x + v y has u = -y', v = x', so A u^2 + E v = 0 is
            # A y'^2 + E x' = 0
            return np.column_stack([y, -x, n]), c.locus, (0.0, 0.0, A, E, 0.0, 0.0)
    M2 = np.array([[A, B / 2], [B / 2, C]])
    lam, vec = np.linalg.eigh(M2)
    if c.kind == "parabola":
        iz = int(np.argmin(np.abs(lam)))
        w, v = vec[:, iz], vec[:, 1 - iz]
        lv = float(lam[1 - iz])
        Dv, Dw = D * v[0] + E * v[1], D * w[0] + E * w[1]
        if abs(Dw) < 1e-12 * max(abs(lv), 1.0) or abs(lv) < 1e-300:
            raise ValueError("degenerate parabola coefficients")
        s0 = -Dv / (2 * lv)
        r0 = (lv * s0 * s0 - F) / Dw
        origin = s0 * v + r0 * w
        ax, ay = w, v
        coeffs = (0.0, 0.0, lv, Dw, 0.0, 0.0)
    else:
        c0 = np.linalg.solve(2 * M2, -np.array([D, E]))
        Fp = F + 0.5 * (D * c0[0] + E * c0[1])
        i = 0
        if c.kind == "hyperbola" and not lam[0] * -Fp > 0:
            i = 1
        ax, ay = vec[:, i], vec[:, 1 - i]
        origin = c0
        coeffs = (float(lam[i]), 0.0, float(lam[1 - i]), 0.0, 0.0, float(Fp))
    dx = ax[0] * x + ax[1] * y
    dy = ay[0] * x + ay[1] * y
    if np.dot(np.cross(dx, dy), n) < 0:
        dy = -dy
    T = c.locus + origin[0] * x + origin[1] * y
    return np.column_stack([dx, dy, n]), T, coeffs


def _wrap(pieces: list[str], width: int) -> list[str]:
    """Lines of at most ``width`` characters; a piece (a parameter and its delimiter) starts a new
    line when it does not fit, and only a piece longer than a line (a long string) is split, filling
    each line to exactly ``width`` so that joining the lines gives it back."""
    lines: list[str] = []
    cur = ""
    for piece in pieces:
        if len(cur) + len(piece) <= width:
            cur += piece
            continue
        if len(piece) <= width:
            lines.append(cur)
            cur = piece
            continue
        space = width - len(cur)
        cur += piece[:space]
        rest = piece[space:]
        while rest:
            lines.append(cur)
            cur, rest = rest[:width], rest[width:]
    if cur:
        lines.append(cur)
    return lines


def dumps(assembly: m.Assembly, *, file_name: str = "", timestamp: str | None = None) -> str:
    """The IGES text of an assembly of CSG parts (see the module docstring). ``timestamp`` is the
    file date as ``YYYYMMDD.HHNNSS``."""
    if not assembly.parts:
        raise IgesError("the assembly has no parts to write")
    if assembly.units not in _UNITS:
        raise IgesError(f"unknown unit {assembly.units!r}")
    w = Writer()
    with np.errstate(all="ignore"):
        for p in assembly.parts:
            w.part(p)
    return w.text(assembly, file_name, timestamp or DEFAULT_TIMESTAMP)


def write(assembly: m.Assembly, path, **options) -> None:
    """Write ``assembly`` to ``path`` as IGES (atomically: a temporary file, then a rename)."""
    from ...io import atomic_write
    text = dumps(assembly, file_name=Path(path).name, **options)
    atomic_write(Path(path), text.encode("ascii"))
