"""The collision world: FCL narrow phase over eroded part meshes, an AABB broadphase over the
present parts, and the contact tolerance.

Contact semantics (DESIGN.md, "Contact"): touching is not interference; overlap deeper than the
tolerance is. The world collides meshes *eroded* by half the tolerance (material shrunk, cavities
grown, see :mod:`sp.mesh`): two parts that touch are then a tolerance apart and never collide, and two
parts that overlap by more than the tolerance still do. Parts given as meshes (no CSG) are eroded by
moving their vertices inward, mitred so that the plane of each face moves in by the erosion
(:func:`sp.mesh.shrink_along_normals`).

The world answers two questions, kept apart as OMPL keeps them: is a pose valid
(:meth:`World.is_valid`, :meth:`World.collisions`), and is a motion valid
(:meth:`World.check_motion`: the end pose first, then bisection, at a resolution from the part's
size; :meth:`World.sweep`: every blocker of a straight move). Both count what they do.
"""

from __future__ import annotations

import heapq
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from . import geometry as g
from . import model as m
from .errors import SceneError
from .mesh import Tessellation, part_mesh

__all__ = ["World", "MotionCheck", "Sweep", "Counters", "default_tolerance", "MAX_WORLD_TRIANGLES",
           "ALLOWANCE_MARGIN"]

log = logging.getLogger("sp")


#: The most triangles the collision meshes of one scene may have together (each part's mesh is
#: eroded and given a bounding-volume tree; see ``sp.formats.meshfile.MAX_MESH_TRIANGLES``). The
#: count is checked as the meshes are built, so an over-large scene stops early.
MAX_WORLD_TRIANGLES = 8_000_000

#: The plan's rule for a pair that overlaps by ``d`` as assembled (``docs/plan-format.md``): along a
#: motion it may overlap by ``d + max(tolerance, ALLOWANCE_MARGIN * d)``. A tessellated thread's or
#: fit's overlap is not constant along the motion that keeps the true one: between the facet layers
#: of a helix it deepens by the facets' deviation from the surface (measured on
#: ``scenes/threaded/bolt_nut_rh_interfering``, 36 facets a turn: up to 16 % of its 0.019 along the
#: whole unscrewing). The exact oracle (``sp.oracle``) states the same rule.
ALLOWANCE_MARGIN = 0.25


def default_tolerance(bounds: g.Box) -> float:
    """The default contact tolerance: 1e-4 of the model's bounding-box diagonal."""
    return 1e-4 * max(bounds.diagonal, 1e-300)


def _unit_quat(q) -> tuple[float, float, float, float]:
    """``q`` (four floats, ``[w, x, y, z]``) scaled to length 1; ValueError for a zero or
    non-finite one (as :func:`sp.geometry.unit`)."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 0 or not math.isfinite(n):
        raise ValueError("zero or non-finite vector has no direction")
    return w / n, x / n, y / n, z / n


@dataclass
class Counters:
    """What the world has done (mutable, reset with :meth:`World.reset_counters`)."""

    checks: int = 0
    """Pose validity evaluations (one moving part at one pose against the present parts)."""
    valid: int = 0
    invalid: int = 0
    motions: int = 0
    """Motion checks and sweeps."""
    pairs: int = 0
    """Narrow-phase (FCL) pair tests."""
    pair_vertices: int = 0
    """The two collision meshes' vertex counts, summed over the pair tests (their size)."""
    pair_near: int = 0
    """The pairs' near-contact sizes (:meth:`World.near_size`), summed over the pair tests: what a
    test costs grows with the surface that lies close (:mod:`sp.clock`'s work clock reads it)."""


@dataclass(frozen=True)
class MotionCheck:
    """The result of a motion check."""

    valid: bool
    blockers: frozenset[str]
    """Present parts that the moving part overlapped (all of them along the motion when the check
    collected them, else those at the first invalid pose)."""
    last_valid: float
    """Fraction of the motion known valid from its start (1.0 when valid)."""
    checks: int


@dataclass(frozen=True)
class Sweep:
    """Every blocker of a straight move, and how far the part gets before the first contact."""

    blockers: frozenset[str]
    free_distance: float
    """Distance along the direction that is known free from the start (the whole distance when no
    part blocks)."""
    checks: int
    first_hit: dict = field(default_factory=dict)
    """For each blocker, the distance at which it was first hit."""


