"""The seed's four heuristics, each usable on its own: principal axes, envelopes, visibility, and
previous experience.

- **Principal axes** (:func:`principal_axes`, :func:`approach_directions`): significant directions
  of each part, and the approach direction that the most parts share.
- **Envelopes** (:func:`envelopes`): axis-aligned boxes by the seed's rules, optionally in the frame
  of an approach direction (the seed rotates the model so that the approach is the front).
- **Visibility** (:func:`visibility`): the seed's envelope algorithm (frontmost first, a partly
  hidden face split into rectangles), and :func:`visibility_rays` on the real meshes by ray casting.
- **Previous experience** (:class:`Experience`): the blockers of every failed try, so that a part
  is retried only after one of its blockers has left.

The fastening rule (:func:`fastenings`, :func:`fastened`) is not a heuristic but a physical
constraint (threads, clamping), so it is exact: a fastener holds the parts its shank passes into,
never a cover over its head. :func:`fastening_cycles` finds the deadlocks between that constraint
and the blocking geometry, for the report.

Nothing here moves parts or knows a planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import geometry as g
from . import model as m

__all__ = ["principal_axes", "approach_directions", "envelopes", "Visible", "visibility",
           "visibility_rays", "primitive_envelopes", "VisibilityIndex", "Experience", "fastened", "filled", "fastenings", "Fastening",
           "fastener_shank", "fastening_cycles", "describe_cycle", "Failure", "direction_key", "envelope_blockers"]


def principal_axes(part: m.Part) -> list[np.ndarray]:
    """A part's principal axes, best first (see :func:`sp.geometry.principal_axes`)."""
    return g.principal_axes(part)


def direction_key(d, digits: int = 6) -> tuple[float, float, float]:
    """A hashable key for a direction (rounded unit vector)."""
    u = g.unit(d)
    return tuple(float(round(x, digits)) + 0.0 for x in u)


# -------------------------------------------------------------------------------------- envelopes


def _frame(direction) -> np.ndarray:
    """Rows (u, v, d): a right-handed frame whose third axis is the approach direction."""
    u, v, d = g.plane_frame(direction)
    return np.stack([u, v, d])


def envelopes(assembly: m.Assembly, direction=None, names=None) -> dict[str, g.Box]:
    """Each part's envelope by the seed's rules. With ``direction``, in the rotated frame whose
    z axis is the approach direction (the seed's "rotate so the chosen direction is the front"):
    the box's ``hi[2]`` is then how far forward the part reaches."""
    out = {}
    R = None if direction is None else _frame(direction)
    for p in assembly.parts:
        if names is not None and p.name not in names:
            continue
        if R is None:
            out[p.name] = g.part_envelope(p)
        elif p.solid is not None:
            T = np.eye(4)
            T[:3, :3] = R
            out[p.name] = g.envelope(g.transformed(p.solid, T))
        else:
            out[p.name] = g.Box.of_points(np.asarray(p.mesh.vertices) @ R.T)
    return out


def envelope_blockers(boxes: dict[str, g.Box], part: str, direction, present=None, tol: float = 0.0
                      ) -> set[str]:
    """The seed's first interference check: parts whose envelopes meet the envelope of ``part``
    swept along ``direction`` (a world-frame unit vector) to infinity."""
    d = g.unit(direction)
    b = boxes[part]
    far = 1e6 * max(b.diagonal, 1.0)
    swept = b.union(b.moved(d * far))
    out = set()
    for n, o in boxes.items():
        if n == part or (present is not None and n not in present):
            continue
        if swept.overlaps(o, tol) and not _behind(b, o, d, tol):
            out.add(n)
    return out


def _behind(b: g.Box, o: g.Box, d, tol) -> bool:
    """Whether box ``o`` lies entirely behind box ``b`` along ``d`` (so the sweep cannot meet it)."""
    lo_b = float(np.min([np.dot(d, c) for c in _corners(b)]))
    hi_o = float(np.max([np.dot(d, c) for c in _corners(o)]))
    return hi_o <= lo_b + tol


