"""CSG primitives to manifold3d solids, by the tessellation policy, with erosion.

Tessellation policy (see DESIGN.md, "Contact"): a mesh never creates interference the true solids
do not have. Material (a primitive reached through an even number of difference right-hand sides)
is tessellated *inside* its true shape: circles and conics by inscribed polygons, revolutions with
their profile pulled in by the chord's sagitta. Cavities (the right-hand side of a difference) are
tessellated *outside* their true shape: circumscribed polygons, profiles pushed out (chord counts:
:class:`sp.mesh.tessellation.Tessellation`).

``erosion`` shrinks every material primitive and grows every cavity by that distance: the collision
world uses meshes eroded by half the contact tolerance, so that parts that touch are a tolerance
apart and never collide, while a real overlap deeper than the tolerance still does.

Scale: manifold3d's 2-D sections (Clipper2) work on a fixed grid of 1e-8 and within about 2e10, so
a section much smaller than 1 (or larger than 2^20) is built in a frame scaled by a power of two
(:func:`_section_scale`) and its solid scaled back: a model meshes the same at any scale.
"""

from __future__ import annotations

import math

import numpy as np

from .. import geometry as g
from .. import model as m
from ..errors import SceneError
from .kernel import divisions, fill, manifold3d_module, placed
from .tessellation import Tessellation

__all__ = ["MAX_SECTION_POINTS", "primitive_manifold"]


# --------------------------------------------------------------------------------- 2-D sections


def _frame_for(curve, normal_hint):
    n = g.curve_normal(curve, normal_hint)
    x, y, n = g.plane_frame(n)
    return x, y, n


def _curve_radius(curve, normal) -> float:
    """A radius that sets the chord count for a curved boundary."""
    if isinstance(curve, m.Circle):
        return curve.radius
    pts = g.curve_loop(curve, normal, 256)
    return float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))


_SECTION_SIZES = (2.0 ** -4, 2.0 ** 20)
"""Sections whose size lies in this range are built unscaled (the results of earlier versions)."""


def _section_scale(p2, *lengths: float) -> float:
    """The power of two ``s`` by which a 2-D section (points ``p2`` and offsets of ``lengths``)
    is divided before manifold3d's CrossSection sees it: 1 for a size within
    :data:`_SECTION_SIZES`, else the one that brings the size to between 64 and 128. Clipper2
    rounds to 1e-8 absolute (a tiny section loses its offsets and holes) and refuses values beyond
    about 2e10; scaling by a power of two is exact."""
    p2 = np.asarray(p2, dtype=np.float64)
    size = max([float(np.max(np.abs(p2))) if p2.size else 0.0] + [abs(float(v)) for v in lengths])
    if not (size > 0 and math.isfinite(size)) or _SECTION_SIZES[0] <= size <= _SECTION_SIZES[1]:
        return 1.0
    return math.ldexp(1.0, math.frexp(size)[1] - 7)


MAX_SECTION_POINTS = 100_000
"""The most points of one curve that is meshed. manifold3d's triangulation of a section grows about
quadratically with its points on a bad shape (a staircase: 0.4 s at 10,000 points, 8 s at 40,000,
measured), so a polygon of a million edges would take hours; sp's own curves have at most a few
thousand points."""


def _section(curve, origin, x, y, n, sign: int, offset: float, tess: Tessellation, reach: float = 0.0):
    """The curve's region as a CrossSection in the frame (origin, x, y), divided by the scale ``s``
    of :func:`_section_scale` (``reach``: a later offset it must allow for), as ``(section, s)``;
    outer approximation of the true region for cavities (``sign`` < 0), inner for material; then
    offset by ``offset``."""
    mf = manifold3d_module()
    curved = not isinstance(curve, m.Polygon)
    extra = 0.0
    if curved:
        r = _curve_radius(curve, n)
        k = tess.segments(r)
        pts = g.curve_loop(curve, n, k)
        if sign < 0:
            # inscribed chords -> push out by the worst sagitta so that the polygon contains the curve
            extra = tess.sagitta(r, k) + 1e-12 * r
            if isinstance(curve, m.Conic) and curve.kind != "ellipse":
                extra = max(extra, _chord_gap(pts))
    else:
        pts = curve.points
    if len(pts) > MAX_SECTION_POINTS:
        raise SceneError(f"a curve of {len(pts)} points is more than sp meshes ({MAX_SECTION_POINTS}): "
                         "the triangulation of such a section takes hours; simplify the curve")
    rel = pts - origin
    p2 = np.stack([rel @ x, rel @ y], axis=1)
    d = (extra if sign < 0 else 0.0) + offset
    s = _section_scale(p2, d, reach)
    cs = fill(mf, [p2 / s], "NonZero")
    if d != 0.0:
        cs = cs.offset(d / s, mf.JoinType.Miter, 2.0)
    return cs, s


