"""The seed's principal axes of a part: feature directions of a tree, face and inertia directions
of a mesh."""

from __future__ import annotations

import math

import numpy as np

from .. import model as m
from .boxes import part_envelope
from .curves import curve_loop, curve_normal, plane_frame, revsolid_plane_normal
from .poses import frame_xz, unit

__all__ = ["principal_axes"]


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
            x, y, z = frame_xz(prim.x_axis, prim.z_axis)
            for ax, L in zip((x, y, z), prim.size):
                # a box is the lexsolid of a rectangle: two edges along x, two along y, a vector along z
                out.extend([(ax, float(L))] * (1 if ax is z else 2))
        elif isinstance(prim, m.Ellipsoid):
            x, y, z = frame_xz(prim.x_axis, prim.z_axis)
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