def _corners(b: g.Box):
    return [np.array([x, y, z]) for x in (b.lo[0], b.hi[0]) for y in (b.lo[1], b.hi[1])
            for z in (b.lo[2], b.hi[2])]


# ------------------------------------------------------------------------------- principal axes


@dataclass(frozen=True)
class ApproachScore:
    direction: np.ndarray
    axis_score: float
    """Sum over parts of 1/(rank+1) for the parts that have this line as a principal axis."""
    visible: int
    """Parts visible from this side (the seed's visibility on envelopes)."""


def approach_directions(assembly: m.Assembly, present=None, axes: dict | None = None,
                        vis=None, top: int = 8) -> list[ApproachScore]:
    """Candidate approach directions, best first: the line shared by the most principal axes (a
    part's first axis counts 1, its second 1/2, ...), then the side from which more parts are
    visible (the seed: "the top of the model will be a promising face").

    Visibility is counted for the ``top`` best lines only (the others get ``visible = -1``);
    ``vis(direction)`` may supply a cached :class:`VisibilityIndex`."""
    names = [p.name for p in assembly.parts if present is None or p.name in present]
    axes = axes or {}
    lines: list[list] = []  # [unit line, score]
    for p in assembly.parts:
        if p.name not in names:
            continue
        ax = axes.get(p.name) or principal_axes(p)
        for rank, a in enumerate(ax):
            for ln in lines:
                if abs(float(np.dot(ln[0], a))) > 1 - 1e-9:
                    ln[1] += 1.0 / (rank + 1)
                    break
            else:
                lines.append([np.asarray(a, dtype=np.float64), 1.0 / (rank + 1)])
    lines.sort(key=lambda ln: -ln[1])
    mask = np.array([n in names for n in assembly.names], dtype=bool)
    out = []
    for k, (ln, score) in enumerate(lines):
        for sgn in (1.0, -1.0):
            d = sgn * ln + 0.0
            if k < top:
                idx = vis(d) if vis is not None else VisibilityIndex(assembly, d)
                seen = sum(1 for r in idx.order(mask) if r.visible)
            else:
                seen = -1
            out.append(ApproachScore(d, score, seen))
    out.sort(key=lambda s: (-round(s.axis_score, 9), -s.visible, -float(np.sum(s.direction))))
    return out


def filled(node):
    """The tree with every cavity left out (each ``difference(a, b)`` replaced by ``a``): the part
    with its holes and pockets filled (iterative)."""
    memo: dict[int, object] = {}
    stack = [(node, False)]
    while stack:
        n, done = stack.pop()
        if id(n) in memo:
            continue
        if isinstance(n, m.Difference):
            if not done:
                stack.append((n, True))
                stack.append((n.a, False))
            else:
                memo[id(n)] = memo[id(n.a)]
        elif isinstance(n, (m.Union, m.Intersection)):
            if not done:
                stack.append((n, True))
                stack.append((n.b, False))
                stack.append((n.a, False))
            else:
                memo[id(n)] = type(n)(memo[id(n.a)], memo[id(n.b)])
        else:
            memo[id(n)] = n
    return memo[id(node)]


@dataclass(frozen=True)
class Fastening:
    """What one fastener holds, from the geometry (see :func:`fastenings`)."""

    fastener: str
    held: tuple[str, ...]
    """The parts that cannot leave while the fastener is in place, in the assembly's order: every
    part whose solid (holes filled) the *shank* passes into. That is the part it threads into and
    the parts clamped between its head and that part (a plate with a clearance hole, a
    counterbored plate whose counterbore takes the head)."""
    threaded: str | None
    """The held part the shank reaches deepest into, toward the tip: the part it threads into
    (a blind hole's part, a nut). None for a fastener without a head (a pin or a stud: both ends
    alike) or one that holds nothing."""
    covers: tuple[str, ...]
    """Parts whose solid (holes filled) shares volume with the *head* but not with the shank: a
    cover whose pocket is over the head. They are not held: nothing threads them, and they leave
    along the head's side like any part that lies over it."""
    tip: tuple[float, float, float] | None
    """The unit direction from the head toward the tip (the way the fastener goes in), or None
    without a head."""
    head_plane: float | None
    """Where the head ends: the shank is the fastener's points ``x`` with ``dot(tip, x) >=
    head_plane``."""


