"""Quaternions, poses and their composition, interpolation and action on points.

Poses are ``(7,) float`` arrays ``[tx, ty, tz, qw, qx, qy, qz]``: the rigid motion applied to a part's
assembled geometry, a point ``p`` goes to ``R(q) p + t`` (see ``docs/plan-format.md``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "IDENTITY", "unit", "quat_matrix", "matrix_quat", "quat_from_axis_angle", "quat_multiply",
    "quat_from_euler_xyz", "quat_angle", "rotation_between", "pose", "pose_matrix", "matrix_pose",
    "compose", "inverse", "interpolate", "transform_points", "frame_xz", "direction_label",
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


def quat_multiply(a, b) -> np.ndarray:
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
    q = quat_multiply(quat_from_axis_angle((0, 0, 1), rz), quat_multiply(quat_from_axis_angle((0, 1, 0), ry),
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
    q = quat_multiply(a[3:7], b[3:7])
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


# ------------------------------------------------------------------------------------------- frames


def frame_xz(x_axis, z_axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = unit(z_axis)
    x = unit(np.asarray(x_axis) - np.dot(x_axis, z) * z)
    return x, np.cross(z, x), z


def direction_label(d, digits: int = 3) -> str:
    """``+x``, ``-z``, ... for a world axis, else the direction's three numbers, ``(0.6, 0.8, 0)``
    (``digits`` significant digits), for messages and the plan's ``tried`` labels."""
    d = np.asarray(d, dtype=np.float64)
    for k, ax in enumerate("xyz"):
        if abs(abs(d[k]) - 1.0) < 1e-9:
            return ("+" if d[k] > 0 else "-") + ax
    return "(" + ", ".join(f"{float(x):.{digits}g}" for x in d) + ")"
