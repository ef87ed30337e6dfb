"""The exact oracle's own mesher of CSG trees: manifold3d solids of :mod:`sp.model` trees, written
apart from :mod:`sp.mesh` (which it does not import), so that the two do not share a bug.

What a solid is (``chord`` the largest distance allowed between a mesh and the true surface):

- Every curve is cut into chords whose vertices lie ON the true curve (circles, ellipses,
  parabolas, hyperbolas), with as many chords as keep the chord within ``chord``: a circle of
  radius ``r`` takes the fewest ``n`` (at least :data:`MIN_SEGMENTS`, at most
  :data:`MAX_SEGMENTS` per turn) with ``r (1 / cos(pi / n) - 1) <= chord``; an ellipse the count of
  the circle of its larger semi-axis (it is that circle's affine image); a parabola or hyperbola
  arc a uniform parameter step ``h`` with ``h^2 / 8 * max |p''| <= chord`` (the error bound of
  linear interpolation).
- Revolutions (revsolids, cylinders, cones, tori) have their vertices on the true surface; a
  curved profile revolved gets half the chord for its profile and half for the turn (the two
  sagittas add on a doubly curved surface). Spheres and ellipsoids are manifold3d's geodesic
  unit sphere (vertices on the sphere), refined until the least distance ``rho`` of a face's
  plane from the centre, measured, has ``1 / rho - 1 <= chord / r`` (``r`` the radius, the
  largest semi-axis for an ellipsoid, the affine image of the unit ball).
- So material is *inscribed* where its surface is convex (a polygon's region, concave or not, is
  exact); a surface concave across a turn (the bore of a ring) lies up to ``chord`` outside the
  material there. Cavities (primitives
  reached through an odd number of difference right-hand sides) are *circumscribed* where that is
  simple: circles and full ellipses by tangent polygons (vertices at ``1 / cos(pi / n)``), a turn
  stretched radially by ``1 / cos(a / 2)`` (``a`` one step of the turn), spheres and ellipsoids
  scaled by the inverse of that least plane distance. Conic arcs in a cavity keep their vertices
  on the curve (within ``chord`` inside).
- Polygons, blocks and wedges (the convex hull of their eight corners) are exact.

Semantics (``docs/sp-format.md``, :mod:`sp.model`): a lexsolid is its curve's planar region swept
along its vector (the region in the curve's own plane, a sheared prism when the vector is
oblique); a revsolid is its curve, in a plane that holds the axis, turned about the axis over the
angles between ``start_angle`` and ``end_angle`` (from the smaller to the larger, right-handed
about ``axis.end - axis.start``, angle 0 where the curve is given; equal angles, or more than a
turn apart, a full turn). A circle or conic without a normal lies in the plane the solid gives it
(perpendicular to a lexsolid's vector; holding a revsolid's axis and the curve's centre). A
polygon's or composite curve's plane is the one fitted to its points (least squares). A plane's
frame, in which a conic's coefficients are given, has its x axis along the projection of the
world axis least aligned with its normal (the first of those within 1e-12), its y axis
``normal x x``.

Trees are evaluated without recursion: a chain of unions (or of intersections) is flattened into
one ``batch_boolean`` of its distinct operands, a left-deep chain of differences into one
subtraction of the batch union of its cavities. 2-D sections are built divided by a power of two
that brings their size to between 64 and 128 (Clipper2 rounds to a fixed grid), and scaled back.
"""

from __future__ import annotations

import math

import numpy as np

from . import model as m
from .errors import SceneError

__all__ = ["part_solid", "tree_solid", "turn_segments", "MIN_SEGMENTS", "MAX_SEGMENTS", "MAX_SPHERE_SEGMENTS"]

MIN_SEGMENTS = 16
"""Fewest chords per full turn of a circle."""

MAX_SEGMENTS = 4096
"""Most chords per full turn (and per conic arc): beyond it (a radius over about 3 x 10^6 chords)
the chord error is ``r (1 / cos(pi / 4096) - 1)``, 2.9e-7 of the radius, not ``chord``."""

