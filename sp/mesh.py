"""CSG trees to closed, manifold triangle meshes (manifold3d), and the tessellation policy.

Tessellation policy (see DESIGN.md, "Contact"): a mesh never creates interference the true solids
do not have. Material (a primitive reached through an even number of difference right-hand sides)
is tessellated *inside* its true shape: circles and conics by inscribed polygons, revolutions with
their profile pulled in by the chord's sagitta. Cavities (the right-hand side of a difference) are
tessellated *outside* their true shape: circumscribed polygons, profiles pushed out. The chord
tolerance (the largest distance between a true curve and its chords) is
``min(chord_rel * radius, chord_abs)``, with ``chord_rel = 1e-3`` by default: 0.1 % of each circle's
radius, which keeps volumes within about 0.1 % of the exact value.

``erosion`` shrinks every material primitive and grows every cavity by that distance: the collision
world uses meshes eroded by half the contact tolerance, so that parts that touch are a tolerance
apart and never collide, while a real overlap deeper than the tolerance still does.

Scale: manifold3d's 2-D sections (Clipper2) work on a fixed grid of 1e-8 and within about 2e10, so
a section much smaller than 1 (or larger than 2^20) is built in a frame scaled by a power of two
(:func:`_section_scale`) and its solid scaled back: a model meshes the same at any scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import geometry as g
from . import model as m
from .errors import SceneError

__all__ = ["Tessellation", "solid_manifold", "part_mesh", "part_manifold", "manifold_of", "manifold_errors",
           "mesh_volume", "mesh_approximation", "approximate_solid", "assembly_trimesh",
           "DEFAULT_TESSELLATION"]


@dataclass(frozen=True)
class Tessellation:
    """How finely curves are cut into chords."""

    chord_rel: float = 1e-3
    """Largest chord sagitta as a fraction of the curve's radius."""
    chord_abs: float = math.inf
    """Largest chord sagitta in model units (the collision world sets it from the tolerance)."""
    min_segments: int = 16
    """Fewest chords per full turn."""
    max_segments: int = 2048
    """Most chords per full turn."""

    def segments(self, radius: float, scale: float | None = None) -> int:
        """Chords per full turn for a circle of ``radius``; ``scale`` (default: the radius) is the
        size that the relative chord tolerance refers to."""
        if not radius > 0:
            return self.min_segments
        s = min(self.chord_rel * (radius if scale is None else scale), self.chord_abs)
        ratio = min(max(s / radius, 1e-12), 1.0)
        n = math.pi / math.acos(1.0 - ratio) if ratio < 1 else 3
        return int(min(self.max_segments, max(self.min_segments, math.ceil(n))))

    def sagitta(self, radius: float, n: int) -> float:
        """The gap between a circle of ``radius`` and its circumscribed ``n``-gon, at the corners."""
        return radius * (1.0 / math.cos(math.pi / n) - 1.0)


DEFAULT_TESSELLATION = Tessellation()


def _mf():
    import manifold3d
    return manifold3d


def _fill(mf, contours, rule: str):
    """A CrossSection of ``contours`` read by the fill ``rule`` (``"NonZero"`` or ``"Positive"``):
    manifold3d 3.x takes the rule as an argument (``FillRule``), 4.x has a constructor per rule
    (``CrossSection.non_zero``; the plain constructor is the positive rule)."""
    fill = getattr(mf, "FillRule", None)
    if fill is not None:
        return mf.CrossSection(contours, getattr(fill, rule))
    if rule == "NonZero":
        return mf.CrossSection.non_zero(contours)
    return mf.CrossSection(contours)


def _divisions(mf, n: int, degrees: float):
    """The quality argument of ``Manifold.revolve`` that divides a revolve of ``degrees`` into
    exactly ``n`` chords: 3.x takes the count itself, 4.x takes a count per full circle (a partial
    revolve gets its fraction, rounded up) unless given ``CircularQuality.for_divisions``."""
    q = getattr(mf, "CircularQuality", None)
    if q is not None and hasattr(q, "for_divisions"):
        return q.for_divisions(int(n), float(degrees))
    return int(n)