def _axial_profile(fm, axis: np.ndarray, max_levels: int = 256):
    """The fastener's cross-sections along ``axis``: ``(levels, areas, area_at)``, ``areas`` one per
    interval between consecutive levels (the distinct heights of its vertices along the axis, at
    the interval's middle) and ``area_at(h)`` the area at height ``h``."""
    x, y, n = g.plane_frame(axis)
    R = np.stack([x, y, n])
    M = np.zeros((3, 4))
    M[:, :3] = R
    fz = fm.transform(M)
    z = np.asarray(fz.to_mesh().vert_properties, dtype=np.float64)[:, 2]
    lo, hi = float(z.min()), float(z.max())
    span = hi - lo
    if not span > 0:
        return None, None, None
    tol = 1e-7 * max(span, 1.0)
    zs = np.sort(z)
    keep = np.concatenate([[True], np.diff(zs) > tol])
    levels = zs[keep]
    if len(levels) > max_levels + 1:
        levels = np.linspace(lo, hi, max_levels + 1)

    def area_at(h: float) -> float:
        return float(fz.slice(float(h)).area())

    mids = 0.5 * (levels[:-1] + levels[1:])
    return levels, np.array([area_at(h) for h in mids]), area_at


def fastener_shank(fm, axis) -> tuple[np.ndarray, float] | None:
    """``(tip, head_plane)`` of a headed fastener's manifold ``fm`` along ``axis`` (a principal
    axis), or None when it has no head along that axis (a pin, a stud, or not its axis).

    The head is the wider end: the run of cross-sections, from that end, whose area is above the
    mean of the two end sections' areas (so a flange or a washer face under the head belongs to it,
    and a reduced tip does not move it). The rest, the shank, must be prismatic along the axis (each
    stretch between two vertex heights has the same cross-section at a quarter and at three
    quarters of it), as a shank of extrusions or cylinders along the axis is and a part sliced
    across its axis is not. ``tip`` is the unit direction from the head toward the other end; the
    shank is the part of the fastener beyond ``head_plane`` along ``tip``."""
    axis = g.unit(axis)
    levels, areas, area_at = _axial_profile(fm, axis)
    if levels is None or len(areas) < 2:
        return None
    a_lo, a_hi = float(areas[0]), float(areas[-1])
    if abs(a_lo - a_hi) <= 0.05 * max(a_lo, a_hi):
        return None
    tau = 0.5 * (a_lo + a_hi)
    if a_hi > a_lo:  # the head is at the top (+axis): walk down from it
        k = len(areas) - 1
        while k > 0 and areas[k] > tau:
            k -= 1
        shank = range(0, k + 1)
        z_head = float(levels[k + 1])
        tip, plane = -axis + 0.0, -z_head
    else:
        k = 0
        while k < len(areas) - 1 and areas[k] > tau:
            k += 1
        shank = range(k, len(areas))
        z_head = float(levels[k])
        tip, plane = axis + 0.0, z_head
    if any(areas[i] > tau for i in shank):
        return None  # wider again beyond the head: not a head and a shank
    for i in shank:
        z0, z1 = float(levels[i]), float(levels[i + 1])
        q1, q3 = area_at(0.75 * z0 + 0.25 * z1), area_at(0.25 * z0 + 0.75 * z1)
        if abs(q1 - q3) > 0.02 * max(q1, q3, 1e-300):
            return None
    return tip, plane