MAX_SPHERE_SEGMENTS = 2048
"""Most segments of a geodesic sphere (about 2 million triangles); beyond it, likewise."""


def _mf():
    import manifold3d
    return manifold3d


# ------------------------------------------------------------------------------- small geometry


def _unit(v, what: str = "vector") -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not (n > 0 and math.isfinite(n)):
        raise ValueError(f"the {what} has no direction")
    return v / n


def _frame(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x, y, n)``: a plane's frame by the format's rule (x from the world axis least aligned with
    the normal, the first of those within 1e-12 of the least), right-handed."""
    n = _unit(normal, "plane normal")
    a = np.abs(n)
    i = next(k for k in range(3) if a[k] <= a.min() + 1e-12)
    e = np.zeros(3)
    e[i] = 1.0
    x = _unit(e - np.dot(e, n) * n)
    return x, np.cross(n, x), n


def turn_segments(radius: float, chord: float, span: float = 2 * math.pi) -> int:
    """Chords over an arc of angle ``span`` of a circle of ``radius`` such that both the inscribed
    and the circumscribed polygon lie within ``chord`` of the circle."""
    full = MIN_SEGMENTS
    if radius > 0 and chord > 0:
        step = 2.0 * math.acos(radius / (radius + chord))  # r (1/cos(step/2) - 1) = chord
        full = MAX_SEGMENTS if not step > 0 else math.ceil(2 * math.pi / step - 1e-9)
    elif radius > 0:
        full = MAX_SEGMENTS
    full = min(MAX_SEGMENTS, max(MIN_SEGMENTS, full))
    return max(1, math.ceil(full * span / (2 * math.pi) - 1e-9))


def _plane_of_points(p) -> np.ndarray:
    """The unit normal of the best plane through points (the least singular vector)."""
    q = np.asarray(p, dtype=np.float64)
    q = q - q.mean(axis=0)
    _u, sv, vt = np.linalg.svd(q, full_matrices=False)
    if len(sv) < 2 or not sv[1] > 1e-12 * max(sv[0], 1e-300):
        raise ValueError("the curve's points are collinear: it spans no plane")
    return _unit(vt[-1])


# ----------------------------------------------------------------------------------------- conics


def _conic_2d(c: m.Conic, x, y, chord: float, sign: int) -> np.ndarray:
    """Points ``(k, 2)`` of a conic in its plane frame ``(x, y)`` at the locus: a full ellipse's loop
    (tangent polygon for a cavity), or an arc from ``start`` to ``end`` inclusive."""
    A, B, C, D, E, F = (float(t) for t in c.coefficients)
    M = np.array([[A, B / 2], [B / 2, C]])
    lam, vec = np.linalg.eigh(M)
    big = max(abs(t) for t in c.coefficients) or 1.0

    def local(p):
        d = np.asarray(p, dtype=np.float64) - c.locus
        return np.array([d @ x, d @ y])

    def on_curve(q, what):
        r = A * q[0] ** 2 + B * q[0] * q[1] + C * q[1] ** 2 + D * q[0] + E * q[1] + F
        if abs(r) > 1e-6 * big * (1.0 + float(q @ q)):
            raise ValueError(f"the {what} of the conic arc is not on the {c.kind}")

    ends = None
    if c.start is not None or c.end is not None:
        if c.start is None or c.end is None:
            raise ValueError("a conic arc needs both start and end")
        ends = (local(c.start), local(c.end))
        on_curve(ends[0], "start")
        on_curve(ends[1], "end")
    disc = B * B - 4 * A * C
    if c.kind in ("ellipse", "hyperbola"):
        if abs(np.linalg.det(M)) < 1e-14 * big * big:
            raise ValueError(f"degenerate {c.kind} coefficients")
        c0 = np.linalg.solve(2 * M, -np.array([D, E]))
        F0 = F + 0.5 * (D * c0[0] + E * c0[1])  # the constant once the centre is the origin
    if c.kind == "ellipse":
        if not disc < 0:
            raise ValueError("the coefficients do not describe an ellipse (B^2 - 4AC < 0)")
        ax2 = -F0 / lam
        if not np.all(ax2 > 0):
            raise ValueError("the ellipse is empty or a point")
        a, b = np.sqrt(ax2)
        u1, u2 = vec[:, 0], vec[:, 1]
        if u1[0] * u2[1] - u1[1] * u2[0] < 0:
            u2 = -u2  # t grows counter-clockwise about the normal
        full = turn_segments(max(a, b), chord)

        def at(t, f=1.0):
            t = np.asarray(t, dtype=np.float64)[:, None]
            return c0 + f * (a * np.cos(t) * u1 + b * np.sin(t) * u2)

        if ends is None:
            f = 1.0 / math.cos(math.pi / full) if sign < 0 else 1.0
            return at(2 * math.pi * np.arange(full) / full, f)
        t0, t1 = (math.atan2(float((q - c0) @ u2) / b, float((q - c0) @ u1) / a) for q in ends)
        if t1 <= t0 + 1e-12:
            t1 += 2 * math.pi
        k = max(1, math.ceil(full * (t1 - t0) / (2 * math.pi) - 1e-9))
        pts = at(np.linspace(t0, t1, k + 1))
    elif ends is None:
        raise ValueError(f"a {c.kind} needs start(...) and end(...)")
    elif c.kind == "parabola":
        if abs(disc) > 1e-6 * big * big:
            raise ValueError("the coefficients do not describe a parabola (B^2 - 4AC = 0)")
        iz = int(np.argmin(np.abs(lam)))
        w, v = vec[:, iz], vec[:, 1 - iz]  # w: the axis; v across it
        lv = float(lam[1 - iz])
        Dv, Dw = D * v[0] + E * v[1], D * w[0] + E * w[1]
        if abs(Dw) < 1e-12 * big or abs(lv) < 1e-12 * big:
            raise ValueError("degenerate parabola coefficients")
        s0, s1 = float(ends[0] @ v), float(ends[1] @ v)
        curv = 2.0 * abs(lv / Dw)  # |p''| in the parameter s
        k = _uniform_steps(abs(s1 - s0), curv, chord)
        s = np.linspace(s0, s1, k + 1)
        r = -(lv * s * s + Dv * s + F) / Dw
        pts = s[:, None] * v + r[:, None] * w
    elif c.kind == "hyperbola":
        if not disc > 0:
            raise ValueError("the coefficients do not describe a hyperbola (B^2 - 4AC > 0)")
        if abs(F0) < 1e-12 * big:
            raise ValueError("degenerate hyperbola (a pair of lines)")
        i = 0 if lam[0] * -F0 > 0 else 1
        a, b = math.sqrt(-F0 / lam[i]), math.sqrt(F0 / lam[1 - i])
        ut, uc = vec[:, i], vec[:, 1 - i]
        br = [float(np.sign((q - c0) @ ut)) for q in ends]
        if br[0] == 0 or br[0] != br[1]:
            raise ValueError("the hyperbola arc's ends lie on different branches")
        t0, t1 = (math.asinh(float((q - c0) @ uc) / b) for q in ends)
        curv = math.hypot(a, b) * math.cosh(max(abs(t0), abs(t1)))
        k = _uniform_steps(abs(t1 - t0), curv, chord)
        t = np.linspace(t0, t1, k + 1)[:, None]
        pts = c0 + br[0] * a * np.cosh(t) * ut + b * np.sinh(t) * uc
    else:
        raise ValueError(f"unknown conic kind {c.kind!r}")
    pts[0], pts[-1] = ends
    return pts


def _uniform_steps(length: float, curvature: float, chord: float) -> int:
    """Steps of a parameter range ``length`` with ``|p''| <= curvature`` keeping chords within
    ``chord`` (``h^2 / 8 * |p''| <= chord``)."""
    if not (length > 0 and curvature > 0):
        return 1
    if not chord > 0:
        return MAX_SEGMENTS
    h = math.sqrt(8.0 * chord / curvature)
    return int(min(MAX_SEGMENTS, max(2, math.ceil(length / h - 1e-9))))


# ------------------------------------------------------------------------------------------ curves


def _conic_normal(c: m.Conic, context) -> np.ndarray:
    if c.normal is not None:
        return _unit(c.normal, "conic normal")
    if context is None:
        raise ValueError("the conic has no normal and no solid gives it a plane")
    return _unit(context)


def _conic_world(c: m.Conic, context, chord: float, sign: int) -> np.ndarray:
    x, y, _n = _frame(_conic_normal(c, context))
    p2 = _conic_2d(c, x, y, chord, sign)
    return c.locus + p2[:, :1] * x + p2[:, 1:2] * y


def _loop(curve, context, chord: float, sign: int) -> np.ndarray:
    """The closed boundary of a planar curve as world points ``(k, 3)`` (closing implicitly)."""
    if isinstance(curve, m.Polygon):
        if len(curve.lines) < 3:
            raise ValueError("a polygon needs at least 3 lines")
        return np.array([ln.start for ln in curve.lines])
    if isinstance(curve, m.Circle):
        if not curve.radius > 0:
            raise ValueError("a circle needs a positive radius")
        nrm = curve.normal if curve.normal is not None else context
        if nrm is None:
            raise ValueError("the circle has no normal and no solid gives it a plane")
        x, y, _n = _frame(nrm)
        k = turn_segments(curve.radius, chord)
        r = curve.radius / math.cos(math.pi / k) if sign < 0 else curve.radius
        t = 2 * math.pi * np.arange(k) / k
        return curve.center + r * (np.cos(t)[:, None] * x + np.sin(t)[:, None] * y)
    if isinstance(curve, m.Conic):
        return _conic_world(curve, context, chord, sign)
    if isinstance(curve, m.Composite):
        out = []
        for seg in curve.curves:
            if isinstance(seg, m.Line):
                out.append(seg.start[None, :])
            elif isinstance(seg, m.Conic):
                out.append(_conic_world(seg, context, chord, 1)[:-1])
            else:
                raise ValueError(f"a composite curve holds lines and conic arcs, not {type(seg).__name__}")
        return np.concatenate(out)
    raise ValueError(f"not a curve: {type(curve).__name__}")


def _curved(curve) -> bool:
    return not isinstance(curve, m.Polygon)


def _section(mf, p2):
    """A CrossSection of the loop ``p2`` divided by a power of two ``s``: ``(section, s)``."""
    p2 = np.asarray(p2, dtype=np.float64)
    size = float(np.max(np.abs(p2))) if p2.size else 0.0
    if not (size > 0 and math.isfinite(size)):
        raise ValueError("the curve has no extent")
    s = math.ldexp(1.0, math.frexp(size)[1] - 7)  # size / s in [64, 128)
    q = np.ascontiguousarray(p2 / s)
    rule = getattr(mf, "FillRule", None)
    cs = mf.CrossSection([q], rule.NonZero) if rule is not None else mf.CrossSection.non_zero([q])
    return cs, s


def _affine(c0, c1, c2, t) -> np.ndarray:
    M = np.zeros((3, 4))
    M[:, 0], M[:, 1], M[:, 2], M[:, 3] = c0, c1, c2, t
    return M


# -------------------------------------------------------------------------------------- primitives


def _lexsolid(mf, p: m.LexSolid, sign: int, chord: float):
    v = p.vector
    vn = _unit(v, "extrusion vector")
    pts = _loop(p.curve, vn, chord, sign)
    if isinstance(p.curve, (m.Polygon, m.Composite)):
        n = _plane_of_points(pts)
    elif p.curve.normal is not None:
        n = _unit(p.curve.normal)
    else:
        n = vn
    if n @ v < 0:
        n = -n
    H = float(n @ v)
    if not H > 1e-12 * float(np.linalg.norm(v)):
        raise ValueError("the extrusion vector lies in the curve's plane")
    x, y, n = _frame(n)
    o = pts.mean(axis=0)
    rel = pts - o
    cs, s = _section(mf, np.stack([rel @ x, rel @ y], axis=1))
    if cs.is_empty():
        return mf.Manifold()
    solid = mf.Manifold.extrude(cs, H / s)
    return solid.transform(_affine(s * x, s * y, (s / H) * v, o))


def _revolve(mf, rh, a0, d, u, start: float, span: float, chord: float, sign: int):
    """Turn the (r, h) loop ``rh`` about the axis through ``a0`` along ``d`` over ``span`` radians
    from the angle ``start`` (measured from ``u`` towards ``d x u``)."""
    rh = np.array(rh, dtype=np.float64)
    rmax = float(np.max(rh[:, 0]))
    if not rmax > 0:
        raise ValueError("the revolved curve lies on the far side of its axis")
    full = span >= 2 * math.pi - 1e-12
    span = 2 * math.pi if full else span
    k = turn_segments(rmax, chord, span)
    if sign < 0:
        rh[:, 0] /= math.cos(span / k / 2)  # chords' midpoints reach the true radius
    cs, s = _section(mf, rh)
    if cs.is_empty():
        return mf.Manifold()
    # manifold3d 3.x: the count divides the angle revolved (a partial turn too)
    solid = mf.Manifold.revolve(cs, k, 360.0 if full else math.degrees(span))
    u0 = math.cos(start) * u + math.sin(start) * np.cross(d, u)
    return solid.transform(_affine(s * u0, s * np.cross(d, u0), s * d, a0))


def _revsolid_normal(p: m.RevSolid, d) -> np.ndarray:
    c = p.curve
    if isinstance(c, (m.Circle, m.Conic)) and c.normal is not None:
        return _unit(c.normal)
    if isinstance(c, m.Composite):
        own = [q.normal for q in c.curves if isinstance(q, m.Conic) and q.normal is not None]
        if own:
            return _unit(own[0])
        pts = [q for s in c.curves for q in ((s.start, s.end, s.locus) if isinstance(s, m.Conic)
                                             else (s.start, s.end)) if q is not None]
    elif isinstance(c, m.Polygon):
        pts = [ln.start for ln in c.lines]
    elif isinstance(c, m.Circle):
        pts = [c.center]
    elif isinstance(c, m.Conic):
        pts = [q for q in (c.locus, c.start, c.end) if q is not None]
    else:
        raise ValueError(f"not a curve: {type(c).__name__}")
    off = np.asarray(pts, dtype=np.float64) - p.axis.start
    off = off - np.outer(off @ d, d)
    far = off[int(np.argmax(np.linalg.norm(off, axis=1)))]
    if not np.linalg.norm(far) > 0:
        raise ValueError("the revolved curve lies on its axis")
    return _unit(np.cross(d, far))


def _revsolid(mf, p: m.RevSolid, sign: int, chord: float):
    a0 = p.axis.start
    d = _unit(p.axis.vector, "revolution axis")
    n = _revsolid_normal(p, d)
    curved = _curved(p.curve)
    pts = _loop(p.curve, n, chord / 2 if curved else chord, sign)
    u = np.cross(n, d)
    u = _unit(u - (u @ d) * d, "revolution plane")
    rel = pts - a0
    if np.mean(rel @ u) < 0:
        u = -u
    lo, hi = sorted((p.start_angle, p.end_angle))
    span = 2 * math.pi if p.full_turn else min(hi - lo, 2 * math.pi)
    rh = np.stack([rel @ u, rel @ d], axis=1)
    return _revolve(mf, rh, a0, d, u, lo, span, chord / 2 if curved else chord, sign)


def _frame_xz(x_axis, z_axis):
    z = _unit(z_axis, "z axis")
    x = _unit(np.asarray(x_axis, dtype=np.float64) - (np.asarray(x_axis) @ z) * z, "x axis")
    return x, np.cross(z, x), z


def _block(mf, p: m.Block):
    x, y, z = _frame_xz(p.x_axis, p.z_axis)
    if not np.all(p.size > 0):
        return mf.Manifold()
    return mf.Manifold.cube((1.0, 1.0, 1.0)).transform(
        _affine(p.size[0] * x, p.size[1] * y, p.size[2] * z, p.corner))


def _wedge(mf, p: m.Wedge):
    x, y, z = _frame_xz(p.x_axis, p.z_axis)
    sx, sy, sz = (float(t) for t in p.size)
    if not (sx > 0 and sy > 0 and sz > 0):
        return mf.Manifold()
    xz = [(0.0, 0.0), (sx, 0.0), (max(0.0, p.top_x), sz), (0.0, sz)]
    pts = np.array([p.corner + a * x + b * y + c * z for a, c in xz for b in (0.0, sy)])
    return mf.Manifold.hull_points(np.ascontiguousarray(pts))


def _cone(mf, r0: float, r1: float, h: float, center, axis, sign: int, chord: float):
    """A right circular frustum of radii ``r0`` at ``center`` and ``r1`` at ``h`` along ``axis``."""
    R = max(r0, r1)
    if not (h > 0 and R > 0 and min(r0, r1) >= 0):
        return mf.Manifold()
    x, y, d = _frame(axis)
    k = turn_segments(R, chord)
    f = R / math.cos(math.pi / k) if sign < 0 else R
    unit = mf.Manifold.cylinder(1.0, r0 / R, r1 / R, k)
    return unit.transform(_affine(f * x, f * y, h * d, center))


_BALLS: dict[int, tuple[object, float]] = {}


def _ball(mf, dev: float):
    """manifold3d's unit geodesic sphere whose faces' planes all lie within ``dev`` of the sphere
    and 1 / (least plane distance) - 1 <= dev: ``(ball, least plane distance)``."""
    n = min(MAX_SPHERE_SEGMENTS, max(4, 4 * math.ceil(turn_segments(1.0, dev) / 4)))
    while True:
        hit = _BALLS.get(n)
        if hit is None:
            ball = mf.Manifold.sphere(1.0, n)
            mesh = ball.to_mesh64()
            v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
            t = np.asarray(mesh.tri_verts, dtype=np.int64)
            a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
            nn = np.cross(b - a, c - a)
            rho = float(np.min(np.abs(np.sum(nn * a, axis=1)) / np.linalg.norm(nn, axis=1)))
            hit = _BALLS[n] = (ball, rho)
        if 1.0 / hit[1] - 1.0 <= dev or n >= MAX_SPHERE_SEGMENTS:
            return hit
        n = min(MAX_SPHERE_SEGMENTS, 2 * n)


def _ellipsoid(mf, lengths, center, x, y, z, sign: int, chord: float):
    L = np.asarray(lengths, dtype=np.float64)
    if not np.all(L > 0):
        return mf.Manifold()
    ball, rho = _ball(mf, chord / float(L.max()))
    f = 1.0 / rho if sign < 0 else 1.0
    return ball.transform(_affine(f * L[0] * x, f * L[1] * y, f * L[2] * z, center))


def _torus(mf, p: m.Torus, sign: int, chord: float):
    R, r = p.major, p.minor
    if not (r > 0 and R > r):
        raise ValueError("a ring torus needs 0 < minor < major")
    x, y, d = _frame(p.axis)
    k = turn_segments(r, chord / 2)
    rr = r / math.cos(math.pi / k) if sign < 0 else r
    t = 2 * math.pi * np.arange(k) / k
    rh = np.stack([R + rr * np.cos(t), rr * np.sin(t)], axis=1)
    return _revolve(mf, rh, p.center, d, x, 0.0, 2 * math.pi, chord / 2, sign)


def _primitive(mf, p, sign: int, chord: float):
    if isinstance(p, m.LexSolid):
        return _lexsolid(mf, p, sign, chord)
    if isinstance(p, m.RevSolid):
        return _revsolid(mf, p, sign, chord)
    if isinstance(p, m.Block):
        return _block(mf, p)
    if isinstance(p, m.Wedge):
        return _wedge(mf, p)
    if isinstance(p, m.Cylinder):
        return _cone(mf, p.radius, p.radius, p.height, p.center, p.axis, sign, chord)
    if isinstance(p, m.ConeFrustum):
        return _cone(mf, p.radius, p.top_radius, p.height, p.center, p.axis, sign, chord)
    if isinstance(p, m.Sphere):
        if not p.radius > 0:
            return mf.Manifold()
        e = np.eye(3)
        return _ellipsoid(mf, (p.radius,) * 3, p.center, e[0], e[1], e[2], sign, chord)
    if isinstance(p, m.Torus):
        return _torus(mf, p, sign, chord)
    if isinstance(p, m.Ellipsoid):
        x, y, z = _frame_xz(p.x_axis, p.z_axis)
        return _ellipsoid(mf, p.lengths, p.center, x, y, z, sign, chord)
    raise ValueError(f"not a solid: {type(p).__name__}")


# ------------------------------------------------------------------------------------------- trees


def _chain(n) -> tuple[str, list]:
    """A Boolean node as one n-ary operation: ``("add" | "intersect", operands)`` over a maximal
    chain of the same operator (each distinct operand once: both are idempotent), or
    ``("subtract", [first, cavity, ...])`` for a left-deep chain of differences."""
    if isinstance(n, m.Difference):
        cavities = []
        while isinstance(n, m.Difference):
            cavities.append(n.b)
            n = n.a
        return "subtract", [n] + cavities[::-1]
    kind = type(n)
    ops, seen, todo = [], set(), [n]
    while todo:
        x = todo.pop()
        if id(x) in seen:
            continue
        seen.add(id(x))
        if type(x) is kind:
            todo.extend((x.b, x.a))
        else:
            ops.append(x)
    return ("add" if kind is m.Union else "intersect"), ops


def tree_solid(node, chord: float):
    """The nominal manifold3d solid of a CSG tree, chords within ``chord`` (see the module's
    docstring); iterative, so that a deep tree does not recurse. Raises ValueError (geometry the
    model cannot mean) or manifold3d's own errors."""
    mf = _mf()
    if not chord > 0:
        raise ValueError("the chord tolerance must be positive")
    done: dict[tuple[int, int], object] = {}
    chains: dict[int, tuple[str, list]] = {}
    todo: list[tuple[object, int]] = [(node, 1)]
    while todo:
        n, sign = todo[-1]
        key = (id(n), sign)
        if key in done:
            todo.pop()
            continue
        if not isinstance(n, m.Boolean):
            try:
                done[key] = _primitive(mf, n, sign, chord)
            except ValueError as ex:
                name = getattr(n, "name", None)
                raise ValueError(f"{type(n).__name__}{f' {name!r}' if name else ''}: {ex}") from None
            todo.pop()
            continue
        if id(n) not in chains:
            chains[id(n)] = _chain(n)
        op, ops = chains[id(n)]
        signs = [sign] + [-sign] * (len(ops) - 1) if op == "subtract" else [sign] * len(ops)
        missing = [(c, s) for c, s in zip(ops, signs) if (id(c), s) not in done]
        if missing:
            todo.extend(reversed(missing))
            continue
        got = [done[(id(c), s)] for c, s in zip(ops, signs)]
        if op == "subtract":
            cut = got[1] if len(got) == 2 else mf.Manifold.batch_boolean(got[1:], mf.OpType.Add)
            done[key] = got[0] - cut
        else:
            kind = mf.OpType.Add if op == "add" else mf.OpType.Intersect
            done[key] = got[0] if len(got) == 1 else mf.Manifold.batch_boolean(got, kind)
        todo.pop()
    out = done[(id(node), 1)]
    if out.status() != mf.Error.NoError:
        raise ValueError(f"the Boolean operations failed ({getattr(out.status(), 'name', out.status())})")
    return out


def part_solid(part: m.Part, chord: float):
    """The nominal solid of a CSG part (:func:`tree_solid`); a SceneError naming the part where the
    tree cannot be meshed."""
    if part.solid is None:
        raise SceneError("the part has no CSG tree", entity=part.name)
    try:
        return tree_solid(part.solid, chord)
    except (ValueError, RuntimeError) as ex:
        raise SceneError(f"the exact oracle cannot mesh the part: {ex}", entity=part.name) from None
    except Exception as ex:  # manifold3d 4.x raises its own ManifoldError
        if type(ex).__name__ != "ManifoldError":
            raise
        raise SceneError(f"the exact oracle cannot mesh the part: {ex}", entity=part.name) from None
