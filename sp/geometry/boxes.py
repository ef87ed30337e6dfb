"""Axis-aligned boxes and envelopes of trees and parts, by the seed's rules."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import model as m
from .curves import curve_loop, curve_normal, revsolid_plane_normal
from .poses import frame_xz, unit

__all__ = ["Box", "envelope", "part_envelope"]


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
        x, y, z = frame_xz(p.x_axis, p.z_axis)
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
        x, y, z = frame_xz(p.x_axis, p.z_axis)
        R = np.stack([x, y, z], axis=1) * p.lengths
        e = np.sqrt(np.sum(R * R, axis=1))
        return Box(p.center - e, p.center + e)
    raise ValueError(f"not a solid: {type(p).__name__}")


def _block_corners(corner, size, x_axis, z_axis) -> np.ndarray:
    x, y, z = frame_xz(x_axis, z_axis)
    return np.array([corner + a * size[0] * x + b * size[1] * y + c * size[2] * z
                     for a in (0, 1) for b in (0, 1) for c in (0, 1)])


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
