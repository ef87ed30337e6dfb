"""Screw removals: turn about an axis while translating along it, then go straight out.

A threaded part (a bolt in a nut, a nut on a stud, a plug in a tapped hole) leaves by a **screw
motion**: a turn ``theta`` about an axis line (direction ``a`` through a point ``c``) with a
translation ``h * theta`` along it, ``h`` the lead per radian (``pitch = 2 pi |h|``; ``h > 0`` is a
right-hand thread). No straight move frees it and sampling in SE(3) almost never finds the thin
helical passage, but once the axis and the pitch are right the way out is one degree of freedom.
They must be right to about the thread's clearance over the turns engaged: a helix about a
slightly wrong axis, or of a slightly wrong pitch, jams within a fraction of a turn.

**The screws tried** (in this order):

1. *Fitted to the contact.* The contact zone is the moving part's vertices within a few facets of
   a present part's surface and those parts' vertices near it. (a) The *axis*: the surfaces by
   which a part is held slide into themselves under the motion that frees it, so each vertex (with
   its area-weighted normal ``n``) asks that the velocity ``v(p) = w x p + v0`` be tangent there,
   ``(p x n) . w + n . v0 = 0``: one linear equation in ``(w, v0)``. The eigenvector of the
   smallest eigenvalue of the 6 x 6 normal matrix (coordinates centred on the contact, scaled to
   its size; reweighted a few times to let faces that do not fit, a head on a face, drop out)
   gives the axis ``a = w / |w|`` through ``c = w x v0 / |w|^2`` (Pottmann and Randrup's kinematic
   surface fit). On a tessellated thread the facets' normals are biased, so this axis is only good
   to about a degree and its lead ``w . v0 / |w|^2`` is often far off (a half or a tenth of the
   pitch). (b) The *lead and a precise axis*: the vertices of a tessellated thread lie on helices
   of its lead (each vertex of the generating section traces one), so in helical coordinates
   (radius, phase ``z / lead - phi``) they fall into tight clusters at the true axis and lead
   (:func:`helix_score`: the mean distance to the nearest neighbour there). The lead is scanned
   over a geometric grid in both hands on the fitted axis, and the best few minima are refined
   over axis tilt, offset and lead together (Nelder-Mead); on the modelled threads of
   :mod:`sp.threads` this gives the pitch to 1e-6 and the axis to 1e-5.
2. *The other hand*: the best axis with ``-lead``, so that both hands are always searched.
3. *Scanned* (a fallback, at most ``scan_seconds``): for the fitted axis, the moving part's own
   axis (the same normal fit over all its vertices) and the query's first principal directions
   through the part's centre, the lead is scanned in both hands by how far each helix gets before
   it jams, and the best one refined by golden-section search.

**Following a screw.** From the assembled pose the part is turned in steps of at most
``step_deg`` (both senses in turn), each step one path segment checked by the world's motion
check at a quarter of the world's resolution (what ``sp check`` uses), until a straight move along
the axis (the way the screw advances) takes the part outside the boundary; that move is the last
segment. Path poses ``[t, q]`` follow the helix as the plan format interpolates them: the rotation
is about the world origin, so the translation of a pose on a helix about an axis at distance
``r`` from the origin is on a circle of radius ``r``; the steps are short enough that the chord
between poses stays within a quarter of the tolerance of that circle.

The planner is deterministic. It answers BLOCKED (with the parts in the way) when no screw frees
the part, TIMEOUT when its time ran out first. Its cost (30) puts it after ``hinge`` and before
OMPL (100).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sp import clock
from sp import geometry as g
from sp.errors import PlanningError
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import begin, exit_direction, fine_resolution, straight_exit

__all__ = ["ScrewPlanner", "Screw", "fit_screw", "screw_pose", "contact_points", "helix_score",
           "refine_screw"]


@dataclass(frozen=True)
class Screw:
    """A screw motion: a turn about the line through ``point`` along ``axis`` (unit), with a
    translation of ``lead`` per radian along it (positive: right hand)."""

    axis: np.ndarray
    point: np.ndarray
    lead: float
    source: str = ""
    quality: float = math.inf
    """The fit's smallest eigenvalue over the next (small: one motion fits much better than any
    other); inf where not fitted."""

    @property
    def pitch(self) -> float:
        return 2 * math.pi * abs(self.lead)

    @property
    def hand(self) -> str:
        return "right" if self.lead > 0 else "left" if self.lead < 0 else "none"

    def with_lead(self, lead: float, source: str | None = None) -> "Screw":
        return Screw(self.axis, self.point, float(lead), self.source if source is None else source,
                     self.quality)


def screw_pose(s: Screw, theta: float) -> np.ndarray:
    """The pose after turning by ``theta`` radians along screw ``s`` (from the assembled pose)."""
    q = g.quat_from_axis_angle(s.axis, theta)
    R = g.quat_matrix(q)
    c = np.asarray(s.point, dtype=np.float64)
    t = c - R @ c + (s.lead * theta) * np.asarray(s.axis, dtype=np.float64)
    return np.concatenate([t, q])


# ------------------------------------------------------------------------------------ geometry


def _mesh(world, name: str):
    """The part's nominal mesh (vertices, faces) from the world's assembly (public API only)."""
    from sp.mesh import part_mesh
    part = world.assembly.parts[world.names.index(name)]
    if part.mesh is not None:
        return np.asarray(part.mesh.vertices, dtype=np.float64), np.asarray(part.mesh.faces, dtype=np.int64)
    tm = part_mesh(part)
    return np.asarray(tm.vertices, dtype=np.float64), np.asarray(tm.faces, dtype=np.int64)


def _vertex_normals(v, f, crease_deg: float = 75.0):
    """Area-weighted vertex normals and a third of the adjacent area per vertex. On a tessellated
    helical surface the face normals of its sheared facets are biased (a fit to them gives too
    small a pitch); the vertex normals, averaged over the facets around each vertex, are not."""
    tri = v[f]
    cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    vn = np.zeros_like(v)
    va = np.zeros(len(v))
    for k in range(3):
        np.add.at(vn, f[:, k], cr)
        np.add.at(va, f[:, k], area / 3.0)
    ln = np.linalg.norm(vn, axis=1)
    ok = ln > 0
    vn[ok] = vn[ok] / ln[ok, None]
    # vertices on a crease (an edge between two surfaces: a thread's end, a chamfer, a face) have
    # no surface normal: weight zero
    fn = np.zeros_like(cr)
    nz = area > 0
    fn[nz] = cr[nz] / (2 * area[nz, None])
    worst = np.ones(len(v))
    for k in range(3):
        np.minimum.at(worst, f[:, k], np.where(nz, np.sum(fn * vn[f[:, k]], axis=1), 1.0))
    va[~ok | (worst < math.cos(math.radians(crease_deg)))] = 0.0
    return vn, va, tri


def _samples(tri):
    """Points on the faces: vertices, edge midpoints and centroids."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    return np.concatenate([a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), (a + b + c) / 3])