def fastenings(assembly: m.Assembly, fasteners=None, rel: float = 1e-3) -> dict[str, Fastening]:
    """Part attributes as knowledge (the seed's future work): for each fastener (a part with the
    ``fastener`` attribute, or the names in ``fasteners``), what it holds (:class:`Fastening`).

    The rule is a physical constraint (threads and clamping), so it is exact: a fastener holds the
    parts its *shank* passes into, where a part counts when its solid with the holes filled shares
    more than ``rel`` of the fastener's volume with the shank. The shank is the fastener beyond its
    head (:func:`fastener_shank`) along the first of its three best principal axes along which one
    end is wider; a fastener with no wider end (a pin, a stud) is all shank. So a bolt holds the
    part it threads into and the plates it clamps (clearance holes, counterbores), but not a cover
    whose pocket holds its head, and not a part that its head or tip merely touches. Threads are not modelled; the attribute says they are there. Mesh parts
    (fasteners or held parts) are skipped."""
    from .mesh import part_manifold
    if fasteners is None:
        fasteners = [p.name for p in assembly.parts if p.has_attribute("fastener")]
    if not fasteners:
        return {}
    boxes = {p.name: g.part_envelope(p) for p in assembly.parts}
    fills: dict[str, object] = {}
    out: dict[str, Fastening] = {}
    for f in fasteners:
        fp = assembly.part(f)
        if fp.solid is None:
            continue
        fm = part_manifold(fp)
        vol = float(fm.volume())
        # the first principal axis along which one end is wider (the head); a hex head's edges
        # may outrank the bolt's axis, but along them neither end is wider
        split = None
        for ax in g.principal_axes(fp)[:3]:
            split = fastener_shank(fm, ax)
            if split is not None:
                break
        if split is None:
            shank, head, tip, plane = fm, None, None, None
        else:
            tip, plane = split
            shank = fm.trim_by_plane(tuple(float(c) for c in tip), float(plane))
            head = fm - shank
        held, covers, depth = [], [], {}
        for p in assembly.parts:
            n = p.name
            if n == f or p.solid is None or not boxes[f].overlaps(boxes[n]):
                continue
            if n not in fills:
                fills[n] = part_manifold(m.Part(n, solid=filled(p.solid)))
            common = shank ^ fills[n]
            if float(common.volume()) > rel * vol:
                held.append(n)
                if tip is not None:
                    v = np.asarray(common.to_mesh().vert_properties, dtype=np.float64)[:, :3]
                    depth[n] = float(np.max(v @ tip))
            elif head is not None and float((head ^ fills[n]).volume()) > rel * vol:
                covers.append(n)
        threaded = None
        if depth:
            deepest = max(depth.values())
            threaded = next(n for n in held if depth[n] >= deepest - 1e-9 * max(1.0, abs(deepest)))
        out[f] = Fastening(f, tuple(held), threaded, tuple(covers),
                           None if tip is None else tuple(float(c) for c in tip),
                           None if plane is None else float(plane))
    return out


def fastened(assembly: m.Assembly, fasteners=None, rel: float = 1e-3) -> dict[str, tuple[str, ...]]:
    """For each fastener, the parts it holds (:attr:`Fastening.held` of :func:`fastenings`): the
    part its shank threads into and the parts it clamps, not a cover over its head. A held part
    cannot leave while its fastener is in place. Mesh parts are skipped."""
    return {f: fa.held for f, fa in fastenings(assembly, fasteners, rel).items()}


def _alternatives(b) -> list[frozenset]:
    """A part's blockers as alternatives: a set of names is one, a list of sets is one per move."""
    if isinstance(b, (str, bytes)):
        raise TypeError("blockers are a set of part names or a list of such sets, not a string")
    items = list(b)
    if all(isinstance(x, str) for x in items):
        return [frozenset(items)]
    return [frozenset(x) for x in items]


