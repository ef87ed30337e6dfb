"""The exact oracle's overlap measures (:mod:`sp.oracle`, whose docstring states the rule): the
thickness of an intersection, the ball test of the plan's contact rule, and the depth an assembled
pair keeps. Written apart from :mod:`sp.world`: manifold3d only (passed in as ``mf``, but to
measure the ball polyhedron once at import)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BALL", "BALL_REACH", "BALL_SEGMENTS", "Slack", "ball", "ball_depth", "box", "holds_ball", "measure",
           "thickness"]


def thickness(mf, inter) -> float:
    """The overlap measure of an intersection: the largest ``2 V / S`` of its connected pieces."""
    if inter.is_empty():
        return 0.0
    v = inter.volume()
    if not v > 0:
        return 0.0
    pieces = inter.decompose() if inter.num_vert() > 0 else []
    best = 0.0
    for piece in pieces or [inter]:
        pv, ps = piece.volume(), piece.surface_area()
        if pv > 0 and ps > 0:
            best = max(best, 2.0 * pv / ps)
    return best


def measure(mf, inter, allowed: float) -> float:
    """The overlap of an intersection, judged against ``allowed``: its thickness (``2 V / S``),
    and where that lies between a quarter of ``allowed`` and ``allowed``, the plan's rule itself
    (:func:`holds_ball`: a ball of diameter ``allowed`` inside; this catches a crescent); where
    it holds the ball the measure returned is ``allowed`` and a little more (``BALL``)."""
    d = thickness(mf, inter)
    if allowed / 4 < d <= allowed:
        # the polyhedron (faces BALL_REACH in from its vertices) encloses the ball: a violation found is real
        if holds_ball(mf, inter, allowed):
            return allowed * BALL
    return d


class Slack:
    """The room a pair that overlaps as assembled has left: whether, at a pose, a ball of the
    allowed diameter can fit in their intersection, and how far the part may move before one can.

    The intersection ``g A ∩ B`` holds a ball ``x + B_D`` (diameter ``D``) only where ``x`` lies
    in both ``g A ⊖ B_D`` and ``B ⊖ B_D`` (an erosion distributes over an intersection, and a
    ball's commutes with the rigid motion ``g``: ``g A ⊖ B_D = g (A ⊖ B_D)``). The polyhedron
    ``Q_D`` inscribed in the ball (the hull of manifold3d's sphere, vertices on it) erodes less:
    ``A ⊖ B_D`` lies in ``A ⊖ Q_D`` whichever way ``Q_D`` is turned, so where ``g (A ⊖ Q_D)`` and
    ``B ⊖ Q_D`` do not meet, no ball of ``D`` fits. Each part is eroded once per diameter
    (manifold3d's Minkowski difference, a few seconds to a minute; built when first asked, shared
    by the pairs of one check through ``cache``; only once the pair's ball tests have cost a
    share of that, :attr:`WARMUP`), and a pose costs one intersection of the two eroded solids per
    diameter asked.

    At the allowed diameter this answers the ball test where no ball fits, without it; where the
    eroded solids meet, :func:`holds_ball` decides (its polyhedron encloses the ball, and so both
    ``Q`` and the turned ``Q``: a centre of it is one where they meet), on the intersection clipped
    to where they meet grown by its circumradius. Below it, at ``D = allowed - slack / 2`` and
    ``allowed - slack / 4`` (``slack`` the allowed less the overlap kept as assembled), a pose
    where no ball of ``D`` fits is *clear* by ``allowed - D``: a motion ``h`` that moves no point
    of the part more than ``e`` shrinks the largest ball inside by at most ``e`` in diameter (a ball
    ``x + B_r`` inside ``h g A ∩ B`` is the image of one at ``h^-1 x`` inside ``g A``; the two
    centres are at most ``e`` apart, so the ball of radius ``r - e / 2`` about their midpoint lies
    in both balls, hence in ``g A ∩ B``). Where manifold3d reports an error in an erosion, the pair
    is judged by :func:`measure` alone; an intersection it reports an error in counts as met."""

    def __init__(self, mf, a_solid, b_solid, allowed: float, kept: float, cache: dict | None = None):
        self.mf, self.a, self.b, self.allowed = mf, a_solid, b_solid, float(allowed)
        slack = max(0.0, self.allowed - float(kept))
        # the deepest clearance first; the allowed diameter itself is asked after the first
        self.levels = [self.allowed - f * slack for f in (0.5, 0.25) if f * slack > 0]
        self._cache = {} if cache is None else cache
        self.broken = False
        self.spent = 0  # triangles of the intersections ball-tested before the erosions are built
        self.price = self.WARMUP * (a_solid.num_tri() + b_solid.num_tri())

    WARMUP = 25
    """The pair's parts are eroded once the intersections it has ball-tested hold this many times
    as many triangles as the two parts: about a third of what the erosions cost (measured here,
    about 2.8 ms per part triangle and diameter, against about 0.11 ms per intersection triangle
    for a ball test), so a pair that needs a handful of tests (the ATA general set's) never pays
    for erosions, and one that needs thousands (a thread) pays at most a third more. Counted in
    triangles, not seconds, so that a check samples the same poses on every run."""

    def _eroded(self, solid, D: float):
        key = (id(solid), D)
        if key not in self._cache:
            q = self.mf.Manifold.sphere(D / 2, BALL_SEGMENTS).hull()
            self._cache[key] = (solid, solid.minkowski_difference(q))  # the solid kept: its id stays its own
        return self._cache[key][1]

    def centres(self, M, D: float):
        """Where the centre of the inscribed polyhedron of ``D`` may lie with it inside both parts
        at the pose ``M``: the intersection of the eroded solids (empty: no ball of ``D`` fits), or
        None where manifold3d reports an error (an erosion's error marks the pair ``broken``)."""
        ok = self.mf.Error.NoError
        ea, eb = self._eroded(self.a, D), self._eroded(self.b, D)
        if ea.status() != ok or eb.status() != ok:
            self.broken = True
            return None
        c = ea.transform(M) ^ eb
        return c if c.status() == ok else None

    def meet(self, M, D: float) -> bool:
        """Whether the inscribed polyhedron of ``D`` may fit in both parts about one centre at the
        pose ``M`` (False: no ball of ``D`` fits; an error counts as met)."""
        c = self.centres(M, D)
        return c is None or not c.is_empty()

    def judge(self, inter, M) -> tuple[float, float]:
        """The overlap of ``inter`` (the pair's intersection at the pose ``M``) against the allowed,
        and how far the part may move from there before a ball of the allowed diameter can fit:
        ``(overlap, clear)``, as :func:`measure` would judge it (a thickness above the allowed is
        a violation; a region that holds the ball reads as the allowed times ``BALL``)."""
        mf, allowed = self.mf, self.allowed
        if self.broken:
            return measure(mf, inter, allowed), 0.0
        d = thickness(mf, inter)
        if d > allowed:
            return d, 0.0
        if self.spent < self.price:
            # judged as measure() does until the pair's ball tests have cost enough to pay for the
            # erosions
            if allowed / 4 < d:
                self.spent += inter.num_tri()
                if holds_ball(mf, inter, allowed):
                    return allowed * BALL, 0.0
            return d, 0.0
        # no ball of the smallest diameter fits: none of the allowed either (the inscribed
        # polyhedra grow with the diameter), and the clearance is the largest; one intersection
        if self.levels and not self.meet(M, self.levels[0]):
            return d, allowed - self.levels[0]
        c = self.centres(M, allowed)
        if c is None:
            return measure(mf, inter, allowed), 0.0
        if not c.is_empty():
            bb = np.asarray(c.bounding_box(), dtype=np.float64)
            pad = allowed / 2 * BALL_REACH + 0.1 * allowed
            if holds_ball(mf, inter ^ box(bb[:3] - pad, bb[3:] + pad, mf), allowed):
                return allowed * BALL, 0.0
            return d, 0.0
        for D in self.levels[1:]:
            if not self.meet(M, D):
                return d, allowed - D
        return d, 0.0


def holds_ball(mf, inter, diameter: float) -> bool:
    """Whether ``inter`` holds a translate of :func:`ball` (``diameter``): their Minkowski
    difference is not empty, found in two cheaper stages (the module's docstring, *Sampling*)."""
    J, tiny = inter, 0.5 * 4.0 / 3.0 * math.pi * ((1.0 - BALL_SHRINK) * diameter / 2) ** 3
    for v in ball_points(mf):
        J = J ^ inter.translate(tuple(float(c) for c in -BALL_SHRINK * diameter * v))
        if J.is_empty() or not J.volume() >= tiny:
            return False
    bb = np.asarray(J.bounding_box(), dtype=np.float64)
    pad = diameter / 2 * BALL_REACH + 0.1 * diameter
    clipped = inter ^ box(bb[:3] - pad, bb[3:] + pad, mf)
    return not clipped.minkowski_difference(ball(mf, diameter)).is_empty()


BALL_SHRINK, _POINTS = 0.97, []  # stage 1 of holds_ball: its ball's vertices scaled by this


def ball_points(mf) -> np.ndarray:
    """The vertices of :func:`ball` for a diameter of 1, in farthest-point order."""
    if not _POINTS:
        v = np.asarray(ball(mf, 1.0).to_mesh64().vert_properties, dtype=np.float64)[:, :3]
        order = [0]
        while len(order) < len(v):
            order.append(int(np.argmax(np.linalg.norm(v[:, None] - v[order][None], axis=2).min(axis=1))))
        _POINTS.append(v[order])
    return _POINTS[0]


def ball(mf, diameter: float):
    """The polyhedron of :func:`measure`'s ball test: it encloses the ball of ``diameter``."""
    return mf.Manifold.sphere(diameter / 2 * BALL_REACH, BALL_SEGMENTS)


def ball_depth(mf, inter, thickness: float, rel: float = 0.01) -> float:
    """The smallest diameter whose :func:`ball` the intersection does not hold (to ``rel``), by
    bisection from its thickness: the overlap an assembled pair keeps, on the scale of the rule
    the poses are judged by."""
    lo, hi = 0.0, 3.0 * thickness
    while holds_ball(mf, inter, hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e3 * thickness:
            return hi
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds_ball(mf, inter, mid) else (lo, mid)
    return hi


BALL = 1.0 + 1e-9  # an overlap reported as allowed * BALL holds a ball of the allowed diameter

BALL_SEGMENTS = 12
"""Segments of manifold3d's sphere that the ball test's polyhedron is made of."""


def _reach() -> float:
    """The circumradius of manifold3d's sphere of :data:`BALL_SEGMENTS` over its inradius (the
    nearest of its faces' planes to the centre; its vertices lie on the sphere)."""
    import manifold3d
    m = manifold3d.Manifold.sphere(1.0, BALL_SEGMENTS).to_mesh64()
    v = np.asarray(m.vert_properties, dtype=np.float64)[:, :3]
    tri = v[np.asarray(m.tri_verts, dtype=np.int64)]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    return float(np.max(np.linalg.norm(v, axis=1)) / np.min(np.abs(np.einsum("ij,ij->i", n, tri[:, 0]))))


BALL_REACH = _reach()
"""The ball test's polyhedron of a diameter ``D`` is manifold3d's sphere of radius ``BALL_REACH *
D / 2``: its faces lie at least ``D / 2`` from its centre, so it encloses the true ball, and its
vertices at ``BALL_REACH`` (1.085 for 12 segments) times that (an overlap up to 8.5 % deeper than
allowed may pass)."""


def box(lo, hi, mf):
    size = np.maximum(hi - lo, 1e-300)
    return mf.Manifold.cube(tuple(float(x) for x in size)).translate(tuple(float(x) for x in lo))