def _build_bvh(fcl, v: np.ndarray, f: np.ndarray, name: str, source: str | None = None):
    """FCL's bounding-volume tree of a part's mesh; a :class:`SceneError` naming the part when FCL
    cannot build it (out of memory, bad data: a step that does not return ``BVH_OK``), rather than a
    broken tree that finds no contact."""
    geom = fcl.BVHModel()
    step, why = "beginModel", None
    try:
        ret = geom.beginModel(len(v), len(f))
        if ret == 0:
            step = "addSubModel"  # python-fcl returns True for BVH_OK here and raises otherwise
            ret = geom.addSubModel(v, f)
            if ret is True or (not isinstance(ret, bool) and ret == 0):
                step = "endModel"
                ret = geom.endModel()
    except (MemoryError, ValueError) as e:
        ret, why = None, f"{type(e).__name__}: {e}"
    if why is not None or ret != 0:
        raise SceneError(f"FCL cannot build the collision tree of its mesh ({len(f)} triangles): "
                         f"{step}() " + (f"failed ({why})" if why else f"returned {ret!r}, not BVH_OK"),
                         path=source, entity=name)
    return geom


class World:
    """Collision world of one assembly.

    Parameters
    ----------
    assembly:
        the parts, in their assembled poses.
    tolerance:
        contact tolerance in model units; None: 1e-4 of the bounding-box diagonal.
    resolution:
        largest step of a discretised motion (in model units, for the farthest point of the part);
        None: a quarter of the smallest envelope extent of any part, at most 1/50 of the diagonal.
    broadphase:
        use the AABB index of the present parts; False tests every present part (a baseline).
    allow_initial_overlap:
        parts that already overlap in the assembled state (deeper than the tolerance) are given a
        pairwise allowance: for that pair only, the meshes are eroded further, by the least amount
        that separates them as assembled (found by bisection). Motions that keep the overlap are
        then valid and motions that deepen it are not (by more than the tolerance or
        :data:`ALLOWANCE_MARGIN` of it, whichever is larger). Each allowance is logged and listed in
        :attr:`allowances` (pair -> the overlap depth allowed). An overlap deeper than
        ``max_allowance`` of the smaller part's size (its smallest extent) is *gross*, a fault of
        the model rather than of its tessellation: it gets no allowance and is listed in
        :attr:`gross_overlaps` (pair -> measured depth), which :func:`sp.search.plan` refuses.
    """

    def __init__(self, assembly: m.Assembly, *, tolerance: float | None = None,
                 resolution: float | None = None, broadphase: bool = True,
                 tessellation: Tessellation | None = None, allow_initial_overlap: bool = True,
                 max_allowance: float = 0.1, resolution_scale: float = 1.0):
        import fcl  # noqa: F401  (fail early with a clear message if missing)

        self.assembly = assembly
        self.names: tuple[str, ...] = assembly.names
        self.index = {n: i for i, n in enumerate(self.names)}
        self.envelopes = [g.part_envelope(p) for p in assembly.parts]
        self.bounds = self.envelopes[0]
        for e in self.envelopes[1:]:
            self.bounds = self.bounds.union(e)
        self.tolerance = float(tolerance) if tolerance is not None else default_tolerance(self.bounds)
        if not self.tolerance > 0 or not math.isfinite(self.tolerance):
            raise ValueError("tolerance must be a positive number")
        self.erosion = 0.5 * self.tolerance
        # collision meshes need chords within a fraction of the tolerance, not of each radius
        base = tessellation or Tessellation(chord_rel=math.inf)
        self.tess = Tessellation(base.chord_rel, min(base.chord_abs, self.tolerance / 8),
                                 base.min_segments, base.max_segments)
        self.broadphase = broadphase
        self._fcl = fcl
        self._req = fcl.CollisionRequest()
        # one collision mesh per part (eroded); boxes and exits come from its vertices, padded by the
        # erosion and the chord tolerance so that they enclose the true part
        self._vert: list[np.ndarray] = []
        self._static: list = []
        self._moving: list = []
        lo, hi = [], []
        self._radius = np.zeros(len(self.names))
        self._centre = np.zeros((len(self.names), 3))
        self._box_pad = self.erosion + self.tess.chord_abs + 1e-12 * self.bounds.diagonal
        triangles = 0
        for i, p in enumerate(assembly.parts):
            cm = part_mesh(p, erosion=self.erosion, tess=self.tess)
            v = np.asarray(cm.vertices, dtype=np.float64)
            f = np.asarray(cm.faces, dtype=np.int32)
            triangles += len(f)
            if triangles > MAX_WORLD_TRIANGLES:
                raise SceneError(f"the collision meshes of the scene have more than {MAX_WORLD_TRIANGLES:,} "
                                 f"triangles (reached at part {p.name!r}, {i + 1} of {len(assembly.parts)}); "
                                 "decimate the largest meshes, or plan a sub-assembly", path=assembly.source)
            if len(f) == 0:
                # eroded away entirely (thinner than the tolerance): it cannot collide
                c = self.envelopes[i].center
                v = np.array([c, c, c])
                f = np.array([[0, 1, 2]], dtype=np.int32)
            self._vert.append(v)
            geom = _build_bvh(fcl, v, f, p.name, assembly.source)
            self._static.append(fcl.CollisionObject(geom, fcl.Transform()))
            self._moving.append(fcl.CollisionObject(geom, fcl.Transform()))
            lo.append(v.min(axis=0))
            hi.append(v.max(axis=0))
            c = 0.5 * (v.min(axis=0) + v.max(axis=0))
            self._centre[i] = c
            self._radius[i] = float(np.max(np.linalg.norm(v - c, axis=1))) + self._box_pad
        self._lo = np.array(lo)
        self._hi = np.array(hi)
        self._nv = [int(len(v)) for v in self._vert]
        # each part's box as centre and half sizes (plain floats, for _box_at)
        self._box_ch = [tuple(float(c) for c in np.r_[0.5 * (a + b), 0.5 * (b - a)])
                        for a, b in zip(self._lo, self._hi)]
        self._box_lh = [tuple(float(c) for c in np.r_[a, b]) for a, b in zip(self._lo, self._hi)]
        self._box_eps = 1e-12 * (self.bounds.diagonal + float(np.max(np.abs(self._lo), initial=0.0))
                                 + float(np.max(np.abs(self._hi), initial=0.0)))
        self._nlo = self._lo - self._box_pad
        self._nhi = self._hi + self._box_pad
        self._start_hits: dict[int, frozenset[int]] = {}
        self.present_mask = np.ones(len(self.names), dtype=bool)
        # the seed's enclosing boundary: the model's box with a margin of a round number, about 1 %
        # of the diagonal (0.1 for a model of about 10 units); exits are rounded up to it too
        self._unit_exp = math.floor(math.log10(max(self.bounds.diagonal, 1e-300))) - 2
        self.unit = 10.0 ** self._unit_exp
        self.boundary = self.bounds.padded(self.unit)
        # motion resolution from the parts' sizes: a quarter of a part's smallest extent (at most
        # 1/50 of the diagonal); a pair is sampled at the finer of its two parts' resolutions
        sizes = np.array([e.size for e in self.envelopes])
        small = np.array([float(np.min(z[z > 0])) if np.any(z > 0) else 1.0 for z in sizes])
        self._res = np.minimum(0.25 * small, self.bounds.diagonal / 50) * float(resolution_scale)
        self.resolution = float(resolution) if resolution is not None else float(np.min(self._res))
        if resolution is not None:
            self._res[:] = float(resolution)
        if not self.resolution > 0:
            raise ValueError("resolution must be positive")
        self.counters = Counters()
        self._near: dict[tuple[int, int], int] = {}
        self._kd: dict[int, tuple] = {}
        self._pair: dict[tuple[int, int], tuple] = {}
        self.allowances: dict[tuple[str, str], float] = {}
        self.gross_overlaps: dict[tuple[str, str], float] = {}
        self.max_allowance = float(max_allowance)
        if allow_initial_overlap:
            self._make_allowances(max_allowance)

    def _bvh(self, part: m.Part, erosion: float):
        fcl = self._fcl
        cm = part_mesh(part, erosion=erosion, tess=self.tess)
        v = np.asarray(cm.vertices, dtype=np.float64)
        f = np.asarray(cm.faces, dtype=np.int32)
        if len(f) == 0:
            v = np.zeros((3, 3))
            f = np.array([[0, 1, 2]], dtype=np.int32)
        return _build_bvh(fcl, v, f, part.name, self.assembly.source)

    def _make_allowances(self, max_allowance: float) -> None:
        fcl = self._fcl
        pairs = self.overlapping_pairs()
        # the assembled-pose hits of every part, from the same pair tests
        hits: dict[int, set[int]] = {i: set() for i in range(len(self.names))}
        for a, b in pairs:
            hits[self.index[a]].add(self.index[b])
            hits[self.index[b]].add(self.index[a])
        self._start_hits = {i: frozenset(v) for i, v in hits.items()}
        for a, b in pairs:
            i, j = self.index[a], self.index[b]
            pa, pb = self.assembly.parts[i], self.assembly.parts[j]
            size = float(min(np.min(self.envelopes[i].size), np.min(self.envelopes[j].size)))
            # the overlap depth d of a pair that the extra erosion x (each part) just separates is
            # d = tolerance + 2 x (each part is already eroded by half the tolerance)
            cap = max(0.5 * (max_allowance * size - self.tolerance), 0.0)

            def apart(extra):
                ga, gb = self._bvh(pa, self.erosion + extra), self._bvh(pb, self.erosion + extra)
                oa, ob = fcl.CollisionObject(ga, fcl.Transform()), fcl.CollisionObject(gb, fcl.Transform())
                return (not fcl.collide(oa, ob, self._req, fcl.CollisionResult())), ga, gb

            lo, hi = 0.0, min(self.tolerance, cap)
            ok, ga, gb = apart(hi)
            if not ok and cap > hi and not apart(cap)[0]:
                ok = False   # hopeless: one try at the cap instead of doubling up to it
            else:
                while not ok and hi < cap:
                    lo, hi = hi, min(cap, 2 * hi)
                    ok, ga, gb = apart(hi)
            if not ok:
                depth = self._gross_depth(apart, cap, size)
                self.gross_overlaps[(a, b)] = depth
                log.warning("parts %s and %s overlap by %s in the assembled state, more than %g of the "
                            "smaller part's size (%.3g): no allowance", a, b,
                            "more than the smaller part's size" if depth == math.inf else f"about {depth:.3g}",
                            max_allowance, size)
                continue
            for _ in range(12):
                mid = 0.5 * (lo + hi)
                ok_mid, ga_m, gb_m = apart(mid)
                if ok_mid:
                    hi, ga, gb = mid, ga_m, gb_m
                else:
                    lo = mid
            # a motion may deepen the assembled overlap d by the larger of the tolerance (as it
            # may press touching parts together by less than the tolerance) and a share of d (the
            # facets' deviation; ALLOWANCE_MARGIN): the pair is eroded by half of that more
            depth = self.tolerance + 2 * hi
            ga, gb = apart(hi + 0.5 * max(self.tolerance, ALLOWANCE_MARGIN * depth))[1:]
            self._pair[(i, j)] = (fcl.CollisionObject(ga, fcl.Transform()), fcl.CollisionObject(gb, fcl.Transform()))
            self._pair[(j, i)] = (fcl.CollisionObject(gb, fcl.Transform()), fcl.CollisionObject(ga, fcl.Transform()))
            self.allowances[(a, b)] = depth
            self._start_hits[i] = self._start_hits[i] - {j}
            self._start_hits[j] = self._start_hits[j] - {i}
            log.warning("parts %s and %s overlap in the assembled state (by about %.3g); motions that "
                        "keep that overlap are allowed, motions that deepen it are not", a, b, depth)

    def _gross_depth(self, apart, cap: float, size: float) -> float:
        """The depth of an overlap known to exceed the allowance: the least extra erosion that
        separates the pair (as for an allowance: depth = tolerance + twice the extra), by doubling
        from ``cap`` up to half the smaller part's smallest extent and a few bisections (a measure for the
        message, not an allowance); ``inf`` when even eroding the smaller part away does not."""
        lo = hi = max(cap, self.tolerance)
        top = 0.5 * size   # eroded by half its smallest extent, the smaller part is gone
        while hi < top:
            hi = min(top, 2 * hi)
            if apart(hi)[0]:
                break
            lo = hi
        else:
            return math.inf
        # each try meshes both parts again: a few bisections, the depth to a few per cent
        for _ in range(4):
            mid = 0.5 * (lo + hi)
            if apart(mid)[0]:
                hi = mid
            else:
                lo = mid
        return self.tolerance + (lo + hi)

    def gross_overlap_message(self) -> str | None:
        """One line per gross overlap (pair and measured depth), or None when there is none."""
        if not self.gross_overlaps:
            return None
        lines = []
        for (a, b), depth in self.gross_overlaps.items():
            i, j = self.index[a], self.index[b]
            size = float(min(np.min(self.envelopes[i].size), np.min(self.envelopes[j].size)))
            how = "more than the smaller part's size" if depth == math.inf else f"about {depth:.4g}"
            lines.append(f"parts {a} and {b} overlap by {how} in the assembled state, "
                         f"more than {self.max_allowance:g} of the smaller part's size ({size:.4g}): the model is "
                         "wrong there (fix the scene), or give a larger --tolerance")
        return "; ".join(lines)

    def near_size(self, i: int, j: int) -> int:
        """The near-contact size of parts ``i`` and ``j`` (indices): how many vertices of either
        collision mesh lie within twice the larger mean vertex spacing of the other's vertices, as
        assembled. FCL's narrow phase descends to the triangles wherever two surfaces lie that
        close, so a test of a pair that fits closely (a thread in its nut: over a thousand) costs
        milliseconds, and one of parts that touch at a few places (tens) costs tens of
        microseconds, whatever their meshes' sizes: the work clock (:mod:`sp.clock`) prices a test
        by it. Computed once per pair, when first tested."""
        key = (i, j) if i < j else (j, i)
        n = self._near.get(key)
        if n is None:
            (ti, si), (tj, sj) = self._tree(i), self._tree(j)
            r = 2.0 * max(si, sj)
            n = 0
            for v, lo, hi, t in ((self._vert[i], self._lo[j], self._hi[j], tj),
                                 (self._vert[j], self._lo[i], self._hi[i], ti)):
                v = v[np.all((v >= lo - r) & (v <= hi + r), axis=1)]
                if len(v):
                    n += int(np.count_nonzero(np.isfinite(t.query(v, distance_upper_bound=r)[0])))
            self._near[key] = n
        return n

    def _tree(self, i: int):
        """(k-d tree of part ``i``'s collision vertices, their mean spacing)."""
        kd = self._kd.get(i)
        if kd is None:
            from scipy.spatial import cKDTree
            v = self._vert[i]
            t = cKDTree(v)
            d = t.query(v, k=2)[0][:, 1] if len(v) > 1 else np.zeros(1)
            d = d[d > 0]
            kd = self._kd[i] = (t, float(np.mean(d)) if len(d) else 0.0)
        return kd

    def _pair_objects(self, i: int, j: int):
        """(moving object of i, static object of j) for the narrow phase of the pair."""
        special = self._pair.get((i, j))
        if special is None:
            return self._moving[i], self._static[j]
        return special

    # ------------------------------------------------------------------ present parts

    @property
    def present(self) -> frozenset[str]:
        return frozenset(n for n, on in zip(self.names, self.present_mask) if on)

    def remove(self, name: str) -> None:
        self.present_mask[self.index[name]] = False

    def add(self, name: str) -> None:
        self.present_mask[self.index[name]] = True

    def set_present(self, names) -> None:
        self.present_mask[:] = False
        for n in names:
            self.present_mask[self.index[n]] = True

    def reset_counters(self) -> None:
        self.counters = Counters()

    # ------------------------------------------------------------------ public views
    # What other modules (heuristics, the robot check, planners) may read of the world. Nothing
    # outside this module touches an underscore attribute.

    def vertices(self, name: str) -> np.ndarray:
        """The vertices of the part's collision mesh (eroded, as assembled), read-only."""
        v = self._vert[self.index[name]].view()
        v.flags.writeable = False
        return v

    @property
    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``, each ``(n, 3)``: the box of every part's collision mesh as assembled, in
        the order of :attr:`names` (read-only)."""
        lo, hi = self._lo.view(), self._hi.view()
        lo.flags.writeable = hi.flags.writeable = False
        return lo, hi

    def moving_box(self, name: str, pose) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the box of the part's collision-mesh box moved to ``pose``."""
        return self._moving_box(self.index[name], pose)

    def object_hits(self, obj, lo, hi, candidates) -> list[int]:
        """The indices among ``candidates`` (part indices) whose collision mesh, as assembled,
        collides with the FCL collision object ``obj`` (its transform already set); ``lo``, ``hi``:
        the box of ``obj``, for the broadphase. Used for shapes that are not parts (a robot's links,
        its tool)."""
        candidates = np.asarray(candidates, dtype=np.int64)
        sel = candidates[np.all(self._lo[candidates] <= hi, axis=1) & np.all(self._hi[candidates] >= lo, axis=1)]
        fcl = self._fcl
        return [int(j) for j in sel if fcl.collide(obj, self._static[j], self._req, fcl.CollisionResult())]

    def object_hits_part(self, obj, name: str, pose) -> bool:
        """Whether the FCL object ``obj`` (its transform set) collides with the part ``name`` moved
        to ``pose``."""
        i = self.index[name]
        self._place(i, pose)
        return bool(self._fcl.collide(obj, self._moving[i], self._req, self._fcl.CollisionResult()))

    @property
    def cache(self) -> dict:
        """A dictionary that lives as long as the world, for what planners and heuristics derive
        from its geometry (nominal meshes, fitted axes). Key it by the module's name, e.g.
        ``world.cache.setdefault("follow.meshes", {})``."""
        c = self.__dict__.get("_cache")
        if c is None:
            c = self._cache = {}
        return c

    # ------------------------------------------------------------------ geometry queries

    def part_box(self, name: str, pose=None) -> g.Box:
        """An axis-aligned box that encloses the part at ``pose`` (from its mesh's vertices, padded
        by the erosion and the chord tolerance)."""
        v = self._vert[self.index[name]]
        if pose is not None:
            v = g.transform_points(pose, v)
        return g.Box.of_points(v).padded(self._box_pad)

    def outside_boundary(self, name: str, pose) -> bool:
        """Whether the part's box at ``pose`` no longer overlaps the boundary (plan-format.md)."""
        b = self.part_box(name, pose)
        return not b.overlaps(self.boundary, 0.0) or bool(np.any(b.lo >= self.boundary.hi) or
                                                          np.any(b.hi <= self.boundary.lo))

    def exit_distance(self, name: str, direction, pose=None) -> float:
        """How far the part (assembled, or at ``pose``) must move along ``direction`` (a unit
        vector) until its box is clear of the boundary, with a margin of one tolerance, rounded up
        to the world's unit."""
        d = g.unit(direction)
        i = self.index[name]
        if pose is None:
            lo, hi = self._nlo[i], self._nhi[i]
        else:
            box = self.part_box(name, pose)
            lo, hi = box.lo, box.hi
        best = math.inf
        for k in range(3):
            if d[k] > 1e-12:
                best = min(best, (self.boundary.hi[k] - lo[k]) / d[k])
            elif d[k] < -1e-12:
                best = min(best, (self.boundary.lo[k] - hi[k]) / d[k])
        dist = max(best, 0.0) + self.tolerance
        k = math.ceil(dist / self.unit - 1e-9)
        return float(f"{k}e{self._unit_exp}")  # k units exactly as written (no 2.4000000000000004)

    def segment_length(self, name: str, a, b) -> float:
        """An upper bound of how far any point of the part moves between poses ``a`` and ``b``."""
        i = self.index[name]
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        dq = g.compose(b, g.inverse(a))
        ang = g.quat_angle(dq[3:7])
        # farthest point of the part from the rotation centre (the world origin, moved by a)
        c = g.transform_points(a, self._centre[i][None, :])[0]
        r = float(np.linalg.norm(c)) + self._radius[i]
        return float(np.linalg.norm(b[:3] - a[:3])) + ang * r

    # ------------------------------------------------------------------ validity

    def _candidates(self, lo, hi, skip: int) -> np.ndarray:
        if self.broadphase and len(self._box_lh) <= 16:
            # a few parts (a puzzle, a fastener pair): plain floats cost a third of the arrays' ufuncs
            (l0, l1, l2), (h0, h1, h2) = lo.tolist(), hi.tolist()
            boxes = zip(self.present_mask.tolist(), self._box_lh)
            return np.array([j for j, (on, (a0, a1, a2, b0, b1, b2)) in enumerate(boxes)
                             if on and j != skip and a0 <= h0 and a1 <= h1 and a2 <= h2
                             and b0 >= l0 and b1 >= l1 and b2 >= l2], dtype=np.intp)
        if self.broadphase:
            mask = self.present_mask & (self._lo <= hi).all(axis=1) & (self._hi >= lo).all(axis=1)
        else:
            mask = self.present_mask.copy()
        mask[skip] = False
        return mask.nonzero()[0]

    def _moving_box(self, i: int, pose) -> tuple[np.ndarray, np.ndarray]:
        """The axis-aligned box of part ``i``'s box turned and moved by ``pose``."""
        p = pose.tolist() if isinstance(pose, np.ndarray) else [float(v) for v in pose]
        return self._box_at(i, p, _unit_quat(p[3:7]))

    def _box_at(self, i: int, p, q) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_moving_box` for the pose ``p`` (a list) with unit quaternion ``q``: centre
        ``R c + t`` and half sizes ``|R| h``, which is the box of the turned corners, without
        turning them (the hot path of every check: plain floats, no arrays until the result),
        grown by a rounding margin."""
        w, x, y, z = q
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
        r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
        r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
        cx, cy, cz, hx, hy, hz = self._box_ch[i]
        e = self._box_eps
        mx = r00 * cx + r01 * cy + r02 * cz + p[0]
        my = r10 * cx + r11 * cy + r12 * cz + p[1]
        mz = r20 * cx + r21 * cy + r22 * cz + p[2]
        ex = abs(r00) * hx + abs(r01) * hy + abs(r02) * hz + e
        ey = abs(r10) * hx + abs(r11) * hy + abs(r12) * hz + e
        ez = abs(r20) * hx + abs(r21) * hy + abs(r22) * hz + e
        return np.array((mx - ex, my - ey, mz - ez)), np.array((mx + ex, my + ey, mz + ez))

    def _place(self, i: int, pose) -> None:
        p = np.asarray(pose, dtype=np.float64)
        self._moving[i].setTransform(self._fcl.Transform(g.unit(p[3:7]), p[:3]))

    def _hits(self, i: int, pose, candidates=None, first_only: bool = False) -> list[int]:
        fcl = self._fcl
        p = pose.tolist() if isinstance(pose, np.ndarray) else [float(v) for v in pose]
        q = _unit_quat(p[3:7])
        if candidates is None:
            lo, hi = self._box_at(i, p, q)
            candidates = self._candidates(lo, hi, i)
        if len(candidates) == 0:
            return []
        tf = fcl.Transform(q, p[:3])
        self._moving[i].setTransform(tf)
        out = []
        req = self._req
        pairs = self._pair
        nv = self._nv
        near = self._near
        for j in candidates:
            self.counters.pairs += 1
            self.counters.pair_vertices += nv[i] + nv[j]
            w = near.get((i, j) if i < j else (j, i))
            self.counters.pair_near += w if w is not None else self.near_size(i, j)
            if (i, j) in pairs:
                mv, st = pairs[(i, j)]
                mv.setTransform(tf)
            else:
                mv, st = self._moving[i], self._static[j]
            if fcl.collide(mv, st, req, fcl.CollisionResult()):
                out.append(int(j))
                if first_only:
                    break
        return out

    def _assembled_hits(self, i: int) -> frozenset[int]:
        """Parts that part ``i`` overlaps in the assembled state, whether present or not (cached:
        the assembled geometry never changes)."""
        hit = self._start_hits.get(i)
        if hit is None:
            saved = self.present_mask.copy()
            self.present_mask[:] = True
            try:
                hit = frozenset(self._hits(i, g.IDENTITY))
            finally:
                self.present_mask[:] = saved
            self._start_hits[i] = hit
        return hit

    def collisions(self, name: str, pose) -> frozenset[str]:
        """The present parts that part ``name`` at ``pose`` overlaps (deeper than the tolerance)."""
        i = self.index[name]
        p = np.asarray(pose, dtype=np.float64)
        if np.array_equal(p, g.IDENTITY):
            hits = [j for j in sorted(self._assembled_hits(i)) if self.present_mask[j]]
        else:
            hits = self._hits(i, pose)
        self.counters.checks += 1
        if hits:
            self.counters.invalid += 1
        else:
            self.counters.valid += 1
        return frozenset(self.names[j] for j in hits)

    def is_valid(self, name: str, pose) -> bool:
        """Whether part ``name`` at ``pose`` is free of the present parts (touching is free)."""
        i = self.index[name]
        hits = self._hits(i, pose, first_only=True)
        self.counters.checks += 1
        if hits:
            self.counters.invalid += 1
            return False
        self.counters.valid += 1
        return True

    def check_motion(self, name: str, pose_a, pose_b, *, collect: bool = False,
                     resolution: float | None = None) -> MotionCheck:
        """Whether part ``name`` moves from ``pose_a`` to ``pose_b`` (interpolated as plan-format.md
        says) without overlapping a present part.

        The end pose is tested first, then the motion is bisected (the midpoint of the longest
        untested interval first) down to ``resolution``. With ``collect`` every sample is tested
        and every blocker is reported; otherwise the check stops at the first invalid pose.
        The start pose is assumed valid (it is the end of the previous motion).
        """
        i = self.index[name]
        length = self.segment_length(name, pose_a, pose_b)
        self.counters.motions += 1
        # candidates: present parts whose boxes meet the swept box (conservative: moving box at the
        # samples' ends padded by the longest chord of the interpolation)
        lo_a, hi_a = self._moving_box(i, pose_a)
        lo_b, hi_b = self._moving_box(i, pose_b)
        pad = length if not np.allclose(np.asarray(pose_a)[3:], np.asarray(pose_b)[3:]) else 0.0
        cand = self._candidates(np.minimum(lo_a, lo_b) - pad, np.maximum(hi_a, hi_b) + pad, i)
        res = resolution or (min(self._res[i], float(np.min(self._res[cand]))) if len(cand) else self._res[i])
        n = max(1, int(math.ceil(length / res)))
        checks = 0
        blockers: set[int] = set()
        first_bad = None
        if len(cand) == 0:
            self.counters.checks += 1
            self.counters.valid += 1
            return MotionCheck(True, frozenset(), 1.0, 1)

        def test(k: int) -> bool:
            nonlocal checks
            s = k / n
            pose = g.interpolate(pose_a, pose_b, s)
            lo, hi = self._moving_box(i, pose)
            sub = cand[np.all(self._lo[cand] <= hi, axis=1) & np.all(self._hi[cand] >= lo, axis=1)] \
                if self.broadphase else cand
            hits = self._hits(i, pose, sub, first_only=not collect)
            checks += 1
            self.counters.checks += 1
            if hits:
                self.counters.invalid += 1
                blockers.update(hits)
                return False
            self.counters.valid += 1
            return True

        ok = True
        if not test(n):
            ok = False
            first_bad = n
            if not collect:
                return MotionCheck(False, frozenset(self.names[j] for j in blockers), 0.0, checks)
        # bisection order: a heap of intervals by length
        heap = [(-(n - 0), 0, n)]
        while heap:
            _, a, b = heapq.heappop(heap)
            if b - a <= 1:
                continue
            mid = (a + b) // 2
            if not test(mid):
                ok = False
                first_bad = mid if first_bad is None else min(first_bad, mid)
                if not collect:
                    break
            heapq.heappush(heap, (-(mid - a), a, mid))
            heapq.heappush(heap, (-(b - mid), mid, b))
        last = 1.0 if ok else max(0.0, (first_bad - 1) / n)
        return MotionCheck(ok, frozenset(self.names[j] for j in blockers), last, checks)

    def sweep(self, name: str, direction, distance: float, *, resolution: float | None = None) -> Sweep:
        """Every present part that blocks the straight move of ``name`` by ``distance`` along the
        unit vector ``direction`` from its assembled pose.

        For each present part whose box meets the swept box (the seed's envelope check), only the
        stretch of the move where the moving box overlaps that part's box is sampled, at
        ``resolution``; a part is a blocker at its first contact.
        """
        i = self.index[name]
        d = g.unit(direction)
        self.counters.motions += 1
        lo0, hi0 = self._lo[i], self._hi[i]
        end = d * distance
        cand = self._candidates(np.minimum(lo0, lo0 + end), np.maximum(hi0, hi0 + end), i)
        blockers: dict[str, float] = {}
        checks = 0
        free = distance
        fcl = self._fcl
        q = np.array([1.0, 0.0, 0.0, 0.0])
        for j in cand:
            # interval of t where the moving box overlaps box j
            t0, t1 = 0.0, distance
            for k in range(3):
                a_lo, a_hi = self._lo[j][k] - hi0[k], self._hi[j][k] - lo0[k]  # need lo0+t d in ...
                if abs(d[k]) < 1e-15:
                    if a_lo > 0 or a_hi < 0:
                        t0, t1 = 1.0, 0.0
                        break
                    continue
                ta, tb = a_lo / d[k], a_hi / d[k]
                if ta > tb:
                    ta, tb = tb, ta
                t0, t1 = max(t0, ta), min(t1, tb)
            if t1 < t0:
                continue
            res = resolution or min(self._res[i], self._res[j])
            steps = max(1, int(math.ceil((t1 - t0) / res)))
            mvj, stj = self._pair_objects(i, j)
            # the assembled pose (t = 0) is tested once, by the caller; near-contact tests are the
            # costliest, so it is not repeated here
            for s in range(1 if t0 <= 0.0 else 0, steps + 1):
                t = t0 + (t1 - t0) * s / steps
                mvj.setTransform(fcl.Transform(q, d * t))
                checks += 1
                self.counters.pairs += 1
                self.counters.pair_vertices += self._nv[i] + self._nv[j]
                self.counters.pair_near += self.near_size(i, j)
                if fcl.collide(mvj, stj, self._req, fcl.CollisionResult()):
                    blockers[self.names[j]] = t
                    free = min(free, t)
                    break
        self.counters.checks += checks
        self.counters.invalid += len(blockers)
        self.counters.valid += checks - len(blockers)
        res = resolution or self._res[i]
        return Sweep(frozenset(blockers), max(0.0, free - res) if blockers else distance, checks, blockers)

    def overlapping_pairs(self) -> list[tuple[str, str]]:
        """Pairs of parts that overlap (deeper than the tolerance) in the assembled state, before any
        allowance."""
        fcl = self._fcl
        out = []
        for i, n in enumerate(self.names):
            lo, hi = self._lo[i], self._hi[i]
            mask = np.all(self._lo <= hi, axis=1) & np.all(self._hi >= lo, axis=1)
            mask[: i + 1] = False
            self._moving[i].setTransform(fcl.Transform())
            for j in np.nonzero(mask)[0]:
                if fcl.collide(self._moving[i], self._static[j], self._req, fcl.CollisionResult()):
                    out.append((n, self.names[j]))
        return out