def _chord_gap(pts) -> float:
    """The largest distance from a chord's midpoint to the neighbouring sample points (bounds the
    sagitta of densely sampled smooth curves)."""
    if len(pts) < 3:
        return 0.0
    a, b, c = pts[:-2], pts[1:-1], pts[2:]
    mid = 0.5 * (a + c)
    return float(np.max(np.linalg.norm(b - mid, axis=1)))


# ------------------------------------------------------------------------------------ primitives


def _affine(cols, origin) -> np.ndarray:
    M = np.zeros((3, 4))
    M[:, 0], M[:, 1], M[:, 2] = cols
    M[:, 3] = origin
    return M


def _lexsolid(p: m.LexSolid, sign: int, e: float, tess: Tessellation):
    mf = manifold3d_module()
    v = p.vector
    x, y, n = _frame_for(p.curve, v)
    H = float(np.dot(v, n))
    if H < 0:
        n, y, H = -n, -y, -H  # keep (x, y, n) right-handed with n along the extrusion
    if H <= 0:
        raise SceneError("extrusion vector lies in the curve's plane", entity=p.name)
    origin = _curve_origin(p.curve)
    cos_t = H / float(np.linalg.norm(v))
    if e > 0 and cos_t < 1 - 1e-12:
        # oblique: each side face must move by e, which takes a different in-plane offset per edge
        cs, s = _section(p.curve, origin, x, y, n, sign, 0.0, tess, reach=e / cos_t)
        cs = _offset_oblique(cs, v, x, y, (e if sign > 0 else -e) / s)
    else:
        cs, s = _section(p.curve, origin, x, y, n, sign, -e if sign > 0 else e, tess)
    if cs.is_empty():
        return mf.Manifold()
    z0, z1 = (e, H - e) if sign > 0 else (-e, H + e)
    if z1 <= z0:
        return mf.Manifold()
    solid = mf.Manifold.extrude(cs, (z1 - z0) / s)
    # local (u, w, z) -> origin + s (u x + w y + z v / H) + z0 v / H
    M = _affine((s * x, s * y, s * (v / H)), origin + z0 * v / H)
    return placed(solid, M, s)


def _offset_oblique(cs, v, x, y, e: float):
    """Offset every edge of a section, swept along the oblique vector ``v``, so that the side face it
    sweeps moves by ``e`` (inward for e > 0): the edge moves in the plane by ``e / |nu . m|``, nu its
    in-plane normal and m the side face's normal."""
    mf = manifold3d_module()
    vh = v / np.linalg.norm(v)
    contours = []
    for c in cs.to_polygons():
        c = np.asarray(c, dtype=np.float64)
        k = len(c)
        if k < 3:
            continue
        a, b = c, np.roll(c, -1, axis=0)
        t2 = b - a
        ln = np.linalg.norm(t2, axis=1)
        keep = ln > 0
        a, t2, ln = a[keep], t2[keep], ln[keep]
        t2 = t2 / ln[:, None]
        nu2 = np.stack([-t2[:, 1], t2[:, 0]], axis=1)  # left normal: into the material
        t3 = t2[:, :1] * x + t2[:, 1:2] * y
        nu3 = nu2[:, :1] * x + nu2[:, 1:2] * y
        m3 = np.cross(t3, vh)
        m3 /= np.linalg.norm(m3, axis=1)[:, None]
        # (1 + 1e-6): Clipper rounds the section to about 1e-8; never erode less than e
        d = e * (1 + 1e-6) / np.abs(np.sum(nu3 * m3, axis=1))
        # offset lines: points q with (q - a_i) . nu_i = d_i; new corner i = lines i-1 and i
        pts = []
        kk = len(a)
        for i in range(kk):
            j = i - 1
            n1, n2 = nu2[j], nu2[i]
            c1 = float(np.dot(a[j], n1) + d[j])
            c2 = float(np.dot(a[i], n2) + d[i])
            det = n1[0] * n2[1] - n1[1] * n2[0]
            if abs(det) < 1e-9:
                pts.append(a[i] + d[i] * n2)
            else:
                pts.append(np.array([(c1 * n2[1] - c2 * n1[1]) / det, (n1[0] * c2 - n2[0] * c1) / det]))
        contours.append(np.array(pts))
    if not contours:
        return mf.CrossSection()
    return fill(mf, contours, "Positive")


