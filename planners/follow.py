"""Removals that follow the shape of the way out: along a wire, or round an arc.

Two kinds of curved removal are common in real assemblies and hopeless for uniform sampling, the
way out being a thin tube in SE(3) (a ring that fits a rod closely has almost no room to spare in
five of its six degrees of freedom):

- **along a wire**: a ring, washer, clip or hub threaded on a bent rod, wire or tube must travel
  along the rod's centreline, its hole's axis turning with the rod's tangent, until it slides off
  an end. The planner traces the centreline of each present part that passes through the moving
  part, from the moving part's own position: cut the rod by a plane across the current tangent a
  small step ahead, take the cross-section nearest the predicted point, its centroid is the next
  centre and the step between the centres the next tangent (so the trace bends with the rod). The
  part rides along, turned by the minimal rotation from the first tangent to the current one
  (parallel transport: no twist about the rod);
- **round an arc**: a curved rack, a C-ring or a hook in a curved slot must turn about the axis of
  its own arc. The planner fits a circle to the part's vertices across each of its principal axes
  and turns the part about that circle's axis, both ways.

In both cases the part leaves by a straight move as soon as one is free (tested every few steps
along the principal axes, the tangent and the approach), or at the end of the trace. A ride is
screened with motions checked at the world's resolution (its valid motions cost up to four times
fewer checks before it is blocked) and, where it gets out, ridden again at a quarter of that resolution (as ``sp check``
does) if its path fails there; every motion of the returned path has been checked at that
resolution, and the path is shortened (a pose is dropped where its neighbours connect by one
motion checked at that resolution).

This is a geometric planner, not a sampling one: it is deterministic, fast (one trace per axis,
seconds), and it either finds the way out or says it did not; its blockers are those it met. Its
cost (5) puts it before ``axis-path`` (10) in a chain: it answers, yes or no, in a second or two,
where the axis-path graph search can take much longer on a large mesh.

Where a ride is blocked at some frame, the smallest correction that frees it is looked for: a twist
about the rod (free on a round rod; it swings the rest of the part clear, and fits a hole that is
not round), a shift across the rod or the arc of a few tolerances (a toothed track's fitted circle,
a centreline a little off at a bend), or both; the correction is kept for the rest of the ride.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sp import clock
from sp import geometry as g
from sp.query import RemovalQuery, RemovalResult, Status

from .kit import (Budget, begin, check_path, direction_label, exit_direction, fine_resolution, shortcut,
    straight_exit)

__all__ = ["FollowPlanner", "trace_centreline", "fit_circle"]

_TWISTS = tuple(math.radians(x) * sg for x in (5, 10, 20, 40, 60, 90, 120, 150) for sg in (1, -1)) + (math.pi,)
"""Twists about the rod tried, in this order, where the ride is blocked."""
_SHIFTS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0)
"""Shifts across the rod or arc tried where the ride is blocked, in tolerances."""


# ------------------------------------------------------------------------------------ geometry


def _section_loops(mesh, origin, normal):
    """The cross-sections of ``mesh`` by the plane through ``origin`` across ``normal``: a list of
    ``(centroid, radius)`` per closed loop (centroid of the loop's outline, weighted by length;
    radius: the mean distance of the outline from it)."""
    from trimesh.intersections import mesh_plane
    try:
        segs = mesh_plane(mesh, plane_normal=normal, plane_origin=origin)
    except (ValueError, IndexError):
        return []
    if len(segs) == 0:
        return []
    segs = np.asarray(segs, dtype=np.float64)
    # connected components of the segments through their (rounded) shared end points
    scale = max(float(np.ptp(segs.reshape(-1, 3), axis=0).max()), 1e-12)
    keys = np.round(segs.reshape(-1, 3) / (scale * 1e-7)).astype(np.int64)
    _, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(-1, 2)
    parent = list(range(int(inv.max()) + 1))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in inv:
        ra, rb = find(int(a)), find(int(b))
        if ra != rb:
            parent[ra] = rb
    comp = np.array([find(int(a)) for a, _ in inv])
    out = []
    for c in np.unique(comp):
        s = segs[comp == c]
        mid = 0.5 * (s[:, 0] + s[:, 1])
        w = np.linalg.norm(s[:, 1] - s[:, 0], axis=1)
        if w.sum() <= 0:
            continue
        cen = (mid * w[:, None]).sum(0) / w.sum()
        rad = float((np.linalg.norm(mid - cen, axis=1) * w).sum() / w.sum())
        out.append((cen, rad))
    return out


def trace_centreline(mesh, start, tangent, step: float, *, max_points: int = 4000,
                     max_gap: float | None = None, max_turn: float = 0.6, within=None):
    """Centres and tangents ``((k, 3), (k, 3))`` of the tube ``mesh`` from ``start`` along
    ``tangent`` (see the module's text); the trace ends where the plane a step ahead cuts nothing
    near the predicted point (the end of the rod) or after ``max_points``. The first centre is the
    centroid of the section through ``start`` nearest to it, or, with ``within`` (a box), the one
    nearest to ``start`` of those inside the box."""
    t = g.unit(tangent)
    loops = _section_loops(mesh, start, t)
    if within is not None:
        loops = [(c, r) for c, r in loops if np.all((c >= within.lo) & (c <= within.hi))]
    if not loops:
        return np.zeros((0, 3)), np.zeros((0, 3))
    cen, rad = min(loops, key=lambda cr: np.linalg.norm(cr[0] - start))
    gap = max_gap if max_gap is not None else max(2.0 * rad, 2.0 * step)
    if within is None and np.linalg.norm(cen - start) > gap:
        return np.zeros((0, 3)), np.zeros((0, 3))
    centres, tangents = [cen], [t]
    p = cen
    for _ in range(max_points):
        ahead = p + step * t
        loops = _section_loops(mesh, ahead, t)
        if not loops:
            break
        c, r = min(loops, key=lambda cr: np.linalg.norm(cr[0] - ahead))
        if np.linalg.norm(c - ahead) > max(gap, 3.0 * r):
            break
        d = c - p
        n = np.linalg.norm(d)
        if n < 1e-12:
            break
        t_new = d / n
        if math.acos(float(np.clip(t_new @ t, -1.0, 1.0))) > max_turn:
            break   # a kink in the section: another branch, not the same tube
        # the plane across the old tangent cuts a bend obliquely: re-cut across the new one
        loops2 = _section_loops(mesh, c, t_new)
        if loops2:
            c2, _ = min(loops2, key=lambda cr: np.linalg.norm(cr[0] - c))
            if np.linalg.norm(c2 - c) < max(gap, 3.0 * r):
                c = c2
                d = c - p
                n = np.linalg.norm(d)
                if n > 1e-12:
                    t_new = d / n
        centres.append(c)
        tangents.append(t_new)
        p, t = c, t_new
    return np.array(centres), np.array(tangents)


def fit_circle(points, axis):
    """The centre (a point of the axis line) and radius of the circle that best fits ``points``
    projected across ``axis`` (algebraic least squares), and the RMS of the fit relative to the
    radius; None when the points are collinear in projection."""
    a = g.unit(axis)
    u, v, _ = g.plane_frame(a)
    P = np.asarray(points, dtype=np.float64)
    x, y = P @ u, P @ v
    A = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    b = x * x + y * y
    try:
        sol, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    except np.linalg.LinAlgError:
        return None
    if rank < 3:
        return None   # collinear (or fewer than three distinct points) in projection
    cx, cy, c = sol
    r2 = c + cx * cx + cy * cy
    if not r2 > 0:
        return None
    r = math.sqrt(r2)
    rms = float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))
    centre = cx * u + cy * v + float(np.mean(P @ a)) * a
    return centre, r, rms / r


@dataclass
class _Ride:
    """Poses along a wire: frame ``k`` is the hole's middle, its axis and the transported turn;
    :meth:`pose` adds a twist about the axis (free on a round rod; it swings the rest of the part
    clear of the rod's other bends)."""

    h0: np.ndarray
    frames: list

    def __len__(self) -> int:
        return len(self.frames)

    def pose(self, k: int, twist: float = 0.0, offset=None) -> np.ndarray:
        hk, tk, qk = self.frames[k]
        q = qk if twist == 0.0 else g.quat_multiply(g.quat_from_axis_angle(tk, twist), qk)
        shift = hk - self.h0
        if offset is not None:
            shift = shift + (offset - (offset @ tk) * tk)   # across the rod only
        return _about(self.h0, q, shift)

    def across(self, k: int) -> list[np.ndarray]:
        """Eight unit directions across the rod's axis at frame ``k``."""
        u, v, _ = g.plane_frame(self.frames[k][1])
        return [math.cos(a) * u + math.sin(a) * v for a in np.arange(8) * (math.pi / 4)]


@dataclass
class _Arc:
    """Poses turning about the line through ``centre`` along ``axis``, ``dth`` per frame; an
    offset (a fitted centre is a little off a toothed or uneven track) shifts the part, and
    ``twist`` is not used."""

    centre: np.ndarray
    axis: np.ndarray
    dth: float
    n: int

    def __len__(self) -> int:
        return self.n

    def pose(self, k: int, twist: float = 0.0, offset=None) -> np.ndarray:
        shift = np.zeros(3) if offset is None else offset
        return _about(self.centre, g.quat_from_axis_angle(self.axis, k * self.dth), shift)

    def across(self, k: int) -> list[np.ndarray]:
        u, v, _ = g.plane_frame(self.axis)
        return [math.cos(t) * u + math.sin(t) * v for t in np.arange(8) * (math.pi / 4)] + \
            [self.axis, -self.axis]


def _about(point, q, shift=np.zeros(3)) -> np.ndarray:
    """The pose that turns by ``q`` about ``point`` and then moves by ``shift``."""
    R = g.quat_matrix(q)
    return g.pose(np.asarray(point) - R @ np.asarray(point) + shift, q)


# ------------------------------------------------------------------------------------ planner


@dataclass
class FollowPlanner:
    """Follow a wire the part is threaded on, or turn the part about its own arc (see the module).

    Settings: ``step`` (trace step as a fraction of the moving part's smallest extent), ``finer``
    (the steps tried in turn where a ride with ``step`` is blocked),
    ``exit_every`` (test a straight exit every this many poses), ``arc_fit`` (largest relative RMS
    of a circle fit for the arc mode), ``max_points`` (per trace), ``skip`` (how many frames a
    blocked ride may jump over in one checked motion), ``screen`` (ride first with motions checked
    at the world's resolution, and again at the fine one only where that ride gets out and its path
    fails there: a blocked ride, the common case where the part is not on a wire, costs fewer
    checks; on ATA general/11356 the body's rides took 16 s instead of 25 to 28 s).
    """

    step: float = 0.25
    finer: tuple = (0.1,)
    exit_every: int = 4
    arc_fit: float = 0.2
    max_points: int = 3000
    skip: int = 3
    screen: bool = True

    name = "follow"
    cost = 5

    def plan(self, query: RemovalQuery) -> RemovalResult:
        budget, refused = begin(self.name, query)
        if refused is not None:
            return refused
        world, part = query.world, query.part
        tried: list[str] = []
        blockers: set[str] = set()
        deadline = budget.deadline
        fine = fine_resolution(world)
        box = world.part_box(part)
        axes = _distinct(query.directions)[:6]
        candidates = []
        # along a wire: every present part whose box meets the moving part's box
        near = [o for o in sorted(world.present - {part})
                if world.part_box(o).overlaps(box, tol=world.tolerance * 4)]
        for other in near:
            for a in axes[:3]:
                for s in (1.0, -1.0):
                    candidates.append(("wire", other, a * s))
        # round an arc: the part's own, or that of a curved track it sits on
        for track in [part] + near:
            t_axes = axes if track == part else _distinct(_principal(world, track))
            for a in t_axes[:3]:
                for s in (1.0, -1.0):
                    candidates.append(("arc", track, a * s))
        for kind, other, a in candidates:
            if budget.expired():
                return self._result(Status.TIMEOUT, budget, blockers, tried)
            label = f"follow {kind} {other} {direction_label(a)}"
            tried.append(label)
            path = None
            # a ride blocked at a sharp bend may pass with frames closer together: each step
            # setting in turn (coarse first) until one rides through
            for step in (self.step, *self.finer):
                poses = (self._wire_poses(world, part, other, a, box, step) if kind == "wire"
                         else self._arc_poses(world, part, other, a, step))
                if poses is None or len(poses) < 2:
                    break   # nothing to ride on: a finer step will not change that
                # screened at the world's resolution, then ridden again at the final check's
                # where the screening ride got out and its path fails that check
                path = self._ride(world, part, poses, blockers, deadline, query,
                                  world.resolution if self.screen else fine)
                if self.screen and path is not None and not check_path(world, part, path, fine).valid:
                    path = self._ride(world, part, poses, blockers, deadline, query, fine)
                if path is not None or budget.expired():
                    break
            if path is None:
                continue
            # every motion again at the fine resolution (as sp check does): a ride that only the
            # coarse check passed is no way out
            if not check_path(world, part, path, fine).valid:
                tried.append(f"{label}: fails the fine check")
                continue
            short = shortcut(world, part, path, fine, deadline)
            if check_path(world, part, short, fine).valid:
                path = short
            return RemovalResult(Status.FOUND, self.name, path=path, direction=exit_direction(path, a),
                                 complete=False,
                                 seconds=budget.seconds, checks=budget.checks,
                                 tried=tuple(tried), detail={"mode": kind, "along": other,
                                                              "poses": int(len(path))})
        return self._result(Status.BLOCKED, budget, blockers, tried)

    def _result(self, status, budget: Budget, blockers, tried):
        return RemovalResult(status, self.name, blockers=frozenset(blockers), complete=False,
                             seconds=budget.seconds, checks=budget.checks, tried=tuple(tried))

    # -------------------------------------------------------------------------- pose sequences

    def _wire_poses(self, world, part, other, a, box, step_fraction: float):
        """Poses of ``part`` riding along the centreline of ``other`` from the part's position.

        A straight hole of length ``L`` on a bent rod sits on a chord of it: at arc length ``s`` the
        hole's axis is the chord from the centreline at ``s - L/2`` to ``s + L/2`` and its middle
        halfway between the chord's middle and the centreline at ``s`` (half the sagitta: the
        smallest deviation from the rod over the hole's length)."""
        mesh = _mesh_of(world, other)
        verts = _mesh_of(world, part).vertices
        proj = verts @ a
        length = float(proj.max() - proj.min())
        step = max(step_fraction * min(length, float(np.min(box.size))), 1e-3 * float(np.max(box.size)))
        start = box.center
        centres, tangents = trace_centreline(mesh, start, a, step, max_points=self.max_points,
                                             within=box)
        if len(centres) < 2:
            return None
        seg = np.linalg.norm(np.diff(centres, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        t_end = tangents[-1]
        t_begin = g.unit(centres[1] - centres[0])

        def at(s):
            if s <= 0:
                return centres[0] + s * t_begin
            if s >= arc[-1]:
                return centres[-1] + (s - arc[-1]) * t_end
            k = int(np.searchsorted(arc, s)) - 1
            f = (s - arc[k]) / max(arc[k + 1] - arc[k], 1e-15)
            return centres[k] + f * (centres[k + 1] - centres[k])

        def hole(s):
            lo, hi = at(s - 0.5 * length), at(s + 0.5 * length)
            mid = 0.5 * (lo + hi)
            return mid + 0.5 * (at(s) - mid), g.unit(hi - lo)

        h0, t0 = hole(0.0)
        q = np.array([1.0, 0.0, 0.0, 0.0])
        t_prev = t0
        s_end = arc[-1] + 0.5 * length + step
        n = int(math.ceil(s_end / step))
        frames = [(h0, t0, q)]
        for k in range(1, n + 1):
            hk, tk = hole(min(k * step, s_end))
            q = g.quat_multiply(g.rotation_between(t_prev, tk), q)
            q = q / np.linalg.norm(q)
            t_prev = tk
            frames.append((hk, tk, q))
        # beyond the rod's end the ride ends with a straight exit (see _ride)
        return _Ride(h0, frames)

    def _arc_poses(self, world, part, track, a, step_fraction: float):
        """Poses of ``part`` turning about the axis of the arc of ``track`` (itself or the part it
        rides on) across ``a`` (both senses are separate candidates: ``a`` and ``-a``)."""
        mesh = _mesh_of(world, track)
        fit = fit_circle(mesh.vertices, a)
        if fit is None:
            return None
        centre, radius, rel = fit
        if rel > self.arc_fit:
            return None
        step_len = max(step_fraction * float(np.min(world.part_box(part).size)), world.resolution)
        dth = min(0.05, step_len / radius)
        return _Arc(centre, g.unit(a), dth, int(math.ceil(2 * math.pi / dth)) + 1)

    # -------------------------------------------------------------------------- riding

    def _ride(self, world, part, poses, blockers, deadline, query, fine: float):
        """Move along ``poses`` while each motion is valid at resolution ``fine``; every
        ``exit_every`` poses (and at the end) try a straight exit. The path to outside the boundary,
        or None."""
        ride = poses if isinstance(poses, (_Ride, _Arc)) else None
        path = [g.IDENTITY if ride is not None else poses[0]]
        twist, offset = 0.0, np.zeros(3)
        k = 0
        while k < len(poses) - 1:
            k += 1
            if clock.now() > deadline:
                return None
            nxt = ride.pose(k, twist, offset) if ride is not None else poses[k]
            mc = world.check_motion(part, path[-1], nxt, resolution=fine)
            if not mc.valid and ride is not None:
                got = self._correct(world, part, ride, k, twist, offset, path[-1], deadline, fine)
                if got is None:
                    # a frame that the sections put badly (at a sharp bend): straight on to one of
                    # the next frames, if that motion is valid
                    for j in range(k + 1, min(k + 1 + self.skip, len(poses))):
                        cand = ride.pose(j, twist, offset)
                        if world.check_motion(part, path[-1], cand, resolution=fine).valid:
                            got, k = (twist, offset, cand), j
                            break
                if got is not None:
                    twist, offset, nxt = got
                    mc = None
            if mc is not None and not mc.valid:
                blockers.update(mc.blockers)
                return None
            path.append(nxt)
            if k % self.exit_every == 0 or k == len(poses) - 1:
                out = self._exit(world, part, path[-1], path[-2], query, fine)
                if out is not None:
                    return np.array(path + [out])
        return None

    @staticmethod
    def _correct(world, part, ride, k, twist, offset, prev, deadline, tol_res):
        """Where the ride is blocked at frame ``k``: the smallest correction (a twist about the rod,
        a shift across it of a few tolerances, or both) that makes the motion from ``prev``
        valid, as ``(twist, offset, pose)``; None if there is none. A hole that is not round, or
        a centreline that the sections put a little off, needs it at a bend."""
        tol = world.tolerance
        for mag in _SHIFTS:
            dirs = [np.zeros(3)] if mag == 0.0 else [d * (mag * tol) for d in ride.across(k)]
            twists = (0.0,) + (_TWISTS if isinstance(ride, _Ride) else ())
            for dt in twists:
                if clock.now() > deadline:
                    return None
                for d in dirs:
                    if mag == 0.0 and dt == 0.0:
                        continue
                    cand = ride.pose(k, twist + dt, offset + d)
                    if world.is_valid(part, cand) and world.check_motion(part, prev, cand, resolution=tol_res).valid:
                        return twist + dt, offset + d, cand
        return None

    def _exit(self, world, part, pose, before, query, resolution):
        """A straight move from ``pose`` to outside the boundary, if one is free: along the local
        direction of travel, then the query's directions."""
        dirs = []
        mv = pose[:3] - before[:3]
        if np.linalg.norm(mv) > 1e-12:
            dirs.append(g.unit(mv))
        dirs += [g.unit(d) for d in query.directions[:6]]
        for d in dirs:
            end = straight_exit(world, part, pose, d, resolution)
            if end is not None:
                return end
        return None


def _principal(world, name):
    from sp import heuristics as h
    return h.principal_axes(world.assembly.part(name))


def _distinct(dirs):
    out = []
    for d in dirs:
        d = g.unit(d)
        if not any(abs(float(d @ a)) > 1 - 1e-6 for a in out):
            out.append(d)
    return out


def _mesh_of(world, name):
    """The nominal mesh of a part (cached on the world)."""
    cache = world.cache.setdefault("follow.meshes", {})
    if name not in cache:
        from sp.mesh import part_mesh
        cache[name] = part_mesh(world.assembly.part(name))
    return cache[name]
