"""A second, independently written plan checker: exact Boolean intersections (manifold3d).

``sp check --oracle exact`` re-validates a plan with a method that shares nothing with the collision
world of :mod:`sp.world` (FCL over eroded meshes, bisection of motions at a resolution from the
parts' sizes): of sp it imports only :mod:`sp.errors`, its own overlap measures
:mod:`sp.oracle_measure` and its own mesher :mod:`sp.oracle_solids` (which imports only
:mod:`sp.errors` and :mod:`sp.model`). Everything that decides validity is
written here: the interpolation, the sampling density, the overlap measure, the contact rule, the
boundary and the bookkeeping of which parts are present.

Geometry
    Mesh parts (``.obj`` folders, manifests, ATA) are taken as :mod:`sp.formats` loaded them
    (repaired where not closed as stored: duplicate vertices merged, slivers dropped, holes filled,
    sheets touching along an edge kept apart) and made manifold3d solids here; one manifold3d still
    refuses is merged once more by its ``Mesh.merge``, and refused naming the part if that fails.
    CSG parts are meshed by the oracle's own mesher, :mod:`sp.oracle_solids` (manifold3d's
    primitives and operations, apart from :mod:`sp.mesh`): *nominal* meshes (no erosion; vertices
    on the true curves and surfaces, so material inscribed where convex, cavities circumscribed
    where simple; chords within ``tolerance / 8``). Nothing of :mod:`sp.mesh` is used: not its
    tessellation, not its erosion, not its contact rule.

Overlap measure
    At a pose, for the moving part ``A`` and a present part ``B``, the exact intersection
    ``I = A ∩ B`` of the two meshes is computed (manifold3d), split into its connected pieces, and
    each piece's *thickness* ``2 V / S`` (twice its volume over its surface area) taken; the
    overlap is the largest of them (0 when the meshes do not intersect or only touch). For the
    slab of two faces pressed into each other (area ``a``, depth ``h``) this is ``h`` up to the
    rim (``2ah / (2a + rim * h)``). The plan's rule, "overlap deeper than the tolerance", is the
    diameter ``2r`` of the largest ball inside ``I`` (a point deeper than ``tol / 2`` in both
    parts); for a convex piece ``V / S <= r <= 3 V / S`` (inner parallel bodies), so the thickness
    lies between ``2r / 3`` and ``2r``: a reported violation is a real one, and a chunky overlap
    shows at least a third of its depth. A curved contact pressed in (a crescent between a shaft
    and its bore) is thinner on average than at its deepest, so where the thickness lies between
    a quarter of the allowed overlap and the allowed overlap, the rule itself is applied: ``I``
    eroded by a polyhedron ``P`` that encloses a ball of half the allowed overlap (their
    Minkowski difference) is not empty where ``I`` holds a ball of the allowed diameter: a
    violation (one up to 8.5 % deeper may pass: :data:`sp.oracle_measure.BALL_REACH`).

Contact rule (the plan's)
    Touching is not interference: the overlap may not exceed the tolerance. Parts that overlap as
    assembled by ``d`` may keep that overlap, not deepen it: a pair may overlap by ``d`` plus the
    larger of the tolerance and ``ALLOWANCE_MARGIN * d`` (a faceted thread's overlap varies by that).

Interpolation (``plan-format.md``)
    Between two poses ``t`` moves linearly and ``q`` (``[w, x, y, z]``) by spherical linear
    interpolation on the shorter arc (``q`` and ``-q`` are the same rotation), both with the same
    parameter ``s`` in ``[0, 1]``; a point ``p`` of the assembled part is at ``R(q) p + t``.

Sampling
    A segment from pose ``a`` to ``b`` moves any point ``p`` of the part by at most
    ``|t_b - t_a| + theta * r`` (``theta`` the segment's rotation angle, ``r`` the largest distance
    of a vertex of the part's hull from the axis of that turn, which passes through the world
    origin about which ``R`` turns: ``R(s) = R(q_a) exp(s theta u)`` turns each point about the
    axis ``u``, fixed in the part's frame, and keeps its distance from it). The segment is cut
    into ``n = ceil(that / step)`` equal steps of ``s``, ``step = step_fraction * tolerance``
    (default 1/2): no point of the moving part travels more than ``step`` between two
    samples. A pose whose box (the part's box turned and moved) misses a present part's box is
    not intersected with it. Along a segment a part is walked past each present part with steps
    of ``step`` plus a lower bound of their gap (:func:`_walk`), or, for a pair that overlaps as
    assembled, plus up to half of its slack (``allowed`` less the overlap kept) where the two
    parts, each eroded by a polyhedron inscribed in a ball reaching into that slack, do not meet
    (:class:`sp.oracle_measure.Slack`): the largest ball inside grows in diameter no faster than
    the part moves.
    Where the parts eroded at the allowed diameter do not meet, no ball of it fits, and the ball
    test below is not asked. Every sample is judged; only
    work whose answer is known is skipped: the ball test (the Minkowski difference of ``I`` and
    ``P``, costly; asked at most poses of a turn in contact) is answered in two exact stages.
    (1) ``c + P`` inside ``I`` puts ``c + k v`` inside ``I`` for each vertex ``v`` of ``P`` (``k =
    0.97``; ``k v`` is in ``P``, convex about 0), so the difference lies in ``J``, the intersection
    of the copies ``I - k v``: an empty ``J`` answers no, as does one of less than half the volume
    of a ball of radius ``(1 - k) d / 2`` (``d`` the diameter: a real ``c`` puts all of ``c + (1 -
    k) P``, which holds that ball, into ``J``; round-off cannot hide it). (2) Else ``I`` is first
    clipped to ``J``'s box grown by ``P``'s circumradius and ``d / 10``: ``c`` lies in ``J``, so
    ``c + P`` in the clip, and the clip in ``I``: both differences are empty together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import PlanningError, SceneError
from .oracle_measure import BALL, Slack, ball_depth, box, measure, thickness
from .oracle_solids import part_solid

__all__ = ["OracleReport", "Overlap", "check_exact", "interpolate", "quat_rotation",
           "DEFAULT_STEP_FRACTION", "MAX_SAMPLES", "ALLOWANCE_MARGIN", "allowed_overlap"]

DEFAULT_STEP_FRACTION = 0.5  # largest motion of a point of the part between samples, / tolerance
MAX_SAMPLES = 2_000_000  # the most poses one plan is sampled at (a plan that needs more is reported)
ALLOWANCE_MARGIN = 0.25  # the plan's rule: an overlap d as assembled may deepen by max(tol, this * d)


def allowed_overlap(d: float, tol: float) -> float:
    return d + max(tol, ALLOWANCE_MARGIN * d)  # the plan's rule (module docstring, *Contact rule*)

_CHUNK = 24  # samples per chunk: a present part is clipped once per chunk to the box they sweep
_COARSE = 16  # every 16th sample of a segment is taken first, then the others


# ------------------------------------------------------------------------------- rotations, poses


def quat_rotation(q) -> np.ndarray:
    """The rotation matrix of a quaternion ``[w, x, y, z]`` (normalised here)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _arc(qa: np.ndarray, qb: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(qa, qb', theta)``: unit quaternions with ``qb'`` on the shorter arc from ``qa`` (``qb`` or
    ``-qb``) and ``theta`` the angle between them on the unit sphere (half the rotation angle)."""
    qa = qa / np.linalg.norm(qa)
    qb = qb / np.linalg.norm(qb)
    c = float(np.dot(qa, qb))
    if c < 0:
        qb, c = -qb, -c
    return qa, qb, math.acos(min(1.0, c))


def interpolate(a, b, s) -> np.ndarray:
    """Poses ``(len(s), 7)`` at parameters ``s`` between poses ``a`` and ``b`` (linear ``t``,
    shorter-arc slerp ``q``)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    s = np.atleast_1d(np.asarray(s, dtype=np.float64))[:, None]
    t = (1 - s) * a[:3] + s * b[:3]
    qa, qb, th = _arc(a[3:7], b[3:7])
    if th < 1e-9:
        q = (1 - s) * qa + s * qb
    else:
        q = (np.sin((1 - s) * th) * qa + np.sin(s * th) * qb) / math.sin(th)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.hstack([t, q])


def _rotation_angle(qa, qb) -> float:
    """The angle (radians) of the rotation that takes orientation ``qa`` to ``qb``."""
    return 2.0 * _arc(np.asarray(qa, float), np.asarray(qb, float))[2]


def _is_identity(p, length: float) -> bool:
    p = np.asarray(p, dtype=np.float64)
    return bool(np.all(np.abs(p[:3]) <= 1e-9 * length) and
                _rotation_angle(p[3:7], [1.0, 0, 0, 0]) < 1e-9)


# ------------------------------------------------------------------------------------- geometry


def _mf():
    import manifold3d
    return manifold3d


def _solid_of_mesh(mf, name: str, vertices, faces, source):
    """A manifold3d solid of a loaded (closed) mesh; merged once by manifold3d where it refuses."""
    mesh = mf.Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"),
                     tri_verts=np.array(faces, dtype=np.uint64, order="C"))
    man = mf.Manifold(mesh)
    if man.status() != mf.Error.NoError:
        mesh.merge()
        man = mf.Manifold(mesh)
    if man.status() != mf.Error.NoError:
        raise SceneError(f"the exact oracle cannot make a closed solid of the mesh "
                         f"({getattr(man.status(), 'name', man.status())})", path=source, entity=name)
    return man


def _solid_of_tree(part, tol: float):
    """The nominal (un-eroded) solid of a CSG part, chords within ``tol / 8``: the oracle's own
    mesher (:mod:`sp.oracle_solids`), not sp.mesh's."""
    return part_solid(part, tol / 8)


@dataclass
class _Body:
    name: str
    solid: object
    verts: np.ndarray     # (n, 3) vertices of the solid, assembled pose
    lo: np.ndarray
    hi: np.ndarray
    corners: np.ndarray   # (8, 3) corners of its box
    reach: float          # largest |p| over its vertices (the lever arm of a rotation about the origin)
    hull: np.ndarray      # (m, 3) vertices of its convex hull (the farthest from any line are among them)

    def lever(self, qa, qb) -> float:
        """The largest distance of a point of the part from the axis of the turn from ``qa`` to
        ``qb`` (through the part's origin, in its own frame): along the plan's interpolation
        (``R(s) = R(qa) exp(s theta u)``, ``u`` fixed in the part's frame) a point ``y`` moves
        by at most ``theta |ds|`` times its distance from that axis, which the rotation keeps. A
        distance from a line is convex, so the hull's vertices bound it."""
        qa, qb, th = _arc(np.asarray(qa, float), np.asarray(qb, float))
        w1, x1, y1, z1 = qa[0], -qa[1], -qa[2], -qa[3]  # conj(qa) * qb: the turn in the part's frame
        w2, x2, y2, z2 = qb
        u = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                      w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                      w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
        n = float(np.linalg.norm(u))
        if th < 1e-9 or n < 1e-12:
            return self.reach
        u /= n
        h = self.hull
        return float(min(self.reach, np.max(np.linalg.norm(h - np.outer(h @ u, u), axis=1))))


def _body(part, tol: float) -> _Body:
    mf = _mf()
    if part.mesh is not None:
        solid = _solid_of_mesh(mf, part.name, part.mesh.vertices, part.mesh.faces, part.mesh.source)
    else:
        solid = _solid_of_tree(part, tol)
    v = np.asarray(solid.to_mesh64().vert_properties, dtype=np.float64)[:, :3]
    if len(v) == 0:
        v = np.zeros((1, 3))
    lo, hi = v.min(axis=0), v.max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    hv = np.asarray(solid.hull().to_mesh64().vert_properties, dtype=np.float64)[:, :3]
    if len(hv) < 4:  # flat or empty: its own vertices
        hv = v
    return _Body(part.name, solid, v, lo, hi, corners, float(np.max(np.linalg.norm(v, axis=1))), hv)


def _matrix34(pose) -> np.ndarray:
    M = np.zeros((3, 4))
    M[:, :3] = quat_rotation(pose[3:7])
    M[:, 3] = pose[:3]
    return M


class _Sweep:
    """The volume a closed solid sweeps when translated by ``d``: the solid and the prisms that its
    faces facing ``d`` sweep (a point ``y + l d`` of the sweep either lies in the solid or on the
    prism of the face where the ray from ``y`` along ``d`` left it). Built per present part from
    the prisms whose boxes meet that part's box (the others cannot reach it)."""

    MAX_PRISMS = 4000
    """More prisms than this near one part: the segment is sampled instead (the union is slow)."""

    def __init__(self, mf, solid, d: np.ndarray):
        self.mf, self.solid, self.d = mf, solid, d
        m = solid.to_mesh64()
        v = np.asarray(m.vert_properties, dtype=np.float64)[:, :3]
        f = np.asarray(m.tri_verts, dtype=np.int64)
        tri = v[f] if len(f) else np.zeros((0, 3, 3))
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        front = (nrm @ d) > 1e-9 * np.linalg.norm(nrm, axis=1) * float(np.linalg.norm(d))
        self.tri = tri[front]
        both = np.concatenate([self.tri, self.tri + d], axis=1)
        self.lo, self.hi = both.min(axis=1), both.max(axis=1)
        self.box_lo = np.minimum(v.min(axis=0), v.min(axis=0) + d) if len(v) else np.zeros(3)
        self.box_hi = np.maximum(v.max(axis=0), v.max(axis=0) + d) if len(v) else np.zeros(3)

    def misses(self, lo, hi) -> bool:
        return bool(np.any(self.box_lo > hi) or np.any(self.box_hi < lo))

    def near(self, lo, hi):
        """The sweep's part that can meet the box ``lo..hi``, or None where it has too many prisms."""
        sel = ~(np.any(self.lo > hi, axis=1) | np.any(self.hi < lo, axis=1))
        if int(sel.sum()) > self.MAX_PRISMS:
            return None
        prisms = [self.mf.Manifold.hull_points(np.vstack([t, t + self.d])) for t in self.tri[sel]]
        return self.mf.Manifold.batch_boolean([self.solid] + prisms, self.mf.OpType.Add)


def _walk(mf, A: _Body, B: _Body, a, b, travel: float, step: float, allowed: float, search: float,
          slack: Slack | None = None):
    """Walk part ``A`` from pose ``a`` to ``b`` past the present part ``B``: from each sampled pose
    to the next, no point of ``A`` moves more than ``step`` plus a lower bound of their gap there
    (the distance of their boxes, or manifold3d's ``min_gap`` where the solids do not intersect,
    up to ``search``), or, where they intersect as a pair that overlaps as assembled, plus the
    clearance that ``slack`` (:class:`Slack`) finds below the allowed overlap. A point of ``A`` at
    least ``g`` from ``B`` moved by at most ``g + step`` lies at most ``step`` inside ``B``, and the
    largest ball inside their intersection grows in diameter by at most the motion: no pose between two samples holds
    a deeper overlap than a uniform sampling at ``step`` allows. Returns ``(poses, intersections,
    [(s, pose, overlap)])``, every measured overlap, stopping at the first above ``allowed``."""
    s = 0.0
    poses = inter = 0
    found = []
    clip = Bc = None
    last_gap, since = search, 0
    while True:
        pose = interpolate(a, b, [s])[0]
        poses += 1
        R = quat_rotation(pose[3:7])
        cs = A.corners @ R.T + pose[:3]
        gap_box = float(np.linalg.norm(np.maximum(0.0, np.maximum(B.lo - cs.max(axis=0), cs.min(axis=0) - B.hi))))
        if gap_box > 0:
            gap = gap_box
        else:
            inter += 1
            plo, phi = cs.min(axis=0), cs.max(axis=0)
            if clip is None or np.any(plo - search < clip[0]) or np.any(phi + search > clip[1]):
                # B clipped to a window about A's box: exact for the intersection, and for gaps up
                # to `search` (what the window leaves out is farther than that from A)
                clip = (plo - 2 * search, phi + 2 * search)
                Bc = B.solid ^ box(clip[0], clip[1], mf)
            M = _matrix34(pose)
            moved = A.solid.transform(M)
            both = moved ^ Bc
            if both.is_empty() or not both.volume() > 0:
                # a gap query costs several intersections: asked where the last one paid (a gap
                # of 16 steps or more), else every 16th pose
                if Bc.is_empty():
                    gap = search
                elif last_gap >= 16 * step or since >= 16:
                    gap = last_gap = float(moved.min_gap(Bc, search))
                    since = 0
                else:
                    gap = 0.0
                    since += 1
            else:
                d, gap = _judge(mf, both, allowed, slack, M)
                found.append((s, pose, d))
                if d > allowed:
                    return poses, inter, found
        if s >= 1.0:
            return poses, inter, found
        s = min(1.0, s + (gap + step) / travel) if travel > 0 else 1.0




def _judge(mf, inter, allowed: float, slack: Slack | None, M) -> tuple[float, float]:
    """The overlap of an intersection at the pose ``M`` and the clearance left there: by the
    pair's :class:`Slack` where it overlaps as assembled, else :func:`measure` (no clearance)."""
    if slack is not None:
        return slack.judge(inter, M)
    return measure(mf, inter, allowed), 0.0

# --------------------------------------------------------------------------------------- report


@dataclass(frozen=True)
class Overlap:
    """The deepest overlap of one moving part with one present part along one step."""

    step: int
    """1-based step number."""
    part: str
    other: str
    segment: int
    """1-based segment of the step's path."""
    s: float
    """Parameter along the segment (0 its first pose, 1 its last)."""
    pose: tuple[float, ...]
    measured: float
    allowed: float

    @property
    def ok(self) -> bool:
        return self.measured <= self.allowed

    def line(self) -> str:
        return (f"step {self.step}: {self.part} overlaps {self.other} by {self.measured:.4g} "
                f"(allowed {self.allowed:.4g}) at segment {self.segment}, s={self.s:.4f}, pose "
                f"[{', '.join(f'{x:.6g}' for x in self.pose)}]")


@dataclass(frozen=True)
class OracleReport:
    """What :func:`check_exact` found: ``ok`` when every step holds; one line per problem."""

    ok: bool
    problems: tuple[str, ...]
    tolerance: float
    step: float
    """Largest motion of any point of a moving part between two samples (model units)."""
    step_fraction: float
    """``step`` over the tolerance."""
    poses: int
    """Poses sampled (each moving part at each sample)."""
    intersections: int
    """Exact Boolean intersections computed (pairs whose boxes met)."""
    swept: int
    """Pairs (moving part, present part) of translated segments decided by the volume the part
    sweeps: not sampled where the sweep misses the present part."""
    assembled: dict = field(default_factory=dict)
    """Pairs that overlap as assembled: ``(a, b) -> overlap``."""
    worst: tuple[Overlap, ...] = ()
    """For every (step, moving part, present part) whose boxes met: the deepest overlap found."""

    def __bool__(self) -> bool:
        return self.ok

    def summary(self) -> str:
        return (f"{self.poses} poses sampled, {self.swept} translations swept past a part, {self.intersections} "
                f"exact intersections; step {self.step:.4g} "
                f"({self.step_fraction:g} of the tolerance {self.tolerance:.4g})")


# ---------------------------------------------------------------------------------------- check


def check_exact(assembly, plan, *, tolerance: float | None = None,
                step_fraction: float = DEFAULT_STEP_FRACTION, max_samples: int = MAX_SAMPLES,
                progress=None) -> OracleReport:
    """Re-check ``plan`` (an :class:`sp.plan.Plan`) against ``assembly`` by exact intersections.

    Checked: every step names known parts, present when removed and absent when inserted; removal
    paths start at the assembled pose and end with the part's box off the plan's boundary
    (insertions the reverse); the boundary encloses the model; the operation handles every part
    (a disassembly removes each once, an assembly inserts each once, a repair takes out its target
    and puts everything back in reverse order); and at every sampled pose of every path the moving
    part overlaps no present part by more than the contact rule allows (see the module's
    docstring). Robot joints are not checked here (``sp check --oracle world`` does).
    """
    mf = _mf()
    if tolerance is not None:
        try:
            tol = float(tolerance)
        except (TypeError, ValueError):
            tol = math.nan
        if not (math.isfinite(tol) and tol > 0):
            raise PlanningError(f"exact check: the tolerance must be a positive number, not {tolerance!r}")
    else:
        tol = float(plan.tolerance)
    if not (math.isfinite(step_fraction) and step_fraction > 0):
        raise PlanningError(f"exact check: the step fraction must be a positive number, not {step_fraction!r}")
    problems: list[str] = []
    prob = problems.append

    # the model's size from the parts' own vertices (CSG: the nominal mesh, within tol/8 of the solid)
    names = list(assembly.names)
    # a first body pass needs the tolerance (chords); the cap needs the size: CSG parts are
    # meshed with the plan's tolerance first and again only if the cap applies
    bodies = {p.name: _body(p, tol) for p in assembly.parts}
    lo = np.min([b.lo for b in bodies.values()], axis=0)
    hi = np.max([b.hi for b in bodies.values()], axis=0)
    diag = float(np.linalg.norm(hi - lo))
    if tolerance is None and tol > 1e-2 * diag:
        prob(f"the plan's tolerance {tol:.4g} is more than 1/100 of the model's size ({diag:.4g}); "
             f"checked with {1e-2 * diag:.4g}")
        tol = 1e-2 * diag
        bodies = {p.name: _body(p, tol) for p in assembly.parts}
    step = step_fraction * tol
    chord = tol / 8  # CSG meshes lie within this of the true solid

    # the boundary must enclose the model
    blo, bhi = np.asarray(plan.boundary.lo, float), np.asarray(plan.boundary.hi, float)
    if np.any(blo > lo + chord + 1e-9 * diag) or np.any(bhi < hi - chord - 1e-9 * diag):
        prob("boundary does not enclose the assembled model")

    # pairs that overlap as assembled, and the overlap they may keep
    assembled: dict[tuple[str, str], float] = {}
    n_inter = 0
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            A, B = bodies[a], bodies[b]
            if np.any(A.lo > B.hi) or np.any(B.lo > A.hi):
                continue
            n_inter += 1
            inter = A.solid ^ B.solid
            d = thickness(mf, inter)
            if d > 1e-6 * tol:  # less is round-off where faces touch
                # measured with the rule the poses are judged by (the largest ball it holds): the
                # thickness alone understates a chunky overlap up to 3 times, and the assembled
                # pose would then break its own allowance
                d = max(d, ball_depth(mf, inter, d))
                assembled[(a, b)] = assembled[(b, a)] = d

    allowed = lambda a, b: allowed_overlap(assembled.get((a, b), 0.0), tol)  # noqa: E731
    slacks: dict[tuple[str, str], Slack] = {}
    eroded: dict = {}  # the parts' erosions, shared by their pairs

    def slack_of(a: str, b: str) -> Slack | None:
        """The room left to a pair that overlaps as assembled (its erosions built when first asked)."""
        if (a, b) not in assembled:
            return None
        if (a, b) not in slacks:
            slacks[(a, b)] = Slack(mf, bodies[a].solid, bodies[b].solid, allowed(a, b), assembled[(a, b)], eroded)
        return slacks[(a, b)]

    # who is present
    op = plan.operation
    if op == "assembly":
        present = {p for u in plan.unresolved for p in u.parts if p in bodies}
    else:
        present = set(names)
    removed: dict[str, int] = {}
    inserted: dict[str, int] = {}
    worst: list[Overlap] = []
    n_poses = 0
    n_swept = 0
    # a translated segment is passed whole when the volume its part sweeps meets a present part in
    # less than a ball a tenth of the tolerance across: no pose of it can then hold an overlap
    # that contains a ball of the tolerance (the plan's rule), nor a convex one thicker than that
    tiny = math.pi / 6 * (tol / 10) ** 3
    budget = int(max_samples)

    for k, s in enumerate(plan.steps, 1):
        parts = list(s.parts)
        where = f"step {k} ({', '.join(parts)} {s.action})"
        unknown = [p for p in parts if p not in bodies]
        if unknown:
            prob(f"{where}: unknown part {', '.join(unknown)}")
            continue
        if len(set(parts)) != len(parts):
            prob(f"{where}: names a part twice")
            continue
        if op == "disassembly" and s.action != "remove":
            prob(f"{where}: a disassembly only removes parts")
        if op == "assembly" and s.action != "insert":
            prob(f"{where}: an assembly only inserts parts")
        path = np.asarray(s.path, dtype=np.float64)
        size = max(diag, float(np.max(np.abs(np.r_[lo, hi]))))
        if not np.all(np.isfinite(path)) or float(np.max(np.abs(path[:, :3]))) > 1e6 * size:
            prob(f"{where}: a pose of its path is not finite or lies more than 1e6 times the model's "
                 "size away; not checked")
            continue
        if s.action == "remove":
            gone = [p for p in parts if p not in present]
            if gone:
                prob(f"{where}: {', '.join(gone)} is not in the assembly at this point")
                continue
            if not _is_identity(path[0], diag):
                prob(f"{where}: the path does not start at the assembled pose")
            for p in parts:
                removed[p] = removed.get(p, 0) + 1
            far = path[-1]
        else:
            there = [p for p in parts if p in present]
            if there:
                prob(f"{where}: {', '.join(there)} is already in the assembly")
                continue
            if not _is_identity(path[-1], diag):
                prob(f"{where}: the path does not end at the assembled pose")
            for p in parts:
                inserted[p] = inserted.get(p, 0) + 1
            far = path[0]
        # the far end: the part's box (of its vertices, moved) must not overlap the boundary
        R, t = quat_rotation(far[3:7]), far[:3]
        for p in parts:
            v = bodies[p].verts @ R.T + t
            plo, phi = v.min(axis=0) - chord, v.max(axis=0) + chord
            if not (np.any(plo > bhi) or np.any(phi < blo)):
                prob(f"{where}: the path's far end leaves {p} inside the boundary")

        others = sorted(present - set(parts))
        # samples: no point of any moving part moves more than `step` between two of them
        segs = []
        need = 0
        for j in range(len(path) - 1):
            a, b = path[j], path[j + 1]
            # a point moves at most the translation plus the angle times its distance from the axis
            lever = max(bodies[p].lever(a[3:7], b[3:7]) for p in parts)
            travel = float(np.linalg.norm(b[:3] - a[:3])) + _rotation_angle(a[3:7], b[3:7]) * lever
            n = max(1, int(math.ceil(travel / step)))
            segs.append((j, a, b, n))
            need += n + 1
        if need * len(parts) > budget:
            prob(f"{where}: its path needs {need} samples at step {step:.4g} (more than the "
                 f"{budget} left of {max_samples}); not checked")
            continue
        budget -= need * len(parts)
        best: dict[tuple[str, str], Overlap] = {}
        bad: dict[tuple[str, str], Overlap] = {}
        work = []
        for j, a, b, n in segs:
            # a translation: one exact intersection with the volume the part sweeps decides the
            # pairs that it cannot overlap anywhere along the segment
            todo = {p: list(others) for p in parts}
            if others and _rotation_angle(a[3:7], b[3:7]) < 1e-12 and np.any(a[:3] != b[:3]):
                for p in parts:
                    A = bodies[p]
                    # the same volume from either end: the end whose leading faces are fewer
                    sw = _Sweep(mf, A.solid.transform(_matrix34(a)), b[:3] - a[:3])
                    back = _Sweep(mf, A.solid.transform(_matrix34(b)), a[:3] - b[:3])
                    if len(back.tri) < len(sw.tri):
                        sw = back
                    keep = []
                    for o in todo[p]:
                        B = bodies[o]
                        if sw.misses(B.lo, B.hi):
                            continue
                        near = sw.near(B.lo - tol, B.hi + tol)
                        if near is not None:
                            n_swept += 1
                            n_inter += 1
                            if (near ^ B.solid).volume() < tiny:
                                continue
                        keep.append(o)
                    todo[p] = keep
            if any(todo.values()):
                work.append((j, a, b, n, todo))
        # first every 16th pose of the uniform samples of every segment (a bad path shows early),
        # then a walk along each segment for the pairs that have not failed
        for j, a, b, n, todo in work:
            order = np.arange(0, n + 1, _COARSE)
            for c0 in range(0, len(order), _CHUNK):
                sv = order[c0:c0 + _CHUNK] / n
                poses = interpolate(a, b, sv)
                for p in parts:
                    todo[p] = [o for o in todo[p] if (p, o) not in bad]
                    if not todo[p]:
                        continue
                    A = bodies[p]
                    n_poses += len(poses)
                    # the box of the part at each pose: its box's corners turned and moved
                    Rs = np.stack([quat_rotation(q) for q in poses[:, 3:7]])
                    cs = np.einsum("kij,cj->kci", Rs, A.corners) + poses[:, None, :3]
                    plo, phi = cs.min(axis=1), cs.max(axis=1)
                    for o in todo[p]:
                        B = bodies[o]
                        meet = ~(np.any(plo > B.hi, axis=1) | np.any(phi < B.lo, axis=1))
                        if not meet.any():
                            continue
                        # B clipped to the chunk's box (exact: every pose of A lies inside it)
                        pad = 1e-6 * diag + tol
                        clo = np.maximum(plo[meet].min(axis=0) - pad, B.lo - pad)
                        chi = np.minimum(phi[meet].max(axis=0) + pad, B.hi + pad)
                        Bc = B.solid ^ box(clo, chi, mf)
                        if Bc.is_empty():
                            continue
                        key = (p, o)
                        for idx in np.nonzero(meet)[0]:
                            n_inter += 1
                            M = _matrix34(poses[idx])
                            d, _ = _judge(mf, A.solid.transform(M) ^ Bc, allowed(p, o), slack_of(p, o), M)
                            ov = Overlap(k, p, o, j + 1, float(sv[idx]), tuple(float(x) for x in poses[idx]),
                                         d, allowed(p, o))
                            if key not in best or d > best[key].measured:
                                best[key] = ov
                            if d > ov.allowed:
                                bad[key] = ov  # the first violation found: enough to fail the pair
                                break
                if progress is not None:
                    progress(k, j + 1, n_poses)
        for j, a, b, n, todo in work:
            travel = n * step  # at least the segment's displacement bound (n = ceil(bound / step))
            for p in parts:
                for o in todo[p]:
                    if (p, o) in bad:
                        continue
                    poses_walked, inter_walked, found = _walk(mf, bodies[p], bodies[o], a, b, travel, step,
                                                              allowed(p, o), 16 * tol, slack_of(p, o))
                    n_poses += poses_walked
                    n_inter += inter_walked
                    key = (p, o)
                    for s_, pose_, d_ in found:
                        ov = Overlap(k, p, o, j + 1, s_, tuple(float(x) for x in pose_), d_, allowed(p, o))
                        if key not in best or d_ > best[key].measured:
                            best[key] = ov
                        if d_ > ov.allowed:
                            bad[key] = ov
            if progress is not None:
                progress(k, j + 1, n_poses)
        worst.extend(best.values())
        for key in sorted(bad):
            w = best[key]
            by = (f"in a region that holds a ball of the {w.allowed:.4g} allowed"
                  if w.measured == w.allowed * BALL else f"by {w.measured:.4g}, more than the {w.allowed:.4g} allowed")
            prob(f"{where}: {key[0]} overlaps {key[1]} {by}, at segment {w.segment} s={w.s:.4f}, pose "
                 f"[{', '.join(f'{x:.6g}' for x in w.pose)}]")
        if s.action == "remove":
            present -= set(parts)
        else:
            present |= set(parts)

    # bookkeeping
    for what, counts in (("removed", removed), ("inserted", inserted)):
        twice = sorted(p for p, c in counts.items() if c > 1)
        if twice:
            prob(f"{what} twice: {', '.join(twice)}")
    unresolved = {p for u in plan.unresolved for p in u.parts}
    allnames = set(names)
    if op in ("disassembly", "assembly"):
        done = removed if op == "disassembly" else inserted
        verb = "removed" if op == "disassembly" else "inserted"
        missing = sorted(allnames - set(done) - unresolved)
        if missing:
            prob(f"not {verb} and not reported unresolved: {', '.join(missing)}")
        if plan.complete and (unresolved or set(done) != allnames):
            prob(f"plan says complete but not every part was {verb}")
    else:
        targets = plan.target if isinstance(plan.target, tuple) else (plan.target,)
        targets = [x for x in targets if x is not None]
        if not targets:
            prob("a repair plan needs a target")
        for x in targets:
            if x not in allnames:
                prob(f"repair target {x} is not a part")
            elif plan.complete and x not in removed:
                prob(f"repair target {x} is never removed")
        if plan.complete:
            if allnames - present:
                prob(f"repair leaves parts out of the assembly: {', '.join(sorted(allnames - present))}")
            rem = [tuple(s.parts) for s in plan.steps if s.action == "remove"]
            ins = [tuple(s.parts) for s in plan.steps if s.action == "insert"]
            if ins != rem[::-1]:
                prob("repair does not put the parts back in the reverse order of removal")
            acts = [s.action for s in plan.steps]
            if "insert" in acts and "remove" in acts[acts.index("insert"):]:
                prob("repair removes a part after it started putting parts back")

    pairs = {(a, b): d for (a, b), d in assembled.items() if a < b}
    return OracleReport(not problems, tuple(problems), tol, step, step_fraction, n_poses, n_inter,
                        n_swept, pairs, tuple(worst))


# ------------------------------------------------------------------------------ for comparisons


def present_before(plan, names, k: int) -> set[str]:
    """The parts present just before step ``k`` (1-based) of ``plan``, by the plan's own account."""
    present = ({p for u in plan.unresolved for p in u.parts if p in names} if plan.operation == "assembly"
               else set(names))
    for s in plan.steps[:k - 1]:
        if s.action == "remove":
            present -= set(s.parts)
        else:
            present |= set(s.parts)
    return present


def overlaps_at(assembly, part: str, others, pose, tolerance: float) -> dict[str, float]:
    """The overlap measure (see the module's docstring) of ``part`` at ``pose`` with each of
    ``others`` at the assembled pose: ``{other: measure}``, 0 where the boxes do not meet."""
    mf = _mf()
    A = _body(assembly.part(part), tolerance)
    M = _matrix34(np.asarray(pose, dtype=np.float64))
    moved = A.solid.transform(M)
    out = {}
    for o in others:
        B = _body(assembly.part(o), tolerance)
        out[o] = thickness(mf, moved ^ B.solid)
    return out


def step_of(line: str) -> int | None:
    """The step number a problem line is about (``"step 3 (...): ..."``), or None."""
    import re
    mt = re.match(r"step (\d+)\b", line)
    return int(mt.group(1)) if mt else None


@dataclass(frozen=True)
class Disagreement:
    """A step (or the plan as a whole: ``step`` None) that one oracle passes and the other fails."""

    step: int | None
    world: tuple[str, ...]
    exact: tuple[str, ...]
    deepest: tuple[Overlap, ...]
    """The exact oracle's deepest overlap of each pair on that step."""


def compare(world_problems, exact_report: OracleReport) -> list[Disagreement]:
    """Where the world oracle's problem lines and the exact oracle's report disagree, step by step
    (lines that name no step are compared as a whole: one fails the plan, the other not)."""
    def by_step(lines):
        out: dict = {}
        for ln in lines:
            out.setdefault(step_of(ln), []).append(ln)
        return out
    w, e = by_step(world_problems), by_step(exact_report.problems)
    out = []
    for k in sorted(set(w) | set(e), key=lambda x: -1 if x is None else x):
        if bool(w.get(k)) != bool(e.get(k)):
            deep = tuple(sorted((o for o in exact_report.worst if o.step == k), key=lambda o: -o.measured))
            out.append(Disagreement(k, tuple(w.get(k, ())), tuple(e.get(k, ())), deep))
    return out