def _curve_origin(curve) -> np.ndarray:
    if isinstance(curve, m.Polygon):
        return curve.lines[0].start
    if isinstance(curve, m.Circle):
        return curve.center
    if isinstance(curve, m.Conic):
        return curve.locus
    if isinstance(curve, m.Composite):
        return curve.curves[0].start
    raise SceneError(f"not a curve: {type(curve).__name__}")


def _revolve(profile_2d_fn, a0, d, u, start: float, end: float, full: bool, rmax: float, sign: int,
             e: float, tess: Tessellation, s: float = 1.0):
    """Revolve a profile (a function of the offset giving a CrossSection in (r, h) divided by the
    scale ``s``, see :func:`_section_scale`) about the axis through ``a0`` along ``d``; ``u`` is
    the direction of angle 0."""
    mf = manifold3d_module()
    cs = profile_2d_fn(-e if sign > 0 else e)
    if cs.is_empty():
        return mf.Manifold()
    # chords per turn: the sagitta at the largest radius stays within chord_rel of the radius and of
    # the profile's own width (a thin ring far from its axis needs more chords than its radius says)
    b = cs.bounds()
    width = max(min(float(b[2] - b[0]) * s, float(b[3] - b[1]) * s), 1e-12 * rmax)
    k = tess.segments(rmax, scale=min(rmax, width))
    if cs.is_empty():
        return mf.Manifold()
    w = np.cross(d, u)
    span = 2 * math.pi if full else abs(end - start)
    segs = k if full else max(3, int(math.ceil(k * span / (2 * math.pi))))
    # The revolve's chords put a profile point at radius r anywhere between r cos(a/2) and r
    # (a: the chord's angle). Material keeps only the profile points whose whole radial range
    # stays in the profile (P intersected with P stretched radially by 1/cos(a/2)); a cavity
    # takes the union, so that its chords still reach the true surface.
    f = 1.0 / math.cos(span / segs / 2)
    stretched = cs.scale((f, 1.0))
    cs = (cs ^ stretched) if sign > 0 else (cs + stretched)
    if cs.is_empty():
        return mf.Manifold()
    if full:
        solid = mf.Manifold.revolve(cs, k, 360.0)
        return placed(solid, _affine((s * u, s * w, s * d), a0), s)
    if end < start:
        start = end
    deg = math.degrees(span)
    solid = mf.Manifold.revolve(cs, divisions(mf, segs, deg), deg)
    # rotate so that angle 0 of the revolve is the start angle
    ca, sa = math.cos(start), math.sin(start)
    u0 = ca * u + sa * w
    w0 = np.cross(d, u0)
    solid = placed(solid, _affine((s * u0, s * w0, s * d), a0), s)
    if e <= 0 or sign == 0:
        return solid
    big = 4 * (rmax + abs(e) + s)
    hlo, hhi = _profile_h_range(cs)
    hlo, hhi = hlo * s, hhi * s
    u1 = math.cos(start + span) * u + math.sin(start + span) * w
    if sign > 0:
        # cut away a slab of half-width e around each end half-plane and a rod of radius e on the axis
        for ue in (u0, u1):
            nrm = np.cross(d, ue)
            slab = mf.Manifold.cube((big, 2 * e, (hhi - hlo) + 2 * big), center=False)
            slab = slab.transform(_affine((ue, nrm, d), a0 - e * nrm + (hlo - big) * d))
            solid = solid - slab
        rod = mf.Manifold.cylinder((hhi - hlo) + 2 * big, e * 1.0001 / math.cos(math.pi / 16), -1.0, 16)
        rod = rod.transform(_affine((u, w, d), a0 + (hlo - big) * d))
        return solid - rod
    # cavity: add a prism of thickness 2e around each end face
    for ue in (u0, u1):
        nrm = np.cross(d, ue)
        prism = mf.Manifold.extrude(cs, 2 * e / s)
        prism = placed(prism, _affine((s * ue, s * d, s * nrm), a0 - e * nrm), s)
        solid = solid + prism
    return solid


