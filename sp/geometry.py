"""Poses, curve frames, envelopes and principal axes.

No collision or planning here (this module imports neither fcl, ompl nor torch).

Poses are ``(7,) float`` arrays ``[tx, ty, tz, qw, qx, qy, qz]``: the rigid motion applied to a part's
assembled geometry, a point ``p`` goes to ``R(q) p + t`` (see ``docs/plan-format.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import model as m
from .errors import SceneError

__all__ = [
    "IDENTITY", "pose", "pose_matrix", "matrix_pose", "compose", "inverse", "interpolate",
    "transform_points", "quat_from_euler_xyz", "quat_from_axis_angle", "quat_matrix", "matrix_quat",
    "quat_angle", "rotation_between", "plane_frame", "curve_normal", "Box", "envelope",
    "part_envelope", "principal_axes", "transformed", "conic_points", "curve_loop", "unit",
]

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
IDENTITY.setflags(write=False)


def unit(v) -> np.ndarray:
    """``v`` scaled to length 1; raises ValueError for a zero vector."""
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not n > 0 or not math.isfinite(n):
        raise ValueError("zero or non-finite vector has no direction")
    return v / n


# ---------------------------------------------------------------------------------------- rotations


def quat_matrix(q) -> np.ndarray:
    """Rotation matrix ``(3, 3)`` of a quaternion ``[w, x, y, z]`` (normalised first)."""
    w, x, y, z = unit(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quat(R) -> np.ndarray:
    """Quaternion ``[w, x, y, z]`` with ``w >= 0`` of a rotation matrix ``(3, 3)``."""
    R = np.asarray(R, dtype=np.float64)
    t = np.trace(R)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q = unit(q)
    return -q if q[0] < 0 else q


def quat_from_axis_angle(axis, angle: float) -> np.ndarray:
    a = unit(axis)
    h = 0.5 * float(angle)
    return np.array([math.cos(h), *(math.sin(h) * a)])


def _qmul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_from_euler_xyz(rx: float, ry: float, rz: float) -> np.ndarray:
    """Extrinsic x-y-z Euler angles (radians): rotate about world x, then world y, then world z."""
    q = _qmul(quat_from_axis_angle((0, 0, 1), rz), _qmul(quat_from_axis_angle((0, 1, 0), ry),
                                                          quat_from_axis_angle((1, 0, 0), rx)))
    return -q if q[0] < 0 else q


def quat_angle(q) -> float:
    """The rotation angle (radians, in [0, pi]) of a quaternion."""
    w = abs(float(unit(q)[0]))
    return 2.0 * math.acos(min(1.0, w))


def rotation_between(a, b) -> np.ndarray:
    """The shortest rotation (quaternion) taking direction ``a`` to direction ``b``."""
    a, b = unit(a), unit(b)
    c = float(np.dot(a, b))
    if c > 1 - 1e-12:
        return np.array([1.0, 0, 0, 0])
    if c < -1 + 1e-12:
        perp = np.cross(a, [1.0, 0, 0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0, 1.0, 0])
        return quat_from_axis_angle(perp, math.pi)
    axis = np.cross(a, b)
    return quat_from_axis_angle(axis, math.acos(c))


# -------------------------------------------------------------------------------------------- poses


def pose(t=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """A pose ``(7,)`` from a translation and a quaternion ``[w, x, y, z]`` (normalised, ``w >= 0``)."""
    qq = unit(q)
    if qq[0] < 0:
        qq = -qq
    return np.concatenate([np.asarray(t, dtype=np.float64).reshape(3), qq])


def pose_matrix(p) -> np.ndarray:
    """Homogeneous matrix ``(4, 4)`` of a pose ``(7,)``."""
    p = np.asarray(p, dtype=np.float64)
    T = np.eye(4)
    T[:3, :3] = quat_matrix(p[3:7])
    T[:3, 3] = p[:3]
    return T


def matrix_pose(T) -> np.ndarray:
    T = np.asarray(T, dtype=np.float64)
    return np.concatenate([T[:3, 3], matrix_quat(T[:3, :3])])


def compose(a, b) -> np.ndarray:
    """The pose ``a`` applied after ``b`` (``T_a @ T_b``)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    q = _qmul(a[3:7], b[3:7])
    return pose(quat_matrix(a[3:7]) @ b[:3] + a[:3], q)


