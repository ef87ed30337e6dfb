"""Planar curves: their plane frames and normals, and their sampling (polygons, circles, conics,
composite curves) as point loops; the plane of a revsolid's profile."""

from __future__ import annotations

import math

import numpy as np

from .. import model as m
from .poses import unit

__all__ = ["plane_frame", "curve_normal", "conic_points", "curve_loop", "revsolid_plane_normal"]


def plane_frame(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x, y, n)`` unit axes of a curve's plane frame (sp-format.md): ``n`` the normal, ``x`` the
    projection of the world axis least aligned with ``n`` (x before y before z on ties)."""
    n = unit(normal)
    i = int(np.argmin(np.abs(n) + np.array([0.0, 1e-12, 2e-12])))
    e = np.zeros(3)
    e[i] = 1.0
    x = unit(e - np.dot(e, n) * n)
    y = np.cross(n, x)
    return x, y, n


def curve_normal(curve, context_normal=None) -> np.ndarray:
    """The unit normal of a planar curve: its own ``normal``, the polygon's plane, or the plane the
    solid that uses it implies (``context_normal``)."""
    if isinstance(curve, m.Polygon):
        n = _newell(curve.points)
        if context_normal is not None and np.dot(n, context_normal) < 0:
            n = -n
        return n
    if isinstance(curve, m.Composite):
        pts = np.concatenate([curve_loop(curve, np.asarray(context_normal) if context_normal is not None
                                         else None, 64)])
        return _newell(pts) if context_normal is None else unit(context_normal)
    if getattr(curve, "normal", None) is not None:
        return unit(curve.normal)
    if context_normal is None:
        raise ValueError("curve has no normal and no solid gives it a plane")
    return unit(context_normal)


def _newell(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    n = np.array([
        np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
        np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
        np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])),
    ])
    return unit(n)


def conic_points(conic: m.Conic, normal, n_segments: int) -> np.ndarray:
    """Points ``(k, 2)`` along a conic in its plane frame (origin at the locus).

    A full ellipse gives ``n_segments`` points (closed implicitly); an arc gives the points from
    ``start`` to ``end`` inclusive. Raises ValueError for coefficients that do not describe the
    stated kind, or end points that are not on the curve.
    """
    A, B, C, D, E, F = (float(v) for v in conic.coefficients)
    x_ax, y_ax, n = plane_frame(normal)
    M2 = np.array([[A, B / 2], [B / 2, C]])
    disc = B * B - 4 * A * C
    scale = max(abs(v) for v in conic.coefficients) or 1.0
    lam, vec = np.linalg.eigh(M2)

    def to2d(p):
        d = np.asarray(p, dtype=np.float64) - conic.locus
        if abs(np.dot(d, n)) > 1e-6 * (1 + np.linalg.norm(d)):
            raise ValueError("conic end point is not in the conic's plane")
        return np.array([np.dot(d, x_ax), np.dot(d, y_ax)])

    def residual(xy):
        x, y = xy
        return abs(A * x * x + B * x * y + C * y * y + D * x + E * y + F) / scale

    ends = None
    if conic.start is not None:
        if conic.end is None:
            raise ValueError("conic arc needs both start and end")
        ends = (to2d(conic.start), to2d(conic.end))
    kind = conic.kind
    tol_disc = 1e-9 * scale * scale
    if kind == "ellipse":
        if not disc < -tol_disc:
            raise ValueError("coefficients do not describe an ellipse (B^2 - 4AC must be < 0)")
        c0 = np.linalg.solve(2 * M2, -np.array([D, E]))
        Fp = F + 0.5 * (D * c0[0] + E * c0[1])
        ax2 = -Fp / lam
        if not np.all(ax2 > 0):
            raise ValueError("ellipse coefficients describe an empty or degenerate curve")
        a, b = np.sqrt(ax2)
        u1, u2 = vec[:, 0], vec[:, 1]
        if u1[0] * u2[1] - u1[1] * u2[0] < 0:
            u2 = -u2

        def at(t):
            t = np.asarray(t)[:, None]
            return c0 + a * np.cos(t) * u1 + b * np.sin(t) * u2

        if ends is None:
            t = np.linspace(0, 2 * math.pi, n_segments, endpoint=False)
            return at(t)
        ts = []
        for p in ends:
            d = p - c0
            ts.append(math.atan2(np.dot(d, u2) / b, np.dot(d, u1) / a))
            if residual(p) > 1e-6 * (1 + abs(a) + abs(b)):
                raise ValueError("conic arc end point is not on the ellipse")
        t0, t1 = ts
        if t1 <= t0 + 1e-12:
            t1 += 2 * math.pi
        k = max(2, int(math.ceil(n_segments * (t1 - t0) / (2 * math.pi))) + 1)
        pts = at(np.linspace(t0, t1, k))
        pts[0], pts[-1] = ends
        return pts
    if ends is None:
        raise ValueError(f"a {kind} needs start(...) and end(...)")
    if kind == "parabola":
        if abs(disc) > 1e-6 * scale * scale:
            raise ValueError("coefficients do not describe a parabola (B^2 - 4AC must be 0)")
        # eigenvector of the zero eigenvalue is the axis direction w; v the other one
        iz = int(np.argmin(np.abs(lam)))
        w, v = vec[:, iz], vec[:, 1 - iz]
        lv = lam[1 - iz]
        Dv = D * v[0] + E * v[1]
        Dw = D * w[0] + E * w[1]
        if abs(Dw) < 1e-12 * scale or abs(lv) < 1e-12 * scale:
            raise ValueError("degenerate parabola coefficients")
        s0, s1 = (float(np.dot(p, v)) for p in ends)
        for p in ends:
            if residual(p) > 1e-6 * (1 + np.linalg.norm(p)):
                raise ValueError("conic arc end point is not on the parabola")
        s = np.linspace(s0, s1, max(3, n_segments // 2 + 1))
        r = -(lv * s * s + Dv * s + F) / Dw
        pts = s[:, None] * v + r[:, None] * w
        pts[0], pts[-1] = ends
        return pts
    if kind == "hyperbola":
        if not disc > tol_disc:
            raise ValueError("coefficients do not describe a hyperbola (B^2 - 4AC must be > 0)")
        c0 = np.linalg.solve(2 * M2, -np.array([D, E]))
        Fp = F + 0.5 * (D * c0[0] + E * c0[1])
        if abs(Fp) < 1e-12 * scale:
            raise ValueError("degenerate hyperbola (a pair of lines)")
        # lam[i] * u_i^2 = -Fp on the transverse axis: pick i with lam[i] * (-Fp) > 0
        i = 0 if lam[0] * (-Fp) > 0 else 1
        j = 1 - i
        a = math.sqrt(-Fp / lam[i])
        b = math.sqrt(Fp / lam[j])
        ut, uc = vec[:, i], vec[:, j]
        for p in ends:
            if residual(p) > 1e-6 * (1 + np.linalg.norm(p)):
                raise ValueError("conic arc end point is not on the hyperbola")
        d0, d1 = ends[0] - c0, ends[1] - c0
        sgn = np.sign(np.dot(d0, ut))
        if sgn == 0 or np.sign(np.dot(d1, ut)) != sgn:
            raise ValueError("hyperbola arc end points lie on different branches")
        t0 = math.asinh(np.dot(d0, uc) / b)
        t1 = math.asinh(np.dot(d1, uc) / b)
        t = np.linspace(t0, t1, max(3, n_segments // 2 + 1))[:, None]
        pts = c0 + sgn * a * np.cosh(t) * ut + b * np.sinh(t) * uc
        pts[0], pts[-1] = ends
        return pts
    raise ValueError(f"unknown conic type {kind!r}")


def curve_loop(curve, context_normal, n_segments: int = 64) -> np.ndarray:
    """The closed boundary of a planar curve as world points ``(k, 3)`` (the last point joins the
    first implicitly). Circles and conics are sampled with ``n_segments`` per full turn, vertices on
    the curve."""
    if isinstance(curve, m.Polygon):
        return curve.points
    if isinstance(curve, m.Circle):
        x, y, _ = plane_frame(curve_normal(curve, context_normal))
        t = np.linspace(0, 2 * math.pi, n_segments, endpoint=False)
        return curve.center + curve.radius * (np.cos(t)[:, None] * x + np.sin(t)[:, None] * y)
    if isinstance(curve, m.Conic):
        nrm = curve_normal(curve, context_normal)
        x, y, _ = plane_frame(nrm)
        p2 = conic_points(curve, nrm, n_segments)
        return curve.locus + p2[:, :1] * x + p2[:, 1:2] * y
    if isinstance(curve, m.Composite):
        pts = []
        for seg in curve.curves:
            if isinstance(seg, m.Line):
                pts.append(seg.start[None, :])
            elif isinstance(seg, m.Conic):
                nrm = unit(seg.normal) if seg.normal is not None else context_normal
                if nrm is None:
                    raise ValueError("a conic arc in a composite curve needs a normal or a solid's plane")
                x, y, _ = plane_frame(nrm)
                p2 = conic_points(seg, nrm, n_segments)
                pts.append((seg.locus + p2[:, :1] * x + p2[:, 1:2] * y)[:-1])
            else:
                raise ValueError(f"a composite curve may hold lines and conic arcs, not {type(seg).__name__}")
        return np.concatenate(pts)
    raise ValueError(f"not a curve: {type(curve).__name__}")


def revsolid_plane_normal(p: m.RevSolid) -> np.ndarray:
    """The normal of the plane containing a revsolid's axis and its curve."""
    a0 = p.axis.start
    d = unit(p.axis.vector)
    c = p.curve
    if isinstance(c, m.Composite):
        normals = [s.normal for s in c.curves if isinstance(s, m.Conic) and s.normal is not None]
        if normals:
            return unit(normals[0])
        pts = np.array([q for s in c.curves for q in (s.start, s.end) if q is not None] +
                       [s.locus for s in c.curves if isinstance(s, m.Conic)])
    elif isinstance(c, m.Polygon):
        pts = c.points
    elif isinstance(c, m.Circle):
        if c.normal is not None:
            return unit(c.normal)
        pts = c.center[None, :]
    else:
        if c.normal is not None:
            return unit(c.normal)
        pts = c.locus[None, :]
    off = pts - a0
    off = off - np.outer(off @ d, d)
    k = int(np.argmax(np.linalg.norm(off, axis=1)))
    if np.linalg.norm(off[k]) < 1e-12:
        raise ValueError("the revolved curve lies on its axis")
    return unit(np.cross(d, off[k]))
