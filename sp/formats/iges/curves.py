"""Curves and profiles (100, 102, 104, 106, 110; the closed profiles of 164 and 162): the part of
the translator (:class:`~sp.formats.iges.translate.Translator`) that builds curves, directly in
the space of the solid that uses them (the round-trip rules: :mod:`sp.formats.iges.translate`)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import IgesError
from .entities import CURVES, SP_NORMAL, TYPE_NAMES, Unsupported, skip_reason
from .layout import DirectoryEntry
from .params import REQUIRED, Params, mul, pt, scale_of, unitish

__all__ = ["CurveTranslation", "as_curve", "without_normals"]


class CurveTranslation:
    """The curve methods of the translator, a mixin: it uses the translator's ``entries``,
    ``params``, ``chain``, ``props``, ``name_of``, ``tol``, ``path``, ``warnings`` and the ids of the
    curves whose normal an ``sp_normal`` property gave (``_explicit``)."""

    def curve(self, de: int, M, depth: int = 0) -> list:
        """The curve entity ``de`` in the space of ``M`` (its own 124 chain applied first), as a
        list of segments: Line, Circle or Conic. Raises Unsupported for entities outside the
        subset."""
        e = self.entries[de]
        t = e.type
        if t not in CURVES:
            raise Unsupported(t, de, f"{skip_reason(t)}; a profile must be made of lines (110), "
                               "arcs (100), conics (104) and copious data (106)")
        Mf = mul(M, self.chain(de))
        p = self.params(de)
        name = self.name_of(de)
        with np.errstate(all="ignore"):
            if t == 110:
                if e.form != 0:
                    raise Unsupported(t, de, f"line form {e.form} is unbounded (a ray or an infinite line)")
                need = (REQUIRED,) * 3
                return [m.Line(pt(Mf, p.vec(1, "start", need)), pt(Mf, p.vec(4, "end", need)), name=name)]
            if t in (100, 104):
                c = self._arc(p, Mf, name) if t == 100 else self._conic(p, Mf, name)
                if M is None:
                    c = self._sp_normal(de, c)
                return [c]
            if t == 106:
                return self._copious(p, Mf, name)
            # 102
            if depth > 2:
                raise p.error("composite curves nested more than two deep")
            n = p.count(1, "number of constituents", 1)
            segs: list = []
            for k in range(2, 2 + n):
                c = p.pointer(k, f"constituent {k - 1}")
                if self.entries[c].type in (116, 132):
                    continue
                segs.extend(self.curve(c, Mf, depth + 1))
            if not segs:
                raise p.error("the composite curve has no curve constituents")
            return segs

    def sp_value(self, de: int, key: str) -> np.ndarray | None:
        """The three numbers of the ``key`` generic-data property (406 form 27) of ``de``."""
        for a in self.props(de)[1]:
            if a.name == key and len(a.args) == 3 and all(isinstance(x, float) for x in a.args):
                v = np.array(a.args)
                return v if np.all(np.isfinite(v)) else None
        return None

    def _sp_normal(self, de: int, c):
        """``c`` with the exact normal its ``sp_normal`` property gives (if it agrees with the
        curve's plane), remembered as explicit."""
        n = self.sp_value(de, SP_NORMAL)
        if n is None or not float(np.linalg.norm(n)) > 0:
            return c
        if float(np.linalg.norm(g.unit(n) - g.unit(c.normal))) > 1e-9:
            self.warnings.append(f"DE {de}: its sp_normal property does not match its plane; ignored")
            return c
        c = replace(c, normal=n)
        self._explicit.add(id(c))
        return c

    def _frame_normal(self, Mf) -> tuple[np.ndarray, float]:
        """The model normal of a curve defined in the XY plane of ``Mf``'s definition space, and the
        map's scale."""
        if Mf is None:
            return np.array([0.0, 0.0, 1.0]), 1.0
        s = scale_of(Mf)
        R = Mf[:3, :3]
        sign = 1.0 if np.linalg.det(R) > 0 else -1.0
        n = R[:, 2] * sign if s == 1.0 else R[:, 2] * (sign / s)
        return unitish(n), s

    def _arc(self, p: Params, Mf, name):
        zt = p.real(1, "ZT", 0.0)
        c = np.array([p.real(2, "centre x"), p.real(3, "centre y"), zt])
        a = np.array([p.real(4, "start x"), p.real(5, "start y"), zt])
        b = np.array([p.real(6, "end x"), p.real(7, "end y"), zt])
        r = math.hypot(a[0] - c[0], a[1] - c[1])
        if not r > 0:
            raise p.error("the arc's start point is its centre (radius 0)", 4)
        normal, s = self._frame_normal(Mf)
        centre = pt(Mf, c)
        rw = r * s
        if abs(a[0] - b[0]) <= 1e-12 * (1 + r) and abs(a[1] - b[1]) <= 1e-12 * (1 + r):
            return m.Circle(centre, rw, normal, name=name)
        return m.Conic("ellipse", (1.0, 0.0, 1.0, 0.0, 0.0, -rw * rw), centre, normal,
                       pt(Mf, a), pt(Mf, b), name=name)

    def _conic(self, p: Params, Mf, name):
        e = p.e
        co = np.array([p.real(k, "ABCDEF"[k - 1]) for k in range(1, 7)])
        zt = p.real(7, "ZT", 0.0)
        a = np.array([p.real(8, "start x"), p.real(9, "start y"), zt])
        b = np.array([p.real(10, "end x"), p.real(11, "end y"), zt])
        A, B, C = co[:3]
        q2 = A * C - B * B / 4
        scale = float(np.max(np.abs(co[:3]))) or 1.0
        kinds = {1: "ellipse", 2: "hyperbola", 3: "parabola"}
        if e.form in kinds:
            kind = kinds[e.form]
        else:
            kind = ("ellipse" if q2 > 1e-12 * scale * scale else
                    "hyperbola" if q2 < -1e-12 * scale * scale else "parabola")
        if not np.any(co[:3] != 0):
            raise p.error("coefficients A, B and C are all 0: not a conic", 1)
        normal, s = self._frame_normal(Mf)
        locus = pt(Mf, (0.0, 0.0, zt))
        if Mf is not None:
            x1, y1, _ = g.plane_frame(normal)
            R0, R1 = Mf[:3, 0], Mf[:3, 1]
            P = np.array([[x1 @ R0, x1 @ R1], [y1 @ R0, y1 @ R1]])
            if not np.allclose(P, np.eye(2), rtol=0, atol=1e-14):
                H = np.eye(3)
                H[:2, :2] = np.linalg.inv(P)
                Q = np.array([[A, B / 2, co[3] / 2], [B / 2, C, co[4] / 2], [co[3] / 2, co[4] / 2, co[5]]])
                Qn = H.T @ Q @ H
                co = np.array([Qn[0, 0], 2 * Qn[0, 1], Qn[1, 1], 2 * Qn[0, 2], 2 * Qn[1, 2], Qn[2, 2]])
                co[np.abs(co) < 1e-15 * (float(np.max(np.abs(co))) or 1.0)] = 0.0
        full = kind == "ellipse" and float(np.linalg.norm(a - b)) <= 1e-12 * (1 + float(np.linalg.norm(a)))
        if full:
            return m.Conic(kind, co, locus, normal, name=name)
        return m.Conic(kind, co, locus, normal, pt(Mf, a), pt(Mf, b), name=name)

    def _copious(self, p: Params, Mf, name) -> list:
        e = p.e
        if e.form not in (11, 12, 13, 63):
            raise Unsupported(106, e.de, f"copious data form {e.form} is "
                               f"{'a set of points' if e.form in (1, 2, 3) else 'annotation'}, not a curve")
        ip = p.int(1, "interpretation flag IP")
        per = {1: 2, 2: 3, 3: 6}.get(ip)
        if per is None:
            raise p.error(f"interpretation flag IP is {ip}; it must be 1, 2 or 3", 1)
        n = p.int(2, "number of points N")
        first = 4 if ip == 1 else 3
        if n < 2 or first + per * n > len(p):
            raise p.error(f"N = {n} points, but the record holds {max(0, (len(p) - first) // per)}", 2)
        zt = p.real(3, "ZT", 0.0) if ip == 1 else 0.0
        pts = []
        for j in range(n):
            k = first + per * j
            if ip == 1:
                q = (p.real(k, "x"), p.real(k + 1, "y"), zt)
            else:
                q = (p.real(k, "x"), p.real(k + 1, "y"), p.real(k + 2, "z"))
            pts.append(pt(Mf, q))
        if e.form == 63 and float(np.linalg.norm(pts[-1] - pts[0])) > self.tol:
            pts.append(pts[0])
        lines = []
        for q0, q1 in zip(pts, pts[1:]):
            if float(np.linalg.norm(q1 - q0)) > 0:
                lines.append(m.Line(q0, q1))
        if not lines:
            raise p.error("all points of the copious data coincide", 2)
        if len(lines) == 1 and not name:
            return lines
        return [_PolyMark(lines, name)]

    # ------------------------------------------------------------------------- profiles (164/162)

    def profile(self, de: int, owner: DirectoryEntry, closure=None) -> object:
        """The closed profile curve ``de`` of a 164 or 162 in the solid's definition space.

        ``closure(start, end)`` gives the segments that close an open curve (a chord by default).
        """
        segs = self.curve(de, None)
        name = self.name_of(de)
        flat: list = []
        for s in segs:
            if isinstance(s, _PolyMark):
                flat.extend(s.lines)
            else:
                flat.append(s)
        if len(flat) == 1 and isinstance(flat[0], m.Circle):
            return flat[0]
        if any(isinstance(s, m.Circle) for s in flat):
            raise self._perr(owner, de, "a full circle cannot be one piece of a longer profile")
        if len(flat) == 1 and isinstance(flat[0], m.Conic):
            c = flat[0]
            if closure is None or not c.is_arc:
                return c
        if len(segs) == 1 and isinstance(segs[0], _PolyMark) and segs[0].name:
            name = segs[0].name
        flat = self._chain(flat, owner, de)
        start, end = _ends(flat[0])[0], _ends(flat[-1])[1]
        gap = float(np.linalg.norm(end - start))
        if gap > self.tol:
            if closure is None:
                self.warnings.append(f"DE {owner.de}: the profile DE {de} is open; it is closed by a "
                                     "straight line")
            flat = self._chain(flat + (closure or _chord)(start, end, self.tol), owner, de)
            start, end = _ends(flat[0])[0], _ends(flat[-1])[1]
            gap = float(np.linalg.norm(end - start))
        elif closure is not None:
            self.warnings.append(f"DE {owner.de}: solid of revolution form 0 (closed to the axis) "
                                 f"with a closed profile DE {de}; the profile is used as it is")
        if 0 < gap <= self.tol:
            flat = self._snap_last(flat, start)
        if all(isinstance(s, m.Line) for s in flat):
            return m.Polygon(tuple(flat), name=name)
        return m.Composite(tuple(flat), name=name)

    def _perr(self, owner: DirectoryEntry, de: int, msg: str) -> IgesError:
        return IgesError(f"{TYPE_NAMES.get(owner.type, owner.type)} ({owner.type}): profile curve "
                         f"DE {de}: {msg}", path=self.path, line=owner.pd_line, entity=owner.where)

    def _chain(self, segs: list, owner: DirectoryEntry, de: int) -> list:
        """Check that consecutive segments join; lines are snapped onto their neighbours' ends so
        that the joins are exact."""
        out = list(segs)
        for k in range(len(out) - 1):
            a_end = _ends(out[k])[1]
            b_start = _ends(out[k + 1])[0]
            gap = float(np.linalg.norm(a_end - b_start))
            if gap > self.tol:
                raise self._perr(owner, de, f"piece {k + 1} ends at {_fmt(a_end)} but piece {k + 2} "
                                 f"starts at {_fmt(b_start)} (gap {gap:.3g})")
            if gap > 0:
                if isinstance(out[k + 1], m.Line):
                    out[k + 1] = m.Line(a_end, out[k + 1].end, name=out[k + 1].name)
                elif isinstance(out[k], m.Line):
                    out[k] = m.Line(out[k].start, b_start, name=out[k].name)
        return out

    def _snap_last(self, segs: list, start) -> list:
        last = segs[-1]
        if isinstance(last, m.Line):
            return segs[:-1] + [m.Line(last.start, start, name=last.name)]
        if isinstance(segs[0], m.Line):
            first = segs[0]
            return [m.Line(_ends(last)[1], first.end, name=first.name)] + segs[1:]
        return segs

    def implied_none(self, curve, implied) -> object:
        """``curve`` with ``normal=None`` where its normal is the implied one (see the module doc)."""
        implied = g.unit(implied)

        def fix(c):
            if isinstance(c, (m.Circle, m.Conic)) and c.normal is not None:
                if id(c) not in self._explicit and float(np.linalg.norm(g.unit(c.normal) - implied)) < 1e-9:
                    return replace(c, normal=None)
            return c

        if isinstance(curve, m.Composite):
            return m.Composite(tuple(fix(s) for s in curve.curves), name=curve.name)
        return fix(curve)


class _PolyMark:
    """The lines of one copious-data polyline (kept together so that a closed one becomes one
    Polygon)."""

    def __init__(self, lines, name):
        self.lines, self.name = lines, name


def _ends(seg) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(seg, m.Line):
        return seg.start, seg.end
    if isinstance(seg, m.Conic) and seg.is_arc:
        return seg.start, seg.end
    raise ValueError("not an open segment")  # pragma: no cover - circles are handled before


def _chord(start, end, tol) -> list:
    if float(np.linalg.norm(end - start)) > tol:
        return [m.Line(end, start)]
    return []


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"


def as_curve(segs: list, name):
    """A standalone curve: one segment as it is; a closed chain of lines a Polygon; else Composite."""
    flat: list = []
    for s in segs:
        flat.extend(s.lines if isinstance(s, _PolyMark) else [s])
    if len(segs) == 1 and isinstance(segs[0], _PolyMark):
        name = name or segs[0].name
    if len(flat) == 1:
        return flat[0] if name is None or flat[0].name else replace(flat[0], name=name)
    if all(isinstance(s, m.Line) for s in flat) and np.array_equal(flat[0].start, flat[-1].end):
        return m.Polygon(tuple(flat), name=name)
    return m.Composite(tuple(flat), name=name)


def without_normals(curve):
    if isinstance(curve, (m.Circle, m.Conic)):
        return replace(curve, normal=None)
    if isinstance(curve, m.Composite):
        return m.Composite(tuple(replace(s, normal=None) if isinstance(s, m.Conic) else s
                                 for s in curve.curves), name=curve.name)
    return curve