def inverse(p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    qi = np.array([p[3], -p[4], -p[5], -p[6]])
    return pose(-(quat_matrix(qi) @ p[:3]), qi)


def interpolate(a, b, s: float) -> np.ndarray:
    """The pose a fraction ``s`` of the way from ``a`` to ``b``: linear in translation, spherical
    (shortest arc) in rotation, as ``docs/plan-format.md`` defines a path segment."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    t = (1 - s) * a[:3] + s * b[:3]
    qa, qb = unit(a[3:7]), unit(b[3:7])
    d = float(np.dot(qa, qb))
    if d < 0:
        qb, d = -qb, -d
    if d > 1 - 1e-10:
        q = (1 - s) * qa + s * qb
    else:
        th = math.acos(d)
        q = (math.sin((1 - s) * th) * qa + math.sin(s * th) * qb) / math.sin(th)
    return pose(t, q)


def transform_points(p, points) -> np.ndarray:
    """Points ``(n, 3)`` moved by pose ``p``."""
    p = np.asarray(p, dtype=np.float64)
    return np.asarray(points, dtype=np.float64) @ quat_matrix(p[3:7]).T + p[:3]


# ------------------------------------------------------------------------------------ planar curves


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


def _conic_quadratic(c) -> np.ndarray:
    A, B, C, D, E, F = c
    return np.array([[A, B / 2, D / 2], [B / 2, C, E / 2], [D / 2, E / 2, F]])


def _conic_from_quadratic(Q) -> np.ndarray:
    return np.array([Q[0, 0], 2 * Q[0, 1], Q[1, 1], 2 * Q[0, 2], 2 * Q[1, 2], Q[2, 2]])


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


# ---------------------------------------------------------------------------------------- envelopes


@dataclass(frozen=True, eq=False)
class Box:
    """An axis-aligned box, ``lo`` and ``hi`` ``(3,) float``."""

    lo: np.ndarray
    hi: np.ndarray

    def __eq__(self, other) -> bool:
        if not isinstance(other, Box):
            return NotImplemented
        return bool(np.array_equal(self.lo, other.lo) and np.array_equal(self.hi, other.hi))

    def __hash__(self) -> int:
        return hash((np.asarray(self.lo, dtype=float).tobytes(), np.asarray(self.hi, dtype=float).tobytes()))

    @staticmethod
    def of_points(points) -> "Box":
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return Box(p.min(axis=0), p.max(axis=0))

    def union(self, other: "Box") -> "Box":
        return Box(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def intersection(self, other: "Box") -> "Box":
        return Box(np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    @property
    def empty(self) -> bool:
        return bool(np.any(self.hi < self.lo))

    @property
    def size(self) -> np.ndarray:
        return self.hi - self.lo

    @property
    def center(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.hi - self.lo))

    def padded(self, d: float) -> "Box":
        return Box(self.lo - d, self.hi + d)

    def overlaps(self, other: "Box", tol: float = 0.0) -> bool:
        """Whether the interiors overlap by more than ``tol`` on every axis."""
        return bool(np.all(np.minimum(self.hi, other.hi) - np.maximum(self.lo, other.lo) > tol))

    def moved(self, t) -> "Box":
        t = np.asarray(t, dtype=np.float64)
        return Box(self.lo + t, self.hi + t)

    def to_json(self) -> dict:
        return {"min": [float(v) for v in self.lo], "max": [float(v) for v in self.hi]}


def _circle_extent(radius: float, normal) -> np.ndarray:
    n = unit(normal)
    return radius * np.sqrt(np.clip(1.0 - n * n, 0.0, None))


def _curve_box(curve, normal) -> Box:
    if isinstance(curve, m.Circle):
        e = _circle_extent(curve.radius, curve_normal(curve, normal))
        return Box(curve.center - e, curve.center + e)
    pts = curve_loop(curve, normal, 1024)
    b = Box.of_points(pts)
    if isinstance(curve, m.Polygon):
        return b
    pad = 2e-5 * b.diagonal  # sagitta of 1024 chords per turn, rounded up
    return b.padded(pad)


def envelope(node) -> Box:
    """The envelope (axis-aligned bounding box) of a tree, by the seed's rules: union takes the
    larger extent on each axis, intersection the smaller, difference the first operand's; a lexsolid
    is its curve's box and that box moved by the vector; a revsolid is bounded exactly for polygons
    (extremes of the revolved circles of the corners) and closely for curved profiles."""
    # iterative post-order so that deep trees do not hit the recursion limit
    out: dict[int, Box] = {}
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        n, done = stack.pop()
        if isinstance(n, m.Boolean):
            if not done:
                stack.append((n, True))
                stack.append((n.b, False))
                stack.append((n.a, False))
                continue
            a, b = out[id(n.a)], out[id(n.b)]
            if isinstance(n, m.Union):
                out[id(n)] = a.union(b)
            elif isinstance(n, m.Intersection):
                out[id(n)] = a.intersection(b)
            else:
                out[id(n)] = a
        else:
            out[id(n)] = _primitive_box(n)
    return out[id(node)]


def _primitive_box(p) -> Box:
    if isinstance(p, m.LexSolid):
        b = _curve_box(p.curve, p.vector)
        return b.union(b.moved(p.vector))
    if isinstance(p, m.RevSolid):
        return _revsolid_box(p)
    if isinstance(p, m.Block):
        return Box.of_points(_block_corners(p.corner, p.size, p.x_axis, p.z_axis))
    if isinstance(p, m.Wedge):
        x, y, z = _frame_xz(p.x_axis, p.z_axis)
        sx, sy, sz = p.size
        pts = [p.corner + a * x + b * y + c * z
               for (a, c) in ((0, 0), (sx, 0), (0, sz), (p.top_x, sz)) for b in (0, sy)]
        return Box.of_points(pts)
    if isinstance(p, m.Cylinder):
        e = _circle_extent(p.radius, p.axis)
        top = p.center + p.height * unit(p.axis)
        return Box(np.minimum(p.center, top) - e, np.maximum(p.center, top) + e)
    if isinstance(p, m.ConeFrustum):
        top = p.center + p.height * unit(p.axis)
        e0, e1 = _circle_extent(p.radius, p.axis), _circle_extent(p.top_radius, p.axis)
        return Box(np.minimum(p.center - e0, top - e1), np.maximum(p.center + e0, top + e1))
    if isinstance(p, m.Sphere):
        return Box(p.center - p.radius, p.center + p.radius)
    if isinstance(p, m.Torus):
        n = unit(p.axis)
        e = _circle_extent(p.major + p.minor, n) + p.minor * np.abs(n)
        return Box(p.center - e, p.center + e)
    if isinstance(p, m.Ellipsoid):
        x, y, z = _frame_xz(p.x_axis, p.z_axis)
        R = np.stack([x, y, z], axis=1) * p.lengths
        e = np.sqrt(np.sum(R * R, axis=1))
        return Box(p.center - e, p.center + e)
    raise ValueError(f"not a solid: {type(p).__name__}")


def _frame_xz(x_axis, z_axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = unit(z_axis)
    x = unit(np.asarray(x_axis) - np.dot(x_axis, z) * z)
    return x, np.cross(z, x), z


def _block_corners(corner, size, x_axis, z_axis) -> np.ndarray:
    x, y, z = _frame_xz(x_axis, z_axis)
    return np.array([corner + a * size[0] * x + b * size[1] * y + c * size[2] * z
                     for a in (0, 1) for b in (0, 1) for c in (0, 1)])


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


def _revsolid_box(p: m.RevSolid) -> Box:
    a0 = p.axis.start
    d = unit(p.axis.vector)
    nrm = revsolid_plane_normal(p)
    pts = curve_loop(p.curve, nrm, 256) if not isinstance(p.curve, m.Polygon) else p.curve.points
    rel = pts - a0
    along = rel @ d
    radial = rel - np.outer(along, d)
    rho = np.linalg.norm(radial, axis=1)
    if p.full_turn:
        e = np.sqrt(np.clip(1 - d * d, 0, None))
        centres = a0 + np.outer(along, d)
        lo = np.min(centres - np.outer(rho, e), axis=0)
        hi = np.max(centres + np.outer(rho, e), axis=0)
    else:
        # each point sweeps an arc: its extremes are at the end angles or where the tangent is
        # perpendicular to a world axis; sample the arc finely and include the end angles
        span = (p.end_angle - p.start_angle)
        ang = np.linspace(p.start_angle, p.end_angle, max(8, int(abs(span) / (2 * math.pi) * 512) + 2))
        u = radial / np.where(rho > 0, rho, 1.0)[:, None]
        w = np.cross(d, u)
        allp = []
        for t in ang:
            allp.append(a0 + np.outer(along, d) + rho[:, None] * (math.cos(t) * u + math.sin(t) * w))
        allp = np.concatenate(allp)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = float(rho.max()) * (1 - math.cos(abs(span) / (len(ang) - 1) / 2))
        lo, hi = lo - pad, hi + pad
    if not isinstance(p.curve, m.Polygon):
        pad = 2e-4 * float(np.max(rho) + 1e-300)
        lo, hi = lo - pad, hi + pad
    return Box(lo, hi)


def part_envelope(part: m.Part) -> Box:
    """A part's envelope: by the seed's rules for a tree, the vertices' box for a mesh."""
    if part.solid is not None:
        return envelope(part.solid)
    return Box.of_points(part.mesh.vertices)


# ----------------------------------------------------------------------------------- principal axes


def _feature_axes(node) -> list[tuple[np.ndarray, float]]:
    """The seed's features: each lexsolid's extrusion vector, each revsolid's axis, each polygon
    line, each conic's axis lines; as (unit direction, length)."""
    out: list[tuple[np.ndarray, float]] = []
    for prim, _sign in m.primitives(node):
        if isinstance(prim, m.LexSolid):
            L = float(np.linalg.norm(prim.vector))
            if L > 0:
                out.append((prim.vector / L, L))
            out.extend(_curve_axes(prim.curve, prim.vector))
        elif isinstance(prim, m.RevSolid):
            v = prim.axis.vector
            L = float(np.linalg.norm(v))
            if L > 0:
                out.append((v / L, L))
            try:
                out.extend(_curve_axes(prim.curve, revsolid_plane_normal(prim)))
            except ValueError:
                pass
        elif isinstance(prim, (m.Cylinder, m.ConeFrustum)):
            out.append((unit(prim.axis), prim.height))
        elif isinstance(prim, m.Torus):
            out.append((unit(prim.axis), 2 * prim.minor))
        elif isinstance(prim, (m.Block, m.Wedge)):
            x, y, z = _frame_xz(prim.x_axis, prim.z_axis)
            for ax, L in zip((x, y, z), prim.size):
                # a box is the lexsolid of a rectangle: two edges along x, two along y, a vector along z
                out.extend([(ax, float(L))] * (1 if ax is z else 2))
        elif isinstance(prim, m.Ellipsoid):
            x, y, z = _frame_xz(prim.x_axis, prim.z_axis)
            out.extend((ax, 2 * float(L)) for ax, L in zip((x, y, z), prim.lengths))
    return out


def _curve_axes(curve, normal) -> list[tuple[np.ndarray, float]]:
    out = []
    if isinstance(curve, m.Polygon):
        for ln in curve.lines:
            L = float(np.linalg.norm(ln.vector))
            if L > 0:
                out.append((ln.vector / L, L))
    elif isinstance(curve, m.Composite):
        for seg in curve.curves:
            if isinstance(seg, m.Line):
                L = float(np.linalg.norm(seg.vector))
                if L > 0:
                    out.append((seg.vector / L, L))
    elif isinstance(curve, m.Conic):
        nrm = curve_normal(curve, normal)
        x, y, _ = plane_frame(nrm)
        A, B, C = curve.coefficients[:3]
        lam, vec = np.linalg.eigh(np.array([[A, B / 2], [B / 2, C]]))
        pts = curve_loop(curve, nrm, 128)
        ext = float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1))) * 2
        for k in range(2):
            out.append((unit(vec[0, k] * x + vec[1, k] * y), ext))
    return out