def fastening_cycles(held_by, blockers) -> list[tuple[tuple[str, str, str], ...]]:
    """Deadlocks between the fastening constraint and the blocking geometry, for the report.

    ``held_by`` maps a part to the fasteners that hold it (``{part: [fastener, ...]}``, as
    :func:`fastened` gives them, turned round). ``blockers`` maps a part to what blocks its
    straight moves: a set of part names (``{part: frozenset}``: one move's blockers, or the union of
    all of them), or a list of such sets, one per direction tried (the part can leave once every
    part of one of them has left). An empty set means the part is free; a part missing from both
    maps is free.

    First the parts that can never leave are found: repeatedly, a part leaves when none of its
    fasteners is left and every blocker of one of its alternatives has left; what remains is stuck.
    Among the stuck parts, each gets its edges: ``(part, "held by", fastener)`` for each stuck
    fastener that holds it, and, when every alternative of it meets a stuck part,
    ``(part, "blocked by", b)`` for the stuck parts ``b`` of its least blocked alternative (fewest
    stuck blockers, then by name): the direction it would leave along if those left. So a bolt
    under a cover that a rule wrongly holds is "blocked by" the cover (its way out), not by the
    plate it threads into (the way it cannot go anyway).

    Returns the cycles of that graph that use at least one "held by" edge (a deadlock that the
    fastening rule takes part in: none of its parts can leave first): for each "held by" edge on a
    cycle, the shortest cycle through it (breadth first), without repeats, so there are at most as
    many cycles as "held by" edges. Each cycle is a tuple of ``(a, relation, b)`` triples,
    ``relation`` being ``"held by"`` or ``"blocked by"``, each triple's ``b`` the next one's ``a``
    and the last ``b`` the first ``a``; it starts at its "held by" edge that sorts first. The list
    is sorted, and empty when no fastening deadlocks. Example (the lid of :func:`sp.generators.bay`
    under the old rule that held a cover over bolt heads):
    ``[(("lid", "held by", "box_c_bolt1"), ("box_c_bolt1", "blocked by", "lid")), ...]``.
    :func:`describe_cycle` writes one as a line of text."""
    holders: dict[str, set[str]] = {}
    for p, fs in (held_by or {}).items():
        if isinstance(fs, str):
            fs = (fs,)
        holders[p] = set(fs) - {p}
    alts = {p: [a - {p} for a in _alternatives(b)] for p, b in (blockers or {}).items()}
    nodes = set(holders) | set(alts)
    for fs in holders.values():
        nodes |= fs
    for al in alts.values():
        for a in al:
            nodes |= a
    gone: set[str] = set()
    changed = True
    while changed:
        changed = False
        for p in sorted(nodes - gone):
            if holders.get(p, set()) - gone:
                continue
            al = alts.get(p)
            if al is None or any(not (a - gone) for a in al):
                gone.add(p)
                changed = True
    stuck = nodes - gone
    edges: dict[str, dict[str, str]] = {}
    held_edges = []
    for p in sorted(stuck):
        al = alts.get(p)
        if al and all(a & stuck for a in al):
            best = min((a & stuck for a in al), key=lambda s: (len(s), sorted(s)))
            for b in sorted(best):
                edges.setdefault(p, {})[b] = "blocked by"
        for f in sorted(holders.get(p, set()) & stuck):
            edges.setdefault(p, {})[f] = "held by"
            held_edges.append((p, f))
    seen: set[frozenset] = set()
    out: list[tuple[tuple[str, str, str], ...]] = []
    for p, f in held_edges:
        prev: dict[str, str | None] = {f: None}
        queue, found = [f], False
        while queue and not found:
            nxt = []
            for a in queue:
                for b in sorted(edges.get(a, {})):
                    if b in prev:
                        continue
                    prev[b] = a
                    if b == p:
                        found = True
                        break
                    nxt.append(b)
                if found:
                    break
            queue = nxt
        if not found:
            continue
        back = [p]  # p, ..., f along prev
        while back[-1] != f:
            back.append(prev[back[-1]])
        nodes_c = [p] + back[::-1][:-1]  # p, f, ..., the last part before p
        k = len(nodes_c)
        cyc = [(nodes_c[i], edges[nodes_c[i]][nodes_c[(i + 1) % k]], nodes_c[(i + 1) % k]) for i in range(k)]
        key = frozenset(cyc)
        if key in seen:
            continue
        seen.add(key)
        s = min((i for i, e in enumerate(cyc) if e[1] == "held by"), key=lambda i: cyc[i])
        out.append(tuple(cyc[s:] + cyc[:s]))
    out.sort()
    return out