def manifold_errors(mf) -> tuple[type[BaseException], ...]:
    """What manifold3d raises on input it refuses: RuntimeError (3.x: Clipper2's range checks,
    Boolean failures), ManifoldError (4.x: an evaluated Manifold with an error status)."""
    extra = getattr(mf, "ManifoldError", None)
    return (RuntimeError,) if extra is None else (RuntimeError, extra)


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
    mf = _mf()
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
    cs = _fill(mf, [p2 / s], "NonZero")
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
    mf = _mf()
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
    return _placed(solid, M, s)


def _placed(solid, M, s: float):
    """``solid``, built in a frame scaled down by ``s``, transformed by ``M`` (which scales it back):
    with the tolerance it would have had if built at full size (manifold3d keeps a solid's
    tolerance through a transform, and a tolerance of the scaled frame would merge the small
    features of a tiny part, or split hairs on a huge one). That is manifold3d 3.x, whose
    tolerance is a length; 4.x has a precision relative to the solid's size, which a transform
    keeps, so that nothing needs setting."""
    out = solid.transform(M)
    if s != 1.0 and hasattr(out, "set_tolerance"):
        out = out.set_tolerance(solid.get_tolerance() * s)
    return out


def _offset_oblique(cs, v, x, y, e: float):
    """Offset every edge of a section, swept along the oblique vector ``v``, so that the side face it
    sweeps moves by ``e`` (inward for e > 0): the edge moves in the plane by ``e / |nu . m|``, nu its
    in-plane normal and m the side face's normal."""
    mf = _mf()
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
    return _fill(mf, contours, "Positive")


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
    mf = _mf()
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
        return _placed(solid, _affine((s * u, s * w, s * d), a0), s)
    if end < start:
        start = end
    deg = math.degrees(span)
    solid = mf.Manifold.revolve(cs, _divisions(mf, segs, deg), deg)
    # rotate so that angle 0 of the revolve is the start angle
    ca, sa = math.cos(start), math.sin(start)
    u0 = ca * u + sa * w
    w0 = np.cross(d, u0)
    solid = _placed(solid, _affine((s * u0, s * w0, s * d), a0), s)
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
        prism = _placed(prism, _affine((s * ue, s * d, s * nrm), a0 - e * nrm), s)
        solid = solid + prism
    return solid


def _profile_h_range(cs) -> tuple[float, float]:
    b = cs.bounds()
    return float(b[1]), float(b[3])


def _revsolid(p: m.RevSolid, sign: int, e: float, tess: Tessellation):
    mf = _mf()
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
        cs = _fill(mf, [p2 / s], "NonZero")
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
    mf = _mf()
    x, y, d = _axis_frame(axis)
    rmax = float(np.max(points_rh[:, 0])) or 1.0
    extra = 0.0
    if curved_r is not None and sign < 0:
        kk = tess.segments(curved_r)
        extra = tess.sagitta(curved_r, kk)
    rh = np.asarray(points_rh, dtype=np.float64)
    s = _section_scale(rh, e + extra)

    def profile(off):
        cs = _fill(mf, [rh / s], "NonZero")
        dd = off + extra
        if dd != 0.0:
            cs = cs.offset(dd / s, mf.JoinType.Miter, 2.0)
        return cs

    return _revolve(profile, a0, d, x, 0.0, 0.0, True, rmax, sign, e, tess, s)