def _canonical(d: np.ndarray) -> np.ndarray:
    i = int(np.argmax(np.abs(d)))
    return -d if d[i] < 0 else d


def principal_axes(part: m.Part, angle_tol: float = 1e-6, min_axes: int = 3) -> list[np.ndarray]:
    """The seed's principal axes of a part, best first, as unit vectors ``(3,)`` (a direction and its
    opposite are one axis; the sign is canonical: the largest component positive).

    Features are grouped by direction; groups are ordered by how many features share the direction
    (a plate with many bolt holes is removed along the holes), then by total length. Envelope axes
    (world x, y, z, longest extent first) complete the list to at least ``min_axes``. Mesh parts use
    the directions of their large flat faces and their inertia axes instead of CSG features.
    """
    if part.solid is not None:
        feats = _feature_axes(part.solid)
    else:
        feats = _mesh_axes(part.mesh)
    groups: list[list] = []  # [direction, count, total length]
    cos_tol = math.cos(max(angle_tol, 1e-12))
    for d, L in feats:
        d = _canonical(np.asarray(d, dtype=np.float64))
        for g in groups:
            if abs(float(np.dot(g[0], d))) >= cos_tol:
                g[1] += 1
                g[2] += L
                break
        else:
            groups.append([d, 1, L])
    groups.sort(key=lambda g: (-g[1], -g[2]))
    axes = [g[0] for g in groups]
    if len(axes) < min_axes:
        box = part_envelope(part)
        for i in np.argsort(-box.size, kind="stable"):
            e = np.zeros(3)
            e[i] = 1.0
            if all(abs(float(np.dot(a, e))) < cos_tol for a in axes):
                axes.append(e)
            if len(axes) >= min_axes:
                break
    return [np.array(a) + 0.0 for a in axes]  # + 0.0 turns -0.0 into 0.0


