"""The states of sp's OMPL queries (:mod:`planners.ompl_se3`): the pivot where a part is held,
its parametrisation about that pivot, and the state spaces of the stages (SE(3), R^3, R^4, R^6)
with their states' sp poses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sp import geometry as g

from .kit import bearings, radius_about

__all__ = ["held_box", "pivot_of", "qrot", "qexp", "Parametrisation", "Space"]


def held_box(world, name: str) -> g.Box | None:
    """Where the part is held: the union of the overlaps of its box with the boxes of the present
    parts it touches (:func:`planners.kit.bearings`), or None where it touches none."""
    lo, hi = None, None
    for _, bear in bearings(world, name):
        lo = bear.lo if lo is None else np.minimum(lo, bear.lo)
        hi = bear.hi if hi is None else np.maximum(hi, bear.hi)
    return None if lo is None else g.Box(lo, hi)


def pivot_of(world, name: str) -> np.ndarray:
    """Where the part is held: the centre of :func:`held_box` (the centre of its own box where it
    touches none)."""
    held = held_box(world, name)
    return world.part_box(name).center if held is None else 0.5 * (held.lo + held.hi)


def qrot(q, v) -> tuple[float, float, float]:
    """``R(q) v`` with plain floats (faster than numpy for one vector)."""
    w, x, y, z = q
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def qexp(a0: float, a1: float, a2: float, scale: float) -> tuple[float, float, float, float]:
    """The quaternion of the rotation vector ``(a0, a1, a2) / scale``."""
    th = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2) / scale
    if th < 1e-12:
        return (1.0, 0.5 * a0 / scale, 0.5 * a1 / scale, 0.5 * a2 / scale)
    s = math.sin(0.5 * th) / (th * scale)
    return (math.cos(0.5 * th), a0 * s, a1 * s, a2 * s)


@dataclass
class Parametrisation:
    """States of one query and their sp poses: the pivot, the part's radius about it, and the
    translation bounds (see the module docstring)."""

    pivot: np.ndarray
    radius: float
    lo: np.ndarray
    hi: np.ndarray

    @staticmethod
    def make(world, part: str, *, margin: float, pivot: np.ndarray | None = None) -> "Parametrisation":
        box = world.part_box(part)
        pv = pivot_of(world, part) if pivot is None else np.asarray(pivot, dtype=np.float64)
        radius = radius_about(world, part, pv)
        m = margin * radius + 2 * world.unit + world.tolerance
        b = world.boundary
        # translations that take any point of the part (within a radius of the pivot) from beyond
        # one side of the boundary to beyond the other
        lo = np.minimum(b.lo - pv - radius, b.lo - box.hi) - m
        hi = np.maximum(b.hi - pv + radius, b.hi - box.lo) + m
        return Parametrisation(pv.astype(np.float64), radius, lo, hi)

    def pose(self, x, q) -> np.ndarray:
        """The sp pose ``(7,)`` of translation ``x`` and quaternion ``q`` about the pivot."""
        p = self.pivot
        rx, ry, rz = qrot(q, p)
        return np.array([p[0] + x[0] - rx, p[1] + x[1] - ry, p[2] + x[2] - rz, q[0], q[1], q[2], q[3]])

    def state_of_pose(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """``(x, q)`` of an sp pose."""
        pose = np.asarray(pose, dtype=np.float64)
        q = g.unit(pose[3:7])
        rp = np.array(qrot(q, self.pivot))
        return pose[:3] + rp - self.pivot, q


class Space:
    """One stage's OMPL state space and its states' sp poses.

    ``kind``: ``"r3"`` (translation), ``"r4"`` (translation and the angle about ``axis`` times the
    radius, within ``angle``), ``"r6"`` (translation and rotation vector times the radius, each
    component within ``angle``), ``"se3"`` (OMPL's SE(3) space)."""

    def __init__(self, ob, par: Parametrisation, kind: str, angle: float = math.pi, axis=None):
        self.par, self.kind = par, kind
        self.axis = None if axis is None else g.unit(axis)
        r = par.radius
        if kind == "se3":
            space = ob.SE3StateSpace()
            b = ob.RealVectorBounds(3)
        else:
            n = {"r3": 3, "r4": 4, "r6": 6}[kind]
            space = ob.RealVectorStateSpace(n)
            b = ob.RealVectorBounds(n)
            for k in range(3, n):
                b.setLow(k, -r * angle)
                b.setHigh(k, r * angle)
        for k in range(3):
            b.setLow(k, float(par.lo[k]))
            b.setHigh(k, float(par.hi[k]))
        space.setBounds(b)
        if kind == "se3":
            space.setSubspaceWeight(1, 2.0 * r)
        self.space = space

    def pose(self, s) -> np.ndarray:
        par = self.par
        if self.kind == "se3":
            q = s.rotation()
            return par.pose((s.getX(), s.getY(), s.getZ()), (q.w, q.x, q.y, q.z))
        if self.kind == "r3":
            return par.pose((s[0], s[1], s[2]), (1.0, 0.0, 0.0, 0.0))
        if self.kind == "r4":
            a = s[3]
            ax = self.axis
            return par.pose((s[0], s[1], s[2]), qexp(a * ax[0], a * ax[1], a * ax[2], par.radius))
        return par.pose((s[0], s[1], s[2]), qexp(s[3], s[4], s[5], par.radius))

    def coords(self, s) -> np.ndarray:
        """The state as numbers: ``(x, q)`` (7) for SE(3), else its real vector."""
        if self.kind == "se3":
            q = s.rotation()
            return np.array([s.getX(), s.getY(), s.getZ(), q.w, q.x, q.y, q.z])
        return np.array([s[k] for k in range({"r3": 3, "r4": 4, "r6": 6}[self.kind])])

    def pose_of_coords(self, c) -> np.ndarray:
        par = self.par
        if self.kind == "se3":
            return par.pose(c[:3], g.unit(c[3:7]))
        if self.kind == "r3":
            return par.pose(c[:3], (1.0, 0.0, 0.0, 0.0))
        if self.kind == "r4":
            ax = self.axis
            return par.pose(c[:3], qexp(c[3] * ax[0], c[3] * ax[1], c[3] * ax[2], par.radius))
        return par.pose(c[:3], qexp(c[3], c[4], c[5], par.radius))

    def interpolate(self, a, b, s: float) -> np.ndarray:
        """OMPL's interpolation between two coordinate vectors (linear; slerp for SE(3))."""
        if self.kind == "se3":
            pa = g.pose(a[:3], a[3:7])
            pb = g.pose(b[:3], b[3:7])
            return g.interpolate(pa, pb, s)
        return (1 - s) * a + s * b

    def alloc(self, x, q=(1.0, 0.0, 0.0, 0.0)):
        st = self.space.allocState()
        if self.kind == "se3":
            st.setXYZ(float(x[0]), float(x[1]), float(x[2]))
            r = st.rotation()
            r.w, r.x, r.y, r.z = (float(v) for v in q)
        else:
            for k in range(3):
                st[k] = float(x[k])
            if self.kind == "r4":
                st[3] = 0.0  # only the identity rotation is allocated in this space
            if self.kind == "r6":
                w = max(-1.0, min(1.0, float(q[0])))
                th = 2.0 * math.acos(abs(w))
                v = np.asarray(q[1:], dtype=float) * (1.0 if w >= 0 else -1.0)
                n = float(np.linalg.norm(v))
                a = v / n * th * self.par.radius if n > 1e-15 else np.zeros(3)
                for k in range(3):
                    st[3 + k] = float(a[k])
        return st