def describe_cycle(cycle) -> str:
    """One line for a cycle of :func:`fastening_cycles`: ``"lid held by box_c_bolt1; box_c_bolt1
    blocked by lid"``."""
    return "; ".join(f"{a} {rel} {b}" for a, rel, b in cycle)


# ------------------------------------------------------------------------------------ visibility


@dataclass(frozen=True)
class Visible:
    """A part seen from an approach direction."""

    part: str
    front: float
    """How far forward (along the approach) the part's envelope reaches."""
    visible: bool
    area: float
    """The visible area of its envelope's face (the seed's rectangles), in model units squared."""


def _subtract(rect, other):
    """``rect`` minus ``other`` as up to four rectangles (u0, u1, v0, v1)."""
    u0, u1, v0, v1 = rect
    o0, o1, p0, p1 = other
    if o0 >= u1 or o1 <= u0 or p0 >= v1 or p1 <= v0:
        return [rect]
    out = []
    if o0 > u0:
        out.append((u0, o0, v0, v1))
    if o1 < u1:
        out.append((o1, u1, v0, v1))
    cu0, cu1 = max(u0, o0), min(u1, o1)
    if p0 > v0:
        out.append((cu0, cu1, v0, p0))
    if p1 < v1:
        out.append((cu0, cu1, p1, v1))
    return [r for r in out if r[1] > r[0] and r[3] > r[2]]


def primitive_envelopes(assembly: m.Assembly, direction=None, names=None) -> dict[str, list[g.Box]]:
    """Each part's envelope as the envelopes of its material primitives (the seed stores envelopes
    for parts and their subparts; cavities are left out, as they never hide anything). A mesh part
    has one box. With ``direction``, boxes are in the approach frame (see :func:`envelopes`)."""
    R = None if direction is None else _frame(direction)
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    # an axis-aligned approach only permutes (and flips) the world axes: permute the world boxes
    perm = R is not None and np.allclose(np.abs(R), np.round(np.abs(R)), atol=1e-12)
    out: dict[str, list[g.Box]] = {}
    for p in assembly.parts:
        if names is not None and p.name not in names:
            continue
        if p.solid is None:
            v = np.asarray(p.mesh.vertices)
            out[p.name] = [g.Box.of_points(v if R is None else v @ R.T)]
            continue
        if R is None or perm:
            boxes = [g.envelope(prim) for prim, sign in m.primitives(p.solid) if sign > 0] or \
                [g.envelope(p.solid)]
            if perm:
                boxes = [_permuted(b, R) for b in boxes]
        else:
            tree = g.transformed(p.solid, T)
            boxes = [g.envelope(prim) for prim, sign in m.primitives(tree) if sign > 0] or \
                [g.envelope(tree)]
        out[p.name] = boxes
    return out


def _permuted(b: g.Box, R) -> g.Box:
    a, c = R @ b.lo, R @ b.hi
    return g.Box(np.minimum(a, c) + 0.0, np.maximum(a, c) + 0.0)