def _mesh_axes(mesh: m.MeshData) -> list[tuple[np.ndarray, float]]:
    v, f = mesh.vertices, mesh.faces
    tri = v[f]
    cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    ok = area > 0
    normals = cr[ok] / (2 * area[ok, None])
    area = area[ok]
    feats: list[tuple[np.ndarray, float]] = []
    total = float(area.sum()) or 1.0
    # dominant flat-face directions: greedy clustering of the largest faces by normal line
    order = np.argsort(-area)
    used = np.zeros(len(area), dtype=bool)
    cos_t = math.cos(math.radians(2.0))
    for i in order[: min(len(order), 4096)]:
        if used[i]:
            continue
        dots = np.abs(normals @ normals[i])
        members = (dots >= cos_t) & ~used
        share = float(area[members].sum()) / total
        used |= members
        if share >= 0.05:
            k = max(1, int(round(share * 20)))
            feats.extend([(normals[i], share)] * k)
    # inertia (covariance of the surface) axes
    c = (tri.mean(axis=1) * area[:, None] if len(area) else tri.mean(axis=1)).sum(axis=0) / total
    d = tri.mean(axis=1)[ok] - c
    cov = (d * area[:, None]).T @ d / total
    w, vec = np.linalg.eigh(cov)
    for k in np.argsort(-w):
        feats.append((vec[:, k], float(math.sqrt(max(w[k], 0.0)))))
    return feats