def _edge(tri) -> float:
    return float(np.median(np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)))


def contact_points(world, name: str, reach: float | None = None):
    """The contact zone of part ``name`` as two triples ``(points, normals, weights)``: its own
    vertices within ``reach`` of a present part's surface, and those parts' vertices within
    ``reach`` of it, with their vertex normals and areas (``reach``: by default a few facets of the
    coarser surface, at least 2 % of the part's size)."""
    from scipy.spatial import cKDTree
    v, f = _mesh(world, name)
    pn, pa, ptri = _vertex_normals(v, f)
    box = world.part_box(name)
    size = float(np.max(box.size))
    own_sel = np.zeros(len(v), dtype=bool)
    oc, onn, oaa = [], [], []
    own_tree = cKDTree(_samples(ptri))
    own_edge = _edge(ptri)
    for other in sorted(world.present):
        if other == name:
            continue
        if not world.part_box(other).overlaps(box.padded(0.05 * size), 0.0):
            continue
        ov, of = _mesh(world, other)
        on, oa, otri = _vertex_normals(ov, of)
        r = reach if reach is not None else max(0.02 * size, 0.6 * max(_edge(otri), own_edge))
        d_own, _ = cKDTree(_samples(otri)).query(v, distance_upper_bound=r)
        d_oth, _ = own_tree.query(ov, distance_upper_bound=r)
        own_sel |= np.isfinite(d_own)
        osel = np.isfinite(d_oth)
        oc.append(ov[osel])
        onn.append(on[osel])
        oaa.append(oa[osel])
    others = (np.concatenate(oc), np.concatenate(onn), np.concatenate(oaa)) if oc else \
        (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    return (v[own_sel], pn[own_sel], pa[own_sel]), others


def fit_screw(centres, normals, areas, *, iterations: int = 6, source: str = "fit") -> Screw | None:
    """The screw motion that the surfaces ``(centres, normals, areas)`` best admit (see the module
    docstring), or None when they admit a translation best (or are too few)."""
    c = np.asarray(centres, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    w = np.asarray(areas, dtype=np.float64)
    if len(c) < 6 or not np.sum(w) > 0:
        return None
    o = np.average(c, axis=0, weights=w)
    s = float(np.sqrt(np.average(np.sum((c - o) ** 2, axis=1), weights=w))) or 1.0
    p = (c - o) / s
    rows = np.hstack([np.cross(p, n), n])
    weight = w / np.sum(w)
    xi = None
    quality = math.inf
    for _ in range(max(1, iterations)):
        M = (rows * weight[:, None]).T @ rows
        lam, vec = np.linalg.eigh(M)
        xi = vec[:, 0]
        quality = float(lam[0] / lam[1]) if lam[1] > 0 else math.inf
        r = np.abs(rows @ xi)
        sigma = float(np.sqrt(np.sum(weight * r * r))) or 1e-300
        weight = (w / (1.0 + (r / (2.0 * sigma)) ** 2))
        weight = weight / np.sum(weight)
    wv, v0 = xi[:3], xi[3:]
    nw = float(np.linalg.norm(wv))
    if nw < 1e-6 * max(float(np.linalg.norm(v0)), 1e-300) or nw < 1e-9:
        return None
    axis = wv / nw
    lead_n = float(np.dot(wv, v0)) / (nw * nw)
    point_n = np.cross(wv, v0) / (nw * nw)
    axis = _canonical(axis)
    return Screw(axis, o + s * point_n, lead_n * s, source, quality)


def helix_score(points, axis, point, lead) -> float:
    """How far ``points`` are from lying on helices of ``lead`` about the line (``axis``,
    ``point``): each point's distance to its nearest neighbour in helical coordinates (radius, and
    the phase ``z / lead - phi`` scaled by the mean radius), capped at 5 % of the mean radius, and
    averaged. The vertices of a tessellated thread lie on helices of its lead (each vertex of the
    section traces one), so at the true axis and lead the points fall into tight clusters and the
    score drops to about zero; a tilt, an offset or a wrong lead spreads them."""
    from scipy.spatial import cKDTree
    a = g.unit(axis)
    x = np.asarray(points, dtype=np.float64) - np.asarray(point, dtype=np.float64)
    z = x @ a
    u, v, _ = g.plane_frame(a)
    px, py = x @ u, x @ v
    rho = np.hypot(px, py)
    psi = z / lead - np.arctan2(py, px)
    rm = float(np.mean(rho)) or 1.0
    emb = np.column_stack([rho, rm * np.cos(psi), rm * np.sin(psi)])
    d, _ = cKDTree(emb).query(emb, k=2)
    return float(np.mean(np.minimum(d[:, 1], 0.05 * rm))) / rm


_LN4 = math.log(4.0)


def refine_screw(s: Screw, points, scale: float, max_evals: int = 800) -> Screw:
    """The screw near ``s`` whose helices the ``points`` lie on best (:func:`helix_score`),
    minimised over the axis' tilt (2), its offset (2) and the lead by Nelder-Mead."""
    from scipy.optimize import minimize
    if s.lead == 0 or len(points) < 16:
        return s
    a0 = np.asarray(s.axis, dtype=np.float64)
    u, v, _ = g.plane_frame(a0)
    c0 = np.asarray(s.point, dtype=np.float64)
    P = np.asarray(points, dtype=np.float64)

    def screw_of(x):
        # the lead's log-factor held to +-ln(4): a simplex that wanders far (a shape on no helix:
        # the score is flat) must not overflow the exponential or ask for a lead of 1e300
        return Screw(g.unit(a0 + x[0] * u + x[1] * v), c0 + scale * (x[2] * u + x[3] * v),
                     s.lead * math.exp(float(np.clip(x[4], -_LN4, _LN4))), s.source, s.quality)

    def cost(x):
        if not np.all(np.isfinite(x)) or abs(x[4]) > _LN4 or abs(x[0]) + abs(x[1]) > 1.0:
            return math.inf
        sc = screw_of(x)
        return helix_score(P, sc.axis, sc.point, sc.lead)

    x0 = np.zeros(5)
    simplex = np.vstack([x0] + [x0 + np.eye(5)[i] * st for i, st in
                                enumerate((0.01, 0.01, 0.005, 0.005, 0.01))])
    res = minimize(cost, x0, method="Nelder-Mead",
                   options={"initial_simplex": simplex, "maxfev": int(max_evals), "xatol": 1e-8,
                            "fatol": 1e-12})
    x = res.x if res.fun <= cost(x0) else x0
    best = screw_of(x)
    return Screw(best.axis, best.point, best.lead, s.source + ", refined", s.quality)


def _canonical(a: np.ndarray) -> np.ndarray:
    """The axis direction with its largest component positive (a screw's axis has no sense)."""
    k = int(np.argmax(np.abs(a)))
    return a if a[k] > 0 else -a


def _closest_point(axis, point) -> np.ndarray:
    """The point of the line nearest the world origin."""
    a = np.asarray(axis, dtype=np.float64)
    c = np.asarray(point, dtype=np.float64)
    return c - np.dot(c, a) * a


# ------------------------------------------------------------------------------------ planner


@dataclass
class ScrewPlanner:
    """Screw removals (see the module docstring); settings below."""

    max_seconds: float = 120.0
    """Most seconds per query (within the query's own limit). A screw that keeps turning freely
    may need tens of seconds (each collision check of a thread in contact costs milliseconds);
    one that jams stops within a fraction of a turn."""
    scan_seconds: float = 10.0
    """Most seconds of the progress scan (step 3), within ``max_seconds``."""
    max_turns: float = 30.0
    """Most turns followed along one screw before it is given up."""
    step_deg: float = 10.0
    """Largest turn of one path segment, in degrees."""
    scan: bool = True
    """Scan the lead on candidate axes when the fitted screws do not free the part."""
    scan_leads: int = 24
    """Leads of the coarse scan per hand (geometric, from 0.2 % to 50 % of the part's size per
    radian)."""
    exit_every_deg: float = 30.0
    """How often (in degrees turned) a straight exit along the axis is tried."""
    fit_points: int = 600
    """About this many contact vertices are used for the lead scan of the fit."""
    scan_fit_leads: int = 200
    """Leads of the fit's scan per hand (geometric, from 0.1 % to 50 % of the part's size per
    radian)."""

    name = "screw"
    cost = 30

    def __post_init__(self) -> None:
        if not self.max_seconds > 0:
            raise PlanningError("screw: max_seconds must be positive")
        if not self.scan_seconds >= 0:
            raise PlanningError("screw: scan_seconds must be 0 or positive")
        if not self.max_turns > 0:
            raise PlanningError("screw: max_turns must be positive")
        if not 0 < self.step_deg <= 45:
            raise PlanningError("screw: step_deg must be in (0, 45]")
        if int(self.scan_leads) < 2:
            raise PlanningError("screw: scan_leads must be at least 2")
        if not self.exit_every_deg > 0:
            raise PlanningError("screw: exit_every_deg must be positive")
        if int(self.fit_points) < 16 or int(self.scan_fit_leads) < 8:
            raise PlanningError("screw: fit_points must be at least 16, scan_fit_leads at least 8")
        self.fit_points, self.scan_fit_leads = int(self.fit_points), int(self.scan_fit_leads)
        self.scan_leads = int(self.scan_leads)
        # the fitted screws per (world, part, present parts): the search asks again as parts leave
        self._cache: dict = {}
        self._cache_world = None

    # ------------------------------------------------------------------ protocol

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query, self.max_seconds)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        deadline = budget.deadline
        blockers: set[str] = set()
        tried: list[str] = []
        state = {"timed_out": False, "screws": 0}

        def result(path, screw: Screw | None, sense: int, turned: float):
            detail = {"screws": state["screws"], "fitted": state.get("fitted", [])}
            if path is not None:
                detail.update({"axis": [float(x) for x in screw.axis],
                               "point": [float(x) for x in _closest_point(screw.axis, screw.point)],
                               "lead": float(screw.lead), "pitch": float(screw.pitch), "hand": screw.hand,
                               "source": screw.source, "turns": round(turned / (2 * math.pi), 4),
                               "sense": sense})
                return RemovalResult(Status.FOUND, self.name, path=path,
                                     direction=exit_direction(path, screw.axis),
                                     blockers=frozenset(blockers), complete=False,
                                     seconds=budget.seconds, checks=budget.checks,
                                     tried=tuple(tried), detail=detail)
            status = Status.TIMEOUT if state["timed_out"] else Status.BLOCKED
            if status is Status.TIMEOUT and state.get("advancing"):
                detail["advancing"] = True  # cut short on a valid helix: more time continues it
            return RemovalResult(status, self.name, blockers=frozenset(blockers), complete=False,
                                 seconds=budget.seconds, checks=budget.checks,
                                 tried=tuple(tried), detail=detail)

        def attempt(s: Screw, label: str):
            """Follow ``s`` both ways; (path, sense, turned) or None."""
            tried.append(f"{self.name} {label} (pitch {s.pitch:.4g}, {s.hand})")
            state["screws"] += 1
            for sense in (1, -1):
                if budget.expired():
                    state["timed_out"] = True
                    return None
                path, turned, _ = self._follow(world, part, s, sense, deadline, blockers, state)
                if path is not None:
                    return path, sense, turned
            return None

        # 1-2: screws fitted to the contact (the best few), then the same axes in the other hand
        if self._cache_world is not world:
            # the cache holds one world's fits and helices cut short; a world of the same assembly at
            # a coarser tolerance (the search's next rung) keeps them: the fits come from the nominal
            # meshes, and a helix valid at a finer tolerance is valid at a coarser one (the parts
            # are only eroded more)
            old = self._cache_world
            same = old is not None and old.assembly is world.assembly and world.tolerance >= old.tolerance
            self._cache_world, self._cache = world, (self._cache if same else {})
        key = (part, world.present)
        found = self._cache.get(key)
        if found is None:
            own, others = contact_points(world, part)
            size = float(np.max(world.part_box(part).size))
            found = self._fitted(own, others, size)
            self._cache[key] = found
        state["fitted"] = [(round(s.pitch, 6), s.hand, round(q, 6)) for s, q in found]
        queue = [(s, s.source) for s, _ in found]
        queue += [(s.with_lead(-s.lead, "other hand"), "other hand") for s, _ in found[:1]]
        for s, label in queue:
            got = attempt(s, label)
            if got is not None:
                return result(got[0], s, got[1], got[2])
            if state["timed_out"]:
                return result(None, None, 0, 0.0)
        fitted = found[0][0] if found else None
        if not self.scan:
            return result(None, None, 0, 0.0)
        # 3: scanned leads on candidate axes (a bounded fallback)
        scan = budget.sub(self.scan_seconds)
        for axis_s in self._axes(world, part, query, fitted):
            got = self._scan(world, part, axis_s, scan.deadline, blockers, state, tried)
            if got is not None:
                return result(*got)
            if state["timed_out"] or scan.expired():
                state["timed_out"] = True
                break
        return result(None, None, 0, 0.0)

    # ------------------------------------------------------------------ candidates

    def _fitted(self, own, others, size: float, keep: int = 3) -> list:
        """``(screw, helix score)`` of the best screws for the contact zone, best first: the axis
        from the kinematic fit of the contact's normals (both parts), the lead scanned in both
        hands by :func:`helix_score` on the moving part's contact vertices, the best ``keep``
        local minima refined (axis and lead) by :func:`refine_screw`."""
        P = np.concatenate([own[0], others[0]])
        if len(own[0]) < 16:
            return []
        fitted = fit_screw(P, np.concatenate([own[1], others[1]]), np.concatenate([own[2], others[2]]),
                           source="contact fit")
        if fitted is None:
            return []
        pts = P  # the vertices of both sides of the contact lie on the screw's helices
        # the scan on an evenly thinned subset (deterministic), the refinement on all of them
        step = max(1, len(pts) // self.fit_points)
        few = pts[::step]
        leads = np.geomspace(1e-3 * size, 0.5 * size, self.scan_fit_leads)
        cands = []
        for sign in (1.0, -1.0):
            sc = np.array([helix_score(few, fitted.axis, fitted.point, sign * h) for h in leads])
            for k in range(len(leads)):
                if (k == 0 or sc[k] <= sc[k - 1]) and (k == len(leads) - 1 or sc[k] <= sc[k + 1]):
                    cands.append((float(sc[k]), sign * float(leads[k])))
        cands.sort()
        out = []
        for _, h in cands[:keep]:
            r = refine_screw(fitted.with_lead(h), few, size, max_evals=300)
            r = refine_screw(r, pts, size, max_evals=150)
            out.append((r, helix_score(pts, r.axis, r.point, r.lead)))
        out.sort(key=lambda t: t[1])
        return out

    def _axes(self, world, part: str, query: RemovalQuery, fitted: Screw | None) -> list[Screw]:
        """Axis lines to scan the lead on (lead 0 in the returned screws)."""
        out: list[Screw] = []
        if fitted is not None:
            out.append(fitted.with_lead(0.0, "scan on fitted axis"))
        v, f = _mesh(world, part)
        vn, va, _ = _vertex_normals(v, f)
        own = fit_screw(v, vn, va, source="symmetry axis")
        if own is not None:
            out.append(own.with_lead(0.0, "scan on symmetry axis"))
        centre = 0.5 * (world.part_box(part).lo + world.part_box(part).hi)
        for d in list(query.directions)[:3]:
            out.append(Screw(_canonical(g.unit(d)), centre, 0.0, "scan on principal axis"))
        uniq: list[Screw] = []
        for s in out:
            if all(not (abs(float(np.dot(s.axis, u.axis))) > 1 - 1e-6 and
                        np.linalg.norm(np.cross(s.point - u.point, u.axis)) < world.tolerance) for u in uniq):
                uniq.append(s)
        return uniq

    def _scan(self, world, part, base: Screw, deadline, blockers, state, tried):
        """Scan the lead on ``base``'s axis (both hands), refine the best; (path, screw, sense,
        turned) or None."""
        size = float(np.max(world.part_box(part).size))
        lo, hi = 2e-3 * size, 0.5 * size
        leads = np.geomspace(lo, hi, self.scan_leads)
        best = (-1.0, None, 0)
        tried.append(f"{self.name} {base.source} ({2 * self.scan_leads} leads)")
        for sign in (1.0, -1.0):
            for h in leads:
                for sense in (1, -1):
                    if clock.now() > deadline:
                        state["timed_out"] = True
                        return None
                    s = base.with_lead(sign * h)
                    state["screws"] += 1
                    path, turned, _ = self._follow(world, part, s, sense, deadline, blockers, state)
                    if path is not None:
                        return path, s, sense, turned
                    if turned > best[0]:
                        best = (turned, s, sense)
        turned, s, sense = best
        if s is None or turned <= 0:
            return None
        # golden-section on log(lead) between the best's neighbours in the grid
        ratio = leads[1] / leads[0]
        sign = 1.0 if s.lead > 0 else -1.0
        a, b = math.log(abs(s.lead) / ratio), math.log(abs(s.lead) * ratio)
        gr = (math.sqrt(5) - 1) / 2
        memo: dict[float, float] = {}

        def score(x):
            if x not in memo:
                if clock.now() > deadline:
                    state["timed_out"] = True
                    raise TimeoutError
                sc = base.with_lead(sign * math.exp(x), base.source + " (refined)")
                state["screws"] += 1
                path, t, _ = self._follow(world, part, sc, sense, deadline, blockers, state)
                if path is not None:
                    raise _Found(path, sc, sense, t)
                memo[x] = t
            return memo[x]

        try:
            for _ in range(16):
                x1, x2 = b - gr * (b - a), a + gr * (b - a)
                if score(x1) >= score(x2):
                    b = x2
                else:
                    a = x1
        except _Found as got:
            return got.args
        except TimeoutError:
            return None
        return None

    # ------------------------------------------------------------------ following one screw

    def _follow(self, world, part: str, s: Screw, sense: int, deadline: float, blockers: set, state):
        """Turn along ``s`` in ``sense`` until a straight exit along the axis is free.

        Returns ``(path or None, angle turned validly, checks)``."""
        fine = fine_resolution(world)
        axis = np.asarray(s.axis, dtype=np.float64)
        c = np.asarray(s.point, dtype=np.float64)
        # the step: the chord of the translation's circle (radius: the axis' distance from the
        # origin) within a quarter tolerance, and at most step_deg
        r_axis = float(np.linalg.norm(_closest_point(axis, c)))
        step = math.radians(self.step_deg)
        if r_axis > 0:
            cap = 2.0 * math.acos(max(-1.0, 1.0 - 0.25 * world.tolerance / r_axis))
            step = min(step, cap)
        step = max(step, 1e-6)
        max_angle = self.max_turns * 2 * math.pi
        exit_every = max(1, int(round(math.radians(self.exit_every_deg) / step)))
        advance = axis * (1.0 if s.lead * sense > 0 else -1.0)
        # a helix cut short by the deadline is resumed where it stopped when the same screw is
        # followed again with the same parts present (the search's next round gives more time)
        key = ("helix", part, world.present, tuple(np.round(axis, 9)), tuple(np.round(c, 9)),
               round(float(s.lead), 12), sense, step)
        path, k = self._cache.pop(key, ([g.IDENTITY.copy()], 0))
        prev = path[-1]
        while k * step < max_angle:
            if clock.now() > deadline:
                state["timed_out"] = True
                if k > 0:
                    self._cache[key] = (path, k)
                    state["advancing"] = True
                return None, k * step, 0
            if k % exit_every == 0 and (k > 0 or s.lead == 0):
                out = self._exit(world, part, prev, advance, fine)
                if out is not None:
                    return np.array(path + [out]), k * step, 0
            k += 1
            nxt = screw_pose(s, sense * k * step)
            mc = world.check_motion(part, prev, nxt, resolution=fine)
            if not mc.valid:
                blockers.update(mc.blockers)
                return None, (k - 1 + mc.last_valid) * step, 0
            path.append(nxt)
            prev = nxt
        return None, max_angle, 0

    def _exit(self, world, part: str, pose, direction, fine: float):
        """The pose straight out along ``direction`` from ``pose`` when that move is free, else None."""
        return straight_exit(world, part, pose, direction, fine, must_leave=True)


class _Found(Exception):
    """Carries a path out of the golden-section search."""