def _profile_h_range(cs) -> tuple[float, float]:
    b = cs.bounds()
    return float(b[1]), float(b[3])


def _revsolid(p: m.RevSolid, sign: int, e: float, tess: Tessellation):
    mf = manifold3d_module()
    a0 = p.axis.start
    d = g.unit(p.axis.vector)
    nrm = g.revsolid_plane_normal(p)
    u = np.cross(nrm, d)  # in the curve's plane, perpendicular to the axis
    pts = g.curve_loop(p.curve, nrm, 256)
    side = (pts - a0) @ u
    if np.mean(side) < 0:
        u = -u
    rel_all = g.curve_loop(p.curve, nrm, 64)
    rmax = float(np.max(np.abs((rel_all - a0) @ u))) or 1.0
    curve = p.curve
    curved = not isinstance(curve, m.Polygon)
    extra = 0.0
    if curved:
        r = _curve_radius(curve, nrm)
        kk = tess.segments(r)
        cp = g.curve_loop(curve, nrm, kk)
        if sign < 0:
            extra = tess.sagitta(r, kk) + 1e-12 * r
    else:
        cp = curve.points
    rel = cp - a0
    p2 = np.stack([rel @ u, rel @ d], axis=1)
    s = _section_scale(p2, e + extra)

    def profile(off):
        cs = fill(mf, [p2 / s], "NonZero")
        dd = off + (extra if sign < 0 else -0.0)
        if dd != 0.0:
            cs = cs.offset(dd / s, mf.JoinType.Miter, 2.0)
        return cs

    return _revolve(profile, a0, d, u, p.start_angle, p.end_angle, p.full_turn, rmax, sign, e, tess, s)


def _axis_frame(axis):
    d = g.unit(axis)
    x, y, _ = g.plane_frame(d)
    return x, y, d


def _profile_revolve(points_rh, a0, axis, sign, e, tess, curved_r=None):
    """Revolve the (r, h) polygon ``points_rh`` about ``axis`` through ``a0`` (full turn)."""
    mf = manifold3d_module()
    x, y, d = _axis_frame(axis)
    rmax = float(np.max(points_rh[:, 0])) or 1.0
    extra = 0.0
    if curved_r is not None and sign < 0:
        kk = tess.segments(curved_r)
        extra = tess.sagitta(curved_r, kk)
    rh = np.asarray(points_rh, dtype=np.float64)
    s = _section_scale(rh, e + extra)

    def profile(off):
        cs = fill(mf, [rh / s], "NonZero")
        dd = off + extra
        if dd != 0.0:
            cs = cs.offset(dd / s, mf.JoinType.Miter, 2.0)
        return cs

    return _revolve(profile, a0, d, x, 0.0, 0.0, True, rmax, sign, e, tess, s)


