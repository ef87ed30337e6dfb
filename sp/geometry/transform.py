"""Trees and curves moved by a similarity transform (rotation, uniform scale, translation,
reflection)."""

from __future__ import annotations

import numpy as np

from .. import model as m
from .curves import plane_frame, revsolid_plane_normal
from .poses import frame_xz, unit

__all__ = ["transformed"]


def transformed(node, T):
    """The tree (or curve) ``node`` moved by the similarity ``T`` ``(4, 4)`` (rotation, uniform scale,
    translation; a reflection is allowed). This is the seed's "rotation" algorithm and the IGES
    reader's application of (chained) transformation matrices."""
    T = np.asarray(T, dtype=np.float64)
    A = T[:3, :3]
    s = float(np.linalg.norm(A[:, 0]))
    if abs(s - 1.0) < 1e-12:
        s = 1.0
    if not s > 0 or abs(np.linalg.det(A)) < 1e-300:
        raise ValueError("transformation matrix is singular")
    R = A / s
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6):
        raise ValueError("transformation is not a rotation with uniform scale")
    mirror = np.linalg.det(R) < 0
    return _Transformer(T, R, s, mirror).node(node)


def _conic_quadratic(c) -> np.ndarray:
    A, B, C, D, E, F = c
    return np.array([[A, B / 2, D / 2], [B / 2, C, E / 2], [D / 2, E / 2, F]])


def _conic_from_quadratic(Q) -> np.ndarray:
    return np.array([Q[0, 0], 2 * Q[0, 1], Q[1, 1], 2 * Q[0, 2], 2 * Q[1, 2], Q[2, 2]])


def _swap_ends(c: m.Conic) -> m.Conic:
    """A parabola or hyperbola arc traversed the other way (the same points)."""
    return m.Conic(c.kind, c.coefficients, c.locus, c.normal, c.end, c.start, name=c.name)


class _Transformer:
    def __init__(self, T, R, s, mirror):
        self.T, self.R, self.s, self.mirror = T, R, s, mirror
        self.memo: dict[int, object] = {}

    def pt(self, p):
        return self.T[:3, :3] @ p + self.T[:3, 3]

    def vec(self, v):
        return self.T[:3, :3] @ v

    def dirn(self, v):
        return self.R @ v

    def node(self, n):
        # iterative over Boolean structure; primitives are shallow
        key = id(n)
        if key in self.memo:
            return self.memo[key]
        order: list = []
        stack = [n]
        while stack:
            x = stack.pop()
            if id(x) in self.memo:
                continue
            order.append(x)
            if isinstance(x, m.Boolean):
                stack.extend((x.a, x.b))
        for x in reversed(order):
            if id(x) in self.memo:
                continue
            if isinstance(x, m.Boolean):
                self.memo[id(x)] = type(x)(self.memo[id(x.a)], self.memo[id(x.b)], name=x.name)
            else:
                self.memo[id(x)] = self.leaf(x)
        return self.memo[key]

    def line(self, ln: m.Line) -> m.Line:
        return m.Line(self.pt(ln.start), self.pt(ln.end), name=ln.name)

    def curve(self, c, ctx_normal):
        if isinstance(c, m.Line):
            return self.line(c)
        if isinstance(c, m.Polygon):
            return m.Polygon(tuple(self.line(ln) for ln in c.lines), name=c.name)
        if isinstance(c, m.Circle):
            return m.Circle(self.pt(c.center), c.radius * self.s,
                            None if c.normal is None else self.dirn(c.normal), name=c.name)
        if isinstance(c, m.Conic):
            return self.conic(c, ctx_normal)
        if isinstance(c, m.Composite):
            items = [self.curve(s, ctx_normal) for s in c.curves]
            if self.mirror:
                # a reflection reverses the sense of the chain: the arcs' ends are already swapped,
                # so reverse the order and the lines too, keeping the chain closed
                items = [m.Line(s.end, s.start, name=s.name) if isinstance(s, m.Line) else
                         (s if s.kind == "ellipse" else _swap_ends(s)) for s in reversed(items)]
            return m.Composite(tuple(items), name=c.name)
        raise ValueError(f"not a curve: {type(c).__name__}")

    def conic(self, c: m.Conic, ctx_normal):
        n_old = unit(c.normal) if c.normal is not None else unit(ctx_normal)
        x0, y0, _ = plane_frame(n_old)
        n_new = self.dirn(n_old)
        x1, y1, _ = plane_frame(n_new)
        # a point (u, v) in the new frame is s * (R x0 * u' + R y0 * v') for old coordinates (u', v')
        rx, ry = self.dirn(x0), self.dirn(y0)
        # old coords = M @ new coords (homogeneous): u' = (x1.rx u + y1.rx v) / s, ...
        Mh = np.eye(3)
        Mh[0, 0], Mh[0, 1] = np.dot(x1, rx) / self.s, np.dot(y1, rx) / self.s
        Mh[1, 0], Mh[1, 1] = np.dot(x1, ry) / self.s, np.dot(y1, ry) / self.s
        Q = _conic_quadratic(c.coefficients)
        Qn = Mh.T @ Q @ Mh
        coeffs = _conic_from_quadratic(Qn)
        mx = np.max(np.abs(coeffs))
        orig = np.max(np.abs(c.coefficients))
        if mx > 0 and orig > 0:
            coeffs = coeffs * (orig / mx)
        start = None if c.start is None else self.pt(c.start)
        end = None if c.end is None else self.pt(c.end)
        if self.mirror and c.kind == "ellipse" and start is not None:
            start, end = end, start
        return m.Conic(c.kind, coeffs, self.pt(c.locus),
                       None if c.normal is None else n_new, start, end, name=c.name)

    def leaf(self, p):
        R, s = self.R, self.s
        if isinstance(p, m.LexSolid):
            return m.LexSolid(self.curve(p.curve, p.vector), self.vec(p.vector), name=p.name)
        if isinstance(p, m.RevSolid):
            ctx = revsolid_plane_normal(p)
            axis = self.line(p.axis)
            if self.mirror:
                axis = m.Line(axis.end, axis.start, name=axis.name)
            return m.RevSolid(axis, self.curve(p.curve, ctx), p.start_angle, p.end_angle, name=p.name)
        if isinstance(p, (m.Block, m.Wedge)):
            x, y, z = frame_xz(p.x_axis, p.z_axis)
            corner = self.pt(p.corner)
            if self.mirror:
                corner = corner + p.size[1] * s * (R @ y)
            kw = dict(size=p.size * s, corner=corner, x_axis=R @ x, z_axis=R @ z, name=p.name)
            if isinstance(p, m.Wedge):
                return m.Wedge(top_x=p.top_x * s, **kw)
            return m.Block(**kw)
        if isinstance(p, m.Cylinder):
            return m.Cylinder(p.height * s, p.radius * s, self.pt(p.center), R @ p.axis, name=p.name)
        if isinstance(p, m.ConeFrustum):
            return m.ConeFrustum(p.height * s, p.radius * s, p.top_radius * s, self.pt(p.center),
                                 R @ p.axis, name=p.name)
        if isinstance(p, m.Sphere):
            return m.Sphere(p.radius * s, self.pt(p.center), name=p.name)
        if isinstance(p, m.Torus):
            return m.Torus(p.major * s, p.minor * s, self.pt(p.center), R @ p.axis, name=p.name)
        if isinstance(p, m.Ellipsoid):
            x, y, z = frame_xz(p.x_axis, p.z_axis)
            return m.Ellipsoid(p.lengths * s, self.pt(p.center), R @ x, R @ z, name=p.name)
        raise ValueError(f"not a solid: {type(p).__name__}")