# ------------------------------------------------------------------------------------ transforming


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
            x, y, z = _frame_xz(p.x_axis, p.z_axis)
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
            x, y, z = _frame_xz(p.x_axis, p.z_axis)
            return m.Ellipsoid(p.lengths * s, self.pt(p.center), R @ x, R @ z, name=p.name)
        raise ValueError(f"not a solid: {type(p).__name__}")


def polygon_self_intersection(p2, tol: float = 0.0) -> tuple[int, int] | None:
    """The first pair ``(i, j)`` of edges of the closed 2-D polygon ``p2`` ``(n, 2)`` that cross or
    overlap (adjacent edges may only share their common corner), or None for a simple polygon.

    Only edges whose boxes (padded by ``tol``) overlap are tested, found in about linear time and
    memory for the polygons of real parts (see :func:`_overlapping_boxes`): a polygon of a million
    edges is checked in seconds. A polygon that would need more than about ``50 n`` tests (many
    long edges crossing each other's boxes, like the spikes of a star) raises a SceneError saying
    that it is too complex to check.
    """
    p = np.asarray(p2, dtype=np.float64)
    n = len(p)
    if n == 0:
        return None
    if not np.all(np.isfinite(p)):
        raise SceneError("polygon has a coordinate that is not a finite number")
    a = p
    b = np.roll(p, -1, axis=0)
    lo = np.minimum(a, b) - tol
    hi = np.maximum(a, b) + tol
    for i, j in _overlapping_boxes(lo, hi).tolist():
        if _edges_conflict(a, b, i, j, n, tol):
            return (i, j)
    return None