def primitive_manifold(p, sign: int, e: float, tess: Tessellation):
    mf = manifold3d_module()
    if isinstance(p, m.LexSolid):
        return _lexsolid(p, sign, e, tess)
    if isinstance(p, m.RevSolid):
        return _revsolid(p, sign, e, tess)
    if isinstance(p, m.Block):
        x, y, z = g.frame_xz(p.x_axis, p.z_axis)
        s = e if sign > 0 else -e
        size = p.size - 2 * s
        if np.any(size <= 0):
            return mf.Manifold()
        box = mf.Manifold.cube(tuple(size), center=False)
        return box.transform(_affine((x, y, z), p.corner + s * (x + y + z)))
    if isinstance(p, m.Wedge):
        x, y, z = g.frame_xz(p.x_axis, p.z_axis)
        sx, sy, sz = p.size
        sec = np.array([[0.0, 0.0], [sx, 0.0], [p.top_x, sz], [0.0, sz]])
        if p.top_x <= 0:
            sec = np.array([[0.0, 0.0], [sx, 0.0], [0.0, sz]])
        s = e if sign > 0 else -e
        k = _section_scale(sec, s)
        cs = fill(mf, [sec / k], "NonZero")
        if s:
            cs = cs.offset(-s / k, mf.JoinType.Miter, 2.0)
        if cs.is_empty() or sy - 2 * s <= 0:
            return mf.Manifold()
        solid = mf.Manifold.extrude(cs, (sy - 2 * s) / k)
        # local (a, b, c) with section in (a = x, b = z), extrusion c along y
        # section in (x, z), extruded along -y from y = sy - s: a right-handed map (scaled by k)
        return placed(solid, _affine((k * x, k * z, -k * y), p.corner + (sy - s) * y), k)
    if isinstance(p, m.Cylinder):
        rh = np.array([[0.0, 0.0], [p.radius, 0.0], [p.radius, p.height], [0.0, p.height]])
        return _profile_revolve(rh, p.center, p.axis, sign, e, tess)
    if isinstance(p, m.ConeFrustum):
        rh = np.array([[0.0, 0.0], [p.radius, 0.0], [p.top_radius, p.height], [0.0, p.height]])
        if p.top_radius <= 0:
            rh = np.array([[0.0, 0.0], [p.radius, 0.0], [0.0, p.height]])
        return _profile_revolve(rh, p.center, p.axis, sign, e, tess)
    if isinstance(p, m.Sphere):
        k = tess.segments(p.radius)
        t = np.linspace(-math.pi / 2, math.pi / 2, max(3, k // 2 + 1))
        rh = np.stack([p.radius * np.cos(t), p.radius * np.sin(t)], axis=1)
        rh[0, 0] = rh[-1, 0] = 0.0
        return _profile_revolve(rh, p.center, (0.0, 0.0, 1.0), sign, e, tess, curved_r=p.radius)
    if isinstance(p, m.Torus):
        k = tess.segments(p.minor)
        t = np.linspace(0, 2 * math.pi, k, endpoint=False)
        rh = np.stack([p.major + p.minor * np.cos(t), p.minor * np.sin(t)], axis=1)
        return _profile_revolve(rh, p.center, p.axis, sign, e, tess, curved_r=p.minor)
    if isinstance(p, m.Ellipsoid):
        x, y, z = g.frame_xz(p.x_axis, p.z_axis)
        L = np.asarray(p.lengths)
        k = tess.segments(float(L.max()))
        ball = mf.Manifold.sphere(1.0, k)
        mesh = ball.to_mesh64()
        vp = np.asarray(mesh.vert_properties)[:, :3]
        tri = np.asarray(mesh.tri_verts)
        a, b, c = vp[tri[:, 0]], vp[tri[:, 1]], vp[tri[:, 2]]
        nn = np.cross(b - a, c - a)
        inr = float(np.min(np.abs(np.sum(nn * a, axis=1)) / np.linalg.norm(nn, axis=1)))
        rho = float(L.min())
        if sign > 0:
            # vertices on the unit sphere: already inside; erode by scaling (convex, inradius rho)
            k_s = 1.0 - e / rho
        else:
            k_s = (1.0 / inr) * (1.0 + e / rho)
        if k_s <= 0:
            return mf.Manifold()
        M = _affine((x * L[0] * k_s, y * L[1] * k_s, z * L[2] * k_s), p.center)
        size = float(L.max()) * k_s  # the unit ball scaled: its tolerance too, outside normal sizes
        normal = _SECTION_SIZES[0] <= size <= _SECTION_SIZES[1]
        return placed(ball, M, 1.0 if normal else size)
    raise SceneError(f"not a solid: {type(p).__name__}")