def _primitive(p, sign: int, e: float, tess: Tessellation):
    mf = _mf()
    if isinstance(p, m.LexSolid):
        return _lexsolid(p, sign, e, tess)
    if isinstance(p, m.RevSolid):
        return _revsolid(p, sign, e, tess)
    if isinstance(p, m.Block):
        x, y, z = g._frame_xz(p.x_axis, p.z_axis)
        s = e if sign > 0 else -e
        size = p.size - 2 * s
        if np.any(size <= 0):
            return mf.Manifold()
        box = mf.Manifold.cube(tuple(size), center=False)
        return box.transform(_affine((x, y, z), p.corner + s * (x + y + z)))
    if isinstance(p, m.Wedge):
        x, y, z = g._frame_xz(p.x_axis, p.z_axis)
        sx, sy, sz = p.size
        sec = np.array([[0.0, 0.0], [sx, 0.0], [p.top_x, sz], [0.0, sz]])
        if p.top_x <= 0:
            sec = np.array([[0.0, 0.0], [sx, 0.0], [0.0, sz]])
        s = e if sign > 0 else -e
        k = _section_scale(sec, s)
        cs = _fill(mf, [sec / k], "NonZero")
        if s:
            cs = cs.offset(-s / k, mf.JoinType.Miter, 2.0)
        if cs.is_empty() or sy - 2 * s <= 0:
            return mf.Manifold()
        solid = mf.Manifold.extrude(cs, (sy - 2 * s) / k)
        # local (a, b, c) with section in (a = x, b = z), extrusion c along y
        # section in (x, z), extruded along -y from y = sy - s: a right-handed map (scaled by k)
        return _placed(solid, _affine((k * x, k * z, -k * y), p.corner + (sy - s) * y), k)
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
        x, y, z = g._frame_xz(p.x_axis, p.z_axis)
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
        return _placed(ball, M, 1.0 if normal else size)
    raise SceneError(f"not a solid: {type(p).__name__}")


# ----------------------------------------------------------------------------------------- trees


#: The largest CSG tree sp meshes: Boolean operations nested at most this deep in one part ...
MAX_CSG_DEPTH = 10_000
#: ... and at most this many primitives in one part (each distinct primitive once per polarity, as
#: :func:`sp.model.primitives` counts them). Beyond either, reading (``.sp``, IGES) and meshing give a
#: SceneError. Within them, time depends on the geometry: manifold3d unites 10,000 disjoint boxes in
#: about 2 s on a 2-core machine, but cuts 10,000 pockets into one plate in minutes.
MAX_CSG_PRIMITIVES = 10_000


def tree_depth(node) -> int:
    """How deep Boolean operations nest in a tree (0 for a primitive); iterative, and linear in the
    number of distinct nodes (a shared subtree is measured once)."""
    depth: dict[int, int] = {}
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        n, done = stack.pop()
        if id(n) in depth:
            continue
        if not isinstance(n, m.Boolean):
            depth[id(n)] = 0
        elif done:
            depth[id(n)] = 1 + max(depth[id(n.a)], depth[id(n.b)])
        else:
            stack.append((n, True))
            stack.append((n.b, False))
            stack.append((n.a, False))
    return depth[id(node)]


def check_tree(node, what: str = "the solid") -> None:
    """A SceneError where a tree is beyond :data:`MAX_CSG_DEPTH` or :data:`MAX_CSG_PRIMITIVES`."""
    if isinstance(node, m.Boolean):
        d = tree_depth(node)
        if d > MAX_CSG_DEPTH:
            raise SceneError(f"{what} nests Boolean operations {d} deep; sp meshes trees up to "
                             f"{MAX_CSG_DEPTH} deep")
        k = len(m.primitives(node))
        if k > MAX_CSG_PRIMITIVES:
            raise SceneError(f"{what} has {k} primitives; sp meshes up to {MAX_CSG_PRIMITIVES} per part")


def _operands(n) -> tuple[str, object, list]:
    """An n-ary view of a Boolean node: ``("add", None, [ops])`` for a union chain,
    ``("intersect", None, [ops])`` for an intersection chain, ``("subtract", first, [cavities])``
    for a left-deep chain of differences ``((a - b1) - b2) - ...``. Union and intersection are
    idempotent, so an operand that occurs more than once in a chain (the same node) is taken once:
    manifold3d's batch of n copies of one solid costs about n^2, and a chain over shared subtrees
    (``s1 = s0 + s0``, ``s2 = s1 + s1``, ...) would otherwise expand exponentially."""
    if isinstance(n, m.Difference):
        cavities = []
        x = n
        while isinstance(x, m.Difference):
            cavities.append(x.b)
            x = x.a
        cavities.reverse()
        return "subtract", x, cavities
    kind = m.Union if isinstance(n, m.Union) else m.Intersection
    ops, stack, seen = [], [n], set()
    while stack:
        x = stack.pop()
        if id(x) in seen:
            continue
        seen.add(id(x))
        if isinstance(x, kind):
            stack.append(x.b)
            stack.append(x.a)
        else:
            ops.append(x)
    return ("add" if kind is m.Union else "intersect"), None, ops