class VisibilityIndex:
    """The envelopes of every part seen from one approach direction, ready for repeated visibility
    questions as parts leave (the envelopes themselves never change)."""

    def __init__(self, assembly: m.Assembly, direction, detail: str = "primitives", tol: float = 1e-9,
                 boxes: dict | None = None):
        self.names = list(assembly.names)
        self.tol = tol
        if boxes is None:
            if detail == "primitives":
                boxes = primitive_envelopes(assembly, direction)
            elif detail == "parts":
                boxes = {n: [b] for n, b in envelopes(assembly, direction).items()}
            else:
                raise ValueError("detail is 'primitives' or 'parts'")
        owners, rows = [], []
        for k, n in enumerate(self.names):
            for b in (boxes[n] if isinstance(boxes[n], list) else [boxes[n]]):
                owners.append(k)
                rows.append([b.lo[0], b.hi[0], b.lo[1], b.hi[1], b.hi[2]])
        arr = np.array(rows, dtype=np.float64).reshape(-1, 5)
        self.rects, self.fronts = arr[:, :4], arr[:, 4]
        self.owner = np.array(owners, dtype=np.int64)
        self.front = {n: -math.inf for n in self.names}
        self.boxes_of: dict[int, list[int]] = {}
        for k, o in enumerate(owners):
            self.boxes_of.setdefault(o, []).append(k)
            n = self.names[o]
            self.front[n] = max(self.front[n], float(self.fronts[k]))

    def visible_area(self, part: str, present_mask: np.ndarray) -> float:
        """The visible area of ``part``'s envelope faces with the parts of ``present_mask`` (a bool
        array in the assembly's order) in place."""
        tol = self.tol
        rects, fronts = self.rects, self.fronts
        pk = self.names.index(part)
        alive = present_mask[self.owner] & (self.owner != pk)
        total = 0.0
        for k in self.boxes_of.get(pk, []):
            pieces = [tuple(rects[k])]
            ahead = np.nonzero(alive & (fronts > fronts[k] + tol) &
                               (rects[:, 0] < rects[k, 1] - tol) & (rects[:, 1] > rects[k, 0] + tol) &
                               (rects[:, 2] < rects[k, 3] - tol) & (rects[:, 3] > rects[k, 2] + tol))[0]
            for j in ahead:
                nxt = []
                for r in pieces:
                    nxt.extend(_subtract(r, tuple(rects[j])))
                pieces = [r for r in nxt if (r[1] - r[0]) > tol and (r[3] - r[2]) > tol]
                if not pieces:
                    break
            total += float(sum((r[1] - r[0]) * (r[3] - r[2]) for r in pieces))
        return total

    def order(self, present_mask: np.ndarray) -> list[Visible]:
        recs = []
        for k, n in enumerate(self.names):
            if present_mask[k]:
                a = self.visible_area(n, present_mask)
                recs.append(Visible(n, self.front[n], a > 0, a))
        recs.sort(key=lambda r: (not r.visible, -r.front))
        return recs


def visibility(assembly: m.Assembly, direction, present=None, boxes: dict | None = None,
               tol: float = 1e-9, detail: str = "primitives") -> list[Visible]:
    """The seed's visibility heuristic on envelopes.

    Envelopes are ordered by their greatest extent toward the viewer (frontmost first). Starting
    from the front, each envelope's face is compared with the faces in front of it: a face that
    is completely covered is invisible; a partly covered face is split into the rectangles that
    remain and the process goes on. Envelopes that reach equally far forward do not hide each
    other (as in the seed's Prolog). ``detail="primitives"`` (the default) uses the envelopes of
    each part's material primitives, so that an L-shaped part does not hide what lies under the
    notch of its L; ``detail="parts"`` uses one envelope per part. Returns every present part,
    visible ones first, each group frontmost first.
    """
    idx = VisibilityIndex(assembly, direction, detail=detail, tol=tol, boxes=boxes)
    mask = np.array([present is None or n in present for n in assembly.names], dtype=bool)
    return idx.order(mask)