_PAIR_BUDGET = 50
"""Most box pairs per edge that polygon_self_intersection tests (beyond a fixed allowance)."""


def _too_complex(n: int, what: str) -> SceneError:
    return SceneError(f"polygon of {n} edges is too complex to check for self-intersection: {what} "
                      f"exceed the budget of {_PAIR_BUDGET} per edge (simplify the curve)")


def _overlapping_boxes(lo, hi) -> np.ndarray:
    """The pairs ``(i, j)``, ``i < j``, of the closed boxes ``[lo, hi]`` ``(n, 2)`` that overlap,
    sorted, as a ``(k, 2)`` int array.

    Candidates come from the cheapest of three schemes, each costed first in O(n log n): a sweep
    along x (each box meets the boxes that start within its x-range), the same along y, and a
    hierarchy of uniform grids (:func:`_grid_ranges`). The sweeps suit long thin axis-aligned
    edges side by side (a comb), the grids uniform or clustered edges (a dense curve, a cluster
    beside a few long edges, a diagonal staircase). Past ``4 b`` candidates or ``b`` overlapping
    pairs (``b = 50 n + 100000``) a SceneError says the polygon is too complex to check.
    """
    n = len(lo)
    budget = _PAIR_BUDGET * n + 100_000
    origin = lo.min(axis=0)
    span = float(np.max(hi.max(axis=0) - origin))
    if not math.isfinite(span):
        raise SceneError("polygon is too large to check for self-intersection")
    sweeps = []
    for ax in (0, 1):
        order = np.argsort(lo[:, ax], kind="stable")
        end = np.searchsorted(lo[order, ax], hi[order, ax], "right")
        cnt = np.maximum(end - np.arange(1, n + 1), 0)
        sweeps.append((int(cnt.sum()), order, cnt))
    cost_g = sum(int(r[2].sum()) for r in _grid_ranges(lo, hi, origin, span, counts_only=True))
    best = min(sweeps[0][0], sweeps[1][0], cost_g)
    if best > 4 * budget:
        raise _too_complex(n, "the candidate pairs")
    if best == cost_g:
        ranges = _grid_ranges(lo, hi, origin, span, counts_only=False)
    else:
        _, order, cnt = sweeps[0] if best == sweeps[0][0] else sweeps[1]
        ranges = iter([(order, np.arange(1, n + 1), cnt, order)])
    found: list[np.ndarray] = []
    nfound = 0
    for src, first, cnt, members in ranges:
        for i, j in _range_pairs(src, first, cnt, members):
            i, j = np.minimum(i, j), np.maximum(i, j)
            keep = (i != j) & np.all(lo[i] <= hi[j], axis=1) & np.all(lo[j] <= hi[i], axis=1)
            if not np.any(keep):
                continue
            found.append(np.unique(i[keep] * n + j[keep]))
            nfound += len(found[-1])
            if nfound > 2 * budget:
                found = [np.unique(np.concatenate(found))]
                nfound = len(found[0])
                if nfound > budget:
                    raise _too_complex(n, "the edge pairs whose boxes overlap")
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    keys = np.unique(np.concatenate(found))
    if len(keys) > budget:
        raise _too_complex(n, "the edge pairs whose boxes overlap")
    return np.stack([keys // n, keys % n], axis=1)


def _range_pairs(src, first, cnt, members, chunk: int = 1 << 20):
    """``(i, j)`` arrays, about ``chunk`` at a time, for every ``i = src[e]`` and ``j`` in
    ``members[first[e]:first[e] + cnt[e]]``."""
    ends = np.cumsum(cnt)
    start = 0
    while start < len(cnt):
        base = int(ends[start - 1]) if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, base + chunk, "right")))
        cc = cnt[start:stop]
        tot = int(ends[stop - 1]) - base
        if tot:
            i = np.repeat(src[start:stop], cc)
            k = np.repeat(first[start:stop] - (ends[start:stop] - cc), cc) + np.arange(base, base + tot)
            yield i, members[k]
        start = stop