def solid_manifold(node, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """The manifold3d solid of a CSG tree (iterative: deep trees are fine).

    Chains of the same operator are evaluated at once (``batch_boolean``): a plate minus a
    thousand holes is one union of the holes and one subtraction, not a thousand subtractions.
    ``erosion`` shrinks material and grows cavities by that distance (>= 0).
    """
    mf = _mf()
    if erosion < 0:
        raise ValueError("erosion must be >= 0")
    check_tree(node)
    out: dict[tuple, object] = {}
    stack: list[tuple[object, int, bool]] = [(node, 1, False)]
    while stack:
        n, sign, done = stack.pop()
        key = (id(n), sign)
        if key in out:
            continue
        if isinstance(n, m.Boolean):
            kind, first, ops = _operands(n)
            if not done:
                stack.append((n, sign, True))
                if kind == "subtract":
                    stack.extend((c, -sign, False) for c in reversed(ops))
                    stack.append((first, sign, False))
                else:
                    stack.extend((c, sign, False) for c in reversed(ops))
                continue
            if kind == "subtract":
                holes = [out[(id(c), -sign)] for c in ops]
                cut = holes[0] if len(holes) == 1 else mf.Manifold.batch_boolean(holes, mf.OpType.Add)
                out[key] = out[(id(first), sign)] - cut
            else:
                parts = [out[(id(c), sign)] for c in ops]
                op = mf.OpType.Add if kind == "add" else mf.OpType.Intersect
                out[key] = parts[0] if len(parts) == 1 else mf.Manifold.batch_boolean(parts, op)
        else:
            try:
                out[key] = _primitive(n, sign, erosion, tess)
            except ValueError as ex:
                raise SceneError(f"cannot mesh {type(n).__name__}: {ex}", entity=getattr(n, "name", None)) \
                    from None
            except manifold_errors(mf) as ex:
                # manifold3d's own checks (Clipper2's "Values exceed permitted range"): no entity, so
                # that part_manifold names the part
                name = getattr(n, "name", None)
                raise SceneError(f"cannot mesh {type(n).__name__}{f' {name!r}' if name else ''}: {ex}") \
                    from None
    result = out[(id(node), 1)]
    if result.status() != mf.Error.NoError:
        raise SceneError(f"CSG failed: {result.status()}")
    return result


_CACHE: dict[tuple, tuple[object, object]] = {}
_CACHE_MAX = 4096


def part_manifold(part: m.Part, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """The manifold3d solid of a part (cached per part, erosion and tessellation)."""
    mf = _mf()
    key = (id(part), float(erosion), tess)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is part:
        return hit[1]
    if part.solid is not None:
        try:
            man = solid_manifold(part.solid, erosion=erosion, tess=tess)
        except manifold_errors(mf) as ex:  # manifold3d's own checks, in a Boolean operation
            raise SceneError(f"cannot mesh the part: {ex}", entity=part.name) from None
        except SceneError as ex:
            if ex.entity is not None or ex.path is not None:
                raise
            raise SceneError(ex.message, entity=part.name) from None
    else:
        man = _mesh_manifold(part, erosion)
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.clear()
    _CACHE[key] = (part, man)
    return man


def manifold_of(vertices, faces):
    """``(manifold, None)`` of a triangle mesh, or ``(None, why)`` where manifold3d refuses it (not
    closed, not manifold: 3.x returns an error status, 4.x raises). The arrays are copied
    (manifold3d's constructor refuses read-only ones, such as a MeshData's)."""
    mf = _mf()
    mesh = mf.Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"),
                     tri_verts=np.array(faces, dtype=np.uint64, order="C"))
    try:
        man = mf.Manifold(mesh)
        status = man.status()
    except manifold_errors(mf) as ex:
        return None, str(ex)
    if status != mf.Error.NoError:
        return None, getattr(status, "name", str(status))
    return man, None


def _mesh_manifold(part: m.Part, erosion: float):
    if not part.mesh.closed:
        # a surface (open, or with overlapping shells): the solid is its stated approximation
        man, _how = mesh_approximation(part.mesh)
        if erosion > 0 and not man.is_empty():
            out = man.to_mesh64()
            av = np.asarray(out.vert_properties, dtype=np.float64)[:, :3]
            af = np.asarray(out.tri_verts, dtype=np.int64)
            eroded, _why = manifold_of(_shrink_along_normals(av, af, erosion), af)
            man = eroded if eroded is not None else man
        return man
    v = np.asarray(part.mesh.vertices, dtype=np.float64)
    if erosion > 0:
        v = _shrink_along_normals(v, part.mesh.faces, erosion)
    man, why = manifold_of(v, part.mesh.faces)
    if man is None:
        raise SceneError(f"mesh of part '{part.name}' is not a closed manifold ({why})",
                         path=part.mesh.source)
    return man


_APPROX: dict[int, tuple] = {}
_SHELLS = "the union of its"


def mesh_approximation(mesh: m.MeshData):
    """``(manifold, how)``: the solid that stands for a mesh part's volume, and what it is.

    A closed mesh is its own solid (``how`` = "the closed mesh"). A surface that the readers
    accepted (``mesh.closed`` False) is approximated by the first of: the union of its shells,
    where it is closed but its shells overlap; a copy with each hole capped by a fan of triangles,
    where its open edges form simple loops; its convex hull. A flat surface has an empty solid
    (volume 0). Cached per mesh."""
    hit = _APPROX.get(id(mesh))
    if hit is not None and hit[0] is mesh:
        return hit[1], hit[2]
    if mesh.closed:
        man, why = manifold_of(mesh.vertices, mesh.faces)
        if man is None:
            raise SceneError(f"the mesh is not a closed manifold ({why})", path=mesh.source)
        how = "the closed mesh"
    else:
        man, how = approximate_solid(mesh.vertices, mesh.faces)
    if len(_APPROX) >= _CACHE_MAX:
        _APPROX.clear()
    _APPROX[id(mesh)] = (mesh, man, how)
    return man, how


def approximate_solid(vertices, faces, man=None):
    """``(manifold, how)`` for a triangle surface that is not a single closed shell (see
    :func:`mesh_approximation`). ``man``: the surface's manifold where the caller has built it."""
    mf = _mf()
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    size = float(np.max(np.ptp(v, axis=0))) if len(v) else 0.0
    floor = 1e-9 * size ** 3
    if man is None:
        man, _why = manifold_of(v, f)
    if man is not None:
        comps = man.decompose()
        vols = [float(c.volume()) for c in comps]
        if len(comps) > 1 and min(vols) > 0:
            union = mf.Manifold.batch_boolean(comps, mf.OpType.Add)
            if float(union.volume()) < sum(vols) - 1e-6 * sum(vols):
                return union, f"{_SHELLS} {len(comps)} overlapping shells"
        if float(man.volume()) > floor:
            return man, "the closed mesh"
    capped = _cap_holes(v, f)
    if capped is not None:
        cman, _why = manifold_of(*capped[:2])
        if cman is not None and float(cman.volume()) > floor:
            n = capped[2]
            return cman, f"a copy with its {n} hole{'s' if n != 1 else ''} capped"
    hull = mf.Manifold.hull_points(np.ascontiguousarray(v)) if len(v) >= 4 else mf.Manifold()
    if float(hull.volume()) > floor:
        return hull, "its convex hull"
    return mf.Manifold(), "nothing (a flat surface: volume 0)"


def _cap_holes(v: np.ndarray, f: np.ndarray):
    """``(vertices, faces, holes)``: the surface with each loop of open edges closed by a fan about
    the loop's centroid, wound against the loop's faces; None where the open edges are not simple
    loops (an edge of more than two faces, a vertex on two loops) or there are none."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, inv, cnt = np.unique(np.sort(e, axis=1), axis=0, return_inverse=True, return_counts=True)
    if len(cnt) == 0 or np.any(cnt > 2):
        return None
    open_ = e[cnt[inv.reshape(-1)] == 1]
    if len(open_) == 0:
        return None
    nxt: dict[int, int] = {}
    for a, b in open_.tolist():
        if b in nxt:
            return None
        nxt[b] = a  # the cap runs along each open edge the other way
    seen: set[int] = set()
    verts, tris = [v], [f]
    n = len(v)
    holes = 0
    for s in nxt:
        if s in seen:
            continue
        loop = [s]
        seen.add(s)
        x = nxt[s]
        while x != s:
            if x in seen or x not in nxt:
                return None
            loop.append(x)
            seen.add(x)
            x = nxt[x]
        if len(loop) < 3:
            return None
        verts.append(v[loop].mean(axis=0)[None])
        tris.append(np.array([[n, loop[i], loop[(i + 1) % len(loop)]] for i in range(len(loop))],
                             dtype=np.int64))
        n += 1
        holes += 1
    return np.vstack(verts), np.vstack(tris), holes


def _shrink_along_normals(v, faces, d):
    """Vertices moved inward by ``d`` along their (area-weighted) normals.

    Sane on surfaces too: a vertex whose faces' normals cancel (a fold, a sheet seen from both
    sides, faces of zero area) has no inward direction and stays where it is, as does every vertex
    of a surface with non-finite normals; a boundary vertex of an open surface moves along the
    normal of the faces it has."""
    v = np.asarray(v, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if not d > 0 or len(faces) == 0:
        return v
    with np.errstate(over="ignore", invalid="ignore"):
        tri = v[faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        fa = np.linalg.norm(fn, axis=1)
        vn = np.zeros_like(v)
        va = np.zeros(len(v))
        for k in range(3):
            np.add.at(vn, faces[:, k], fn)
            np.add.at(va, faces[:, k], fa)
        ln = np.linalg.norm(vn, axis=1)
        ok = np.isfinite(ln) & (ln > 1e-6 * va) & (ln > 0)
    step = np.zeros_like(v)
    step[ok] = vn[ok] / ln[ok, None]
    return v - d * step


def part_mesh(part: m.Part, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """A part as a ``trimesh.Trimesh`` (vertices in double precision): closed for a CSG tree or a
    closed mesh. A mesh that is a surface (``MeshData.closed`` False) is its own triangles: eroded
    along the vertex normals where it is closed and oriented (shells that overlap), and not eroded
    where it is open, non-orientable or flat. An open surface has no inside to shrink towards: a
    sheet, or a box without its lid, has parts on both sides of its faces, and moving its faces
    along their normals would close the gap on one side. So a contact with an open surface keeps
    only the other part's erosion (half the tolerance) as its margin."""
    import trimesh
    if part.mesh is not None and not part.mesh.closed:
        f = np.asarray(part.mesh.faces, dtype=np.int64)
        _man, how = mesh_approximation(part.mesh)
        d = erosion if how.startswith(_SHELLS) else 0.0
        v = _shrink_along_normals(part.mesh.vertices, f, d)
        return trimesh.Trimesh(v, f, process=False)
    man = part_manifold(part, erosion=erosion, tess=tess)
    mesh = man.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(v, f, process=False)


def mesh_volume(part: m.Part, tess: Tessellation = DEFAULT_TESSELLATION) -> float:
    """The volume of a part's (nominal) mesh; for a mesh that is a surface, the volume of its
    approximation (:func:`mesh_approximation` says which)."""
    return float(part_manifold(part, tess=tess).volume())


def assembly_trimesh(assembly: m.Assembly, tess: Tessellation = DEFAULT_TESSELLATION):
    """A ``trimesh.Scene`` with one named geometry per part (for STL/OBJ/GLB export)."""
    import trimesh
    scene = trimesh.Scene()
    for p in assembly.parts:
        scene.add_geometry(part_mesh(p, tess=tess), node_name=p.name, geom_name=p.name)
    return scene