def visibility_rays(world, direction, present=None, samples: int = 64) -> list[Visible]:
    """Visibility on the real meshes: a grid of ``samples`` x ``samples`` rays from in front of the
    boundary along ``-direction``; a part is visible when it is the first hit of some ray. ``area``
    is the area of the rays it stops (each ray stands for one grid cell). Ordered like
    :func:`visibility`: visible first, frontmost first."""
    import manifold3d  # noqa: F401
    from .mesh import part_manifold

    d = g.unit(direction)
    F = _frame(d)
    names = [n for n in world.names if present is None or n in present]
    asm = world.assembly
    verts = {n: world.vertices(n) @ F.T for n in names}
    rect = {n: (v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()) for n, v in verts.items()}
    front = {n: float(v[:, 2].max()) for n, v in verts.items()}
    if not names:
        return []
    allv = np.concatenate(list(verts.values()))
    u0, v0 = allv[:, 0].min(), allv[:, 1].min()
    u1, v1 = allv[:, 0].max(), allv[:, 1].max()
    z_far = allv[:, 2].max() + 1.0 + 0.1 * (allv[:, 2].max() - allv[:, 2].min())
    z_near = allv[:, 2].min() - 1.0
    du, dv = (u1 - u0) / samples, (v1 - v0) / samples
    cell = du * dv
    hits = {n: 0 for n in names}
    mans = {n: part_manifold(asm.part(n)) for n in names}
    for a in range(samples):
        uu = u0 + (a + 0.5) * du
        for b in range(samples):
            vv = v0 + (b + 0.5) * dv
            best, who = math.inf, None
            for n in names:
                r = rect[n]
                if not (r[0] <= uu <= r[1] and r[2] <= vv <= r[3]):
                    continue
                if z_far - front[n] > best:
                    continue
                o = F.T @ np.array([uu, vv, z_far])
                e = F.T @ np.array([uu, vv, z_near])
                hit = mans[n].ray_cast(tuple(o), tuple(e))
                if hit and hit[0].distance * (z_far - z_near) < best:
                    best, who = hit[0].distance * (z_far - z_near), n
            if who is not None:
                hits[who] += 1
    recs = [Visible(n, front[n], hits[n] > 0, hits[n] * cell) for n in names]
    recs.sort(key=lambda r: (not r.visible, -r.front))
    return recs


# --------------------------------------------------------------------------- previous experience


@dataclass(frozen=True)
class Failure:
    """One failed try: what blocked it, whether that is the complete set, and how many parts had
    left when it failed."""

    blockers: frozenset[str]
    complete: bool
    removed_at: int
    reason: str = "blocked"


@dataclass
class Experience:
    """The seed's previous experience: every failed try's blockers, so that a part is not retried
    until one of its blockers has left (all of them, when the try's blockers are complete, such as a
    straight move's swept check).

    Keys are tuples whose first item is the part (e.g. ``(part, planner, direction)``). ``present``
    arguments may be any container of part names that supports ``in``."""

    failures: dict[tuple, Failure] = field(default_factory=dict)
    removed: int = 0
    """How many parts have left so far (the clock of the memory)."""
    enabled: bool = True
    _by_part: dict = field(default_factory=dict, repr=False)

    def record(self, key: tuple, blockers, complete: bool, reason: str = "blocked") -> None:
        self.failures[key] = Failure(frozenset(blockers), complete, self.removed, reason)
        self._by_part.setdefault(key[0], set()).add(key)

    def part_left(self) -> None:
        self.removed += 1

    def may_succeed(self, key: tuple, present) -> bool:
        """Whether the try ``key`` is worth making with the parts in ``present``."""
        if not self.enabled:
            return True
        f = self.failures.get(key)
        if f is None:
            return True
        if f.complete:
            return not any(b in present for b in f.blockers)
        if f.blockers:
            return any(b not in present for b in f.blockers)
        return self.removed > f.removed_at

    def blockers(self, key: tuple) -> frozenset[str]:
        f = self.failures.get(key)
        return f.blockers if f else frozenset()

    def of_part(self, part: str) -> list[tuple]:
        """The keys of the failed tries of ``part``."""
        return sorted(self._by_part.get(part, ()), key=repr)

    def forget(self, part: str) -> None:
        """The seed's removal algorithm retracts the notes about a part that has left."""
        for k in self._by_part.pop(part, ()):
            self.failures.pop(k, None)