def _grid_ranges(lo, hi, origin, span: float, counts_only: bool):
    """Candidates from a hierarchy of uniform grids, one level at a time, as ``(src, first, cnt,
    members)`` for :func:`_range_pairs` (``src`` and ``first`` None when ``counts_only``).

    Each box goes to the finest grid (cell sizes ``c0 4^l``, ``c0`` twice the median box size)
    whose cells are no smaller than the box, so that it lies in at most 2 x 2 of them; then every
    box looks up the boxes of its own and of every coarser level in the cells it touches there."""
    n = len(lo)
    size = np.max(hi - lo, axis=1)
    c0 = 2.0 * float(np.median(size))
    if not c0 > 0:
        pos = size[size > 0]
        c0 = float(pos.min()) if len(pos) else (span or 1.0)
    c0 = max(c0, span / 2.0 ** 30)  # cell indices below 2^31 on each axis: keys fit in int64
    R = 4.0
    level = np.zeros(n, dtype=np.int64)
    big = size > c0
    if np.any(big):
        level[big] = np.ceil(np.log(size[big] / c0) / math.log(R)).astype(np.int64)
        while True:  # rounding: no box larger than its level's cells
            short = size > c0 * R ** level
            if not np.any(short):
                break
            level[short] += 1
    ids = np.arange(n, dtype=np.int64)
    for L in np.unique(level).tolist():
        c = c0 * R ** L
        q = ids[level <= L]
        qk, qe = _cell_entries(lo[q], hi[q], origin, c, q)
        mine = level[qe] == L
        order = np.argsort(qk[mine], kind="stable")
        mk, me = qk[mine][order], qe[mine][order]
        first = np.searchsorted(mk, qk, "left")
        cnt = np.searchsorted(mk, qk, "right") - first
        yield (None, None, cnt, None) if counts_only else (qe, first, cnt, me)


def _cell_entries(lo, hi, origin, c: float, ids):
    """``(cell keys, ids)``: one entry for every cell of size ``c`` (from ``origin``) that each box
    ``[lo, hi]``, no larger than ``c``, touches: at most 2 x 2 a box."""
    i0 = np.floor((lo - origin) / c).astype(np.int64)
    i1 = np.floor((hi - origin) / c).astype(np.int64)
    keys, out = [], []
    for dx in (0, 1):
        for dy in (0, 1):
            ok = (i0[:, 0] + dx <= i1[:, 0]) & (i0[:, 1] + dy <= i1[:, 1])
            keys.append(((i0[ok, 0] + dx) << 31) + (i0[ok, 1] + dy))
            out.append(ids[ok])
    return np.concatenate(keys), np.concatenate(out)


def _edges_conflict(a, b, i, j, n, tol) -> bool:
    p, r = a[i], b[i] - a[i]
    q, s = a[j], b[j] - a[j]
    adjacent = (j == i + 1) or (i == 0 and j == n - 1)
    cross = r[0] * s[1] - r[1] * s[0]
    qp = q - p
    rr, ss = float(np.dot(r, r)), float(np.dot(s, s))
    if rr == 0 or ss == 0:
        return False
    eps = tol / math.sqrt(max(rr, ss))
    if abs(cross) <= 1e-12 * math.sqrt(rr * ss):
        # parallel: conflict only when collinear and overlapping beyond a shared corner
        if abs(qp[0] * r[1] - qp[1] * r[0]) > tol * math.sqrt(rr):
            return False
        t0 = float(np.dot(qp, r)) / rr
        t1 = t0 + float(np.dot(s, r)) / rr
        lo_, hi_ = min(t0, t1), max(t0, t1)
        overlap = min(1.0, hi_) - max(0.0, lo_)
        return overlap > eps
    t = (qp[0] * s[1] - qp[1] * s[0]) / cross
    u = (qp[0] * r[1] - qp[1] * r[0]) / cross
    if adjacent:
        # they share one corner; any other common point is a fold-back
        return False
    return -eps < t < 1 + eps and -eps < u < 1 + eps
