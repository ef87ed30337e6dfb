"""Seeded generators of assemblies for tests and benchmarks, written with :mod:`sp.model` classes.

Every generator returns an :class:`sp.model.Assembly` of CSG parts (solids of linear extrusion over
rectangles and circles, the seed's own vocabulary, combined by union and difference), so that
:func:`sp.formats.kr.dumps` can write it as a ``.sp`` file. All dimensions are multiples of 1/16,
so that faces that should touch are at exactly the same coordinate. Parts touch (a plate on a
block, a shank in a hole of the same radius, a head on a plate) and never overlap. The same
arguments always give the same assembly (a ``numpy.random.Generator`` seeded with ``seed``).

- :func:`bolted_assembly`: a base block with stacks of plates and blocks on some of its faces, each
  stack fastened to the base by bolts (head and shank cylinders, ``attributes([fastener])``) along
  the face normal; optionally the whole assembly turned by a random rotation, so that every axis is
  oblique. Solvable by construction: every bolt leaves along its axis, then each stack from the
  top, then the base.
- :func:`ring_on_closed_bar`: a ring around a bar with caps at both ends larger than the ring's
  hole. No motion separates them, so a planner must report them (unsolvable by construction).
  With ``pairs=2`` each pair can still leave as one rigid body (a group move) while the other stays.
- :func:`bolted_grid`: a grid of blocks bolted to a base plate (some cells hold two stacked blocks
  held by one longer bolt), with exactly ``n_parts`` parts, for the size benchmarks.
- :func:`bay`: a 16-part bolted equipment bay: boxes bolted to a base plate, a lid with pockets over
  the heads of one box's bolts and two bolts of its own, and a counterbored bracket (issue 19).
- :func:`holds`: which parts each fastener's shank passes into, from the geometry alone (a bolt
  must leave before the parts it holds; :func:`sp.heuristics.fastened`, the one implementation).

The building blocks :func:`box`, :func:`cylinder` and :func:`bolt` are public, for small scenes in
tests.
"""

from __future__ import annotations

import math

import numpy as np

from . import geometry as g
from . import model as m

__all__ = ["bolted_assembly", "ring_on_closed_bar", "bolted_grid", "bay", "holds", "filled", "box", "cylinder", "bolt",
           "FASTENER"]

#: The attribute that marks a bolt (``attributes([fastener])`` in a ``.sp`` file).
FASTENER = m.Attribute("fastener")

_Q = 1.0 / 16.0  # every generated length is a multiple of this
_DELTA = 0.125  # how far a through hole reaches beyond the faces of its plate


# ------------------------------------------------------------------------------ primitives


def _rect(k: int, w: float, lo_u: float, hi_u: float, lo_v: float, hi_v: float) -> m.Polygon:
    """The rectangle ``[lo_u, hi_u] x [lo_v, hi_v]`` in the plane ``x_k = w`` (u, v the other two
    axes in cyclic order), corners counter-clockwise about +x_k."""
    ku, kv = (k + 1) % 3, (k + 2) % 3
    corners = [(lo_u, lo_v), (hi_u, lo_v), (hi_u, hi_v), (lo_u, hi_v)]
    pts = []
    for u, v in corners:
        p = np.zeros(3)
        p[k], p[ku], p[kv] = w, u, v
        pts.append(p)
    return m.Polygon(tuple(m.Line(pts[i], pts[(i + 1) % 4]) for i in range(4)))


def box(lo, hi, k: int = 2) -> m.LexSolid:
    """The box ``[lo, hi]`` as a rectangle in the plane ``x_k = lo[k]`` extruded along +x_k."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    ku, kv = (k + 1) % 3, (k + 2) % 3
    vec = np.zeros(3)
    vec[k] = hi[k] - lo[k]
    return m.LexSolid(_rect(k, lo[k], lo[ku], hi[ku], lo[kv], hi[kv]), vec)


def cylinder(center, vector, radius: float) -> m.LexSolid:
    """A cylinder: the disc of ``radius`` at ``center`` (in the plane normal to ``vector``) swept
    along ``vector``."""
    return m.LexSolid(m.Circle(np.asarray(center, dtype=float), float(radius)),
                      np.asarray(vector, dtype=float))


def _balanced(nodes: list, op=m.Union):
    """A balanced Boolean tree of ``nodes`` (so that deep trees stay shallow)."""
    nodes = list(nodes)
    while len(nodes) > 1:
        nxt = [op(nodes[i], nodes[i + 1]) for i in range(0, len(nodes) - 1, 2)]
        if len(nodes) % 2:
            nxt.append(nodes[-1])
        nodes = nxt
    return nodes[0]


def _minus(solid, holes: list):
    """``solid`` minus ``holes``: a chain of differences (the seed's form) for a few holes, one
    difference with a balanced union of the holes for many."""
    if not holes:
        return solid
    if len(holes) <= 16:
        for h in holes:
            solid = m.Difference(solid, h)
        return solid
    return m.Difference(solid, _balanced(holes))


def _point(k: int, w: float, u: float, v: float) -> np.ndarray:
    p = np.zeros(3)
    p[k], p[(k + 1) % 3], p[(k + 2) % 3] = w, u, v
    return p


def _q(x: float) -> float:
    """``x`` rounded to the generators' grid."""
    return round(x / _Q) * _Q


def bolt(top, normal, length: float, r_shank: float, r_head: float, h_head: float):
    """A bolt whose head rests on the face at ``top`` (facing ``normal``) and whose shank of
    ``length`` goes in along ``-normal``: the union of a head and a shank cylinder."""
    n = np.asarray(normal, dtype=float)
    top = np.asarray(top, dtype=float)
    return m.Union(cylinder(top, n * h_head, r_head), cylinder(top, -n * length, r_shank))


def _rotated(asm_parts: list[m.Part], R: np.ndarray) -> list[m.Part]:
    T = np.eye(4)
    T[:3, :3] = R
    return [m.Part(p.name, solid=g.transformed(p.solid, T), attributes=p.attributes) for p in asm_parts]


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation by 20..70 degrees about a random axis that is not near a world axis."""
    while True:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        if np.max(np.abs(axis)) < 0.9:
            break
    angle = math.radians(float(rng.uniform(20.0, 70.0)))
    return g.quat_matrix(g.quat_from_axis_angle(axis, angle))


# --------------------------------------------------------------------------- bolted assembly


def bolted_assembly(seed: int, *, faces: int | None = None, max_plates: int = 3, max_bolts: int = 3,
                    oblique: bool | None = None, free_blocks: int | None = None) -> m.Assembly:
    """A base block with bolted stacks of plates and blocks on some of its faces.

    Layout: the base is a box ``[0, L]`` (each side 4, 5 or 6). On ``faces`` of its six faces
    (default: 1 to 4, chosen by the seed) lies a stack of 1 to ``max_plates`` plates and blocks
    (thickness 0.5 to 2; each one's footprint a random rectangle on the face that covers the
    bolts), fastened by 1 to ``max_bolts`` bolts along the face normal: the head rests on the top
    of the stack, the shank (in holes of its own radius through every plate) ends 0.5 to 1 deep in
    a blind hole of the base (as deep as the shank, or 1/4 deeper). Bolts keep clear of the face's
    edges by more than the deepest blind hole, so that holes from different faces never meet.
    ``free_blocks`` (default 0 to 2) unbolted blocks rest on faces without a stack. With
    ``oblique`` (default: one seed in three) the whole assembly is turned by a random rotation of
    20 to 70 degrees, so that no axis is a world axis.

    Part names: ``base``, ``plate_F_J`` (face F in ``xp, xn, yp, yn, zp, zn``, J = 1 next to the
    base), ``bolt_F_J``, ``block_F``.
    """
    rng = np.random.default_rng(seed)
    L = np.array([float(rng.choice([4.0, 5.0, 6.0])) for _ in range(3)])
    r_s = float(rng.choice([0.1875, 0.25, 0.3125]))
    r_h = _q(1.5 * r_s)
    h_h = _q(max(r_s, 0.125))
    d_max = 1.0
    margin = d_max + r_h + 0.125
    all_faces = [(k, s) for k in range(3) for s in (1, -1)]
    n_faces = int(rng.integers(1, 5)) if faces is None else int(faces)
    if not 1 <= n_faces <= 6:
        raise ValueError("faces must be between 1 and 6")
    order = rng.permutation(6)
    used = [all_faces[i] for i in order[:n_faces]]
    unused = [all_faces[i] for i in order[n_faces:]]
    labels = {(0, 1): "xp", (0, -1): "xn", (1, 1): "yp", (1, -1): "yn", (2, 1): "zp", (2, -1): "zn"}

    base_holes = []
    parts: list[m.Part] = []
    bolts: list[m.Part] = []
    for k, s in used:
        ku, kv = (k + 1) % 3, (k + 2) % 3
        Lu, Lv = L[ku], L[kv]
        n = np.zeros(3)
        n[k] = s
        face = L[k] if s > 0 else 0.0
        # bolt positions on the face, clear of the edges and of each other
        want = int(rng.integers(1, max_bolts + 1))
        pos: list[tuple[float, float]] = []
        for _ in range(60):
            if len(pos) >= want:
                break
            u = _q(float(rng.uniform(margin, Lu - margin)))
            v = _q(float(rng.uniform(margin, Lv - margin)))
            if all(math.hypot(u - a, v - b) >= 2 * r_h + 0.25 for a, b in pos):
                pos.append((u, v))
        if not pos:
            pos.append((_q(Lu / 2), _q(Lv / 2)))
        cu0 = min(a for a, _ in pos) - r_h - 0.125
        cu1 = max(a for a, _ in pos) + r_h + 0.125
        cv0 = min(b for _, b in pos) - r_h - 0.125
        cv1 = max(b for _, b in pos) + r_h + 0.125
        n_plates = int(rng.integers(1, max_plates + 1))
        w = face
        for j in range(1, n_plates + 1):
            t = float(rng.choice([0.5, 0.75, 1.0, 1.5, 2.0]))
            u0 = _q(float(rng.uniform(0.0, cu0)))
            u1 = _q(float(rng.uniform(cu1, Lu)))
            v0 = _q(float(rng.uniform(0.0, cv0)))
            v1 = _q(float(rng.uniform(cv1, Lv)))
            lo_w, hi_w = (w, w + t) if s > 0 else (w - t, w)
            lo = _point(k, lo_w, u0, v0)
            hi = _point(k, hi_w, u1, v1)
            slab = box(lo, hi, k)
            holes = [cylinder(_point(k, lo_w - _DELTA, a, b), _point(k, t + 2 * _DELTA, 0, 0), r_s)
                     for a, b in pos]
            parts.append(m.Part(f"plate_{labels[(k, s)]}_{j}", solid=_minus(slab, holes)))
            w = w + s * t
        stack = abs(w - face)
        for i, (a, b) in enumerate(pos, 1):
            depth = float(rng.choice([0.5, 0.75, 1.0]))
            extra = float(rng.choice([0.0, 0.25]))
            length = stack + depth
            if depth + extra > d_max:
                extra = 0.0
            bolts.append(m.Part(f"bolt_{labels[(k, s)]}_{i}",
                                solid=bolt(_point(k, w, a, b), n, length, r_s, r_h, h_h),
                                attributes=(FASTENER,)))
            base_holes.append(cylinder(_point(k, face + s * _DELTA, a, b),
                                   -n * (_DELTA + depth + extra), r_s))
    n_free = int(rng.integers(0, 3)) if free_blocks is None else int(free_blocks)
    for k, s in unused[:n_free]:
        ku, kv = (k + 1) % 3, (k + 2) % 3
        t = float(rng.choice([0.5, 1.0, 1.5]))
        face = L[k] if s > 0 else 0.0
        u0 = _q(float(rng.uniform(0.0, L[ku] / 3)))
        u1 = _q(float(rng.uniform(2 * L[ku] / 3, L[ku])))
        v0 = _q(float(rng.uniform(0.0, L[kv] / 3)))
        v1 = _q(float(rng.uniform(2 * L[kv] / 3, L[kv])))
        lo_w, hi_w = (face, face + t) if s > 0 else (face - t, face)
        parts.append(m.Part(f"block_{labels[(k, s)]}",
                            solid=box(_point(k, lo_w, u0, v0), _point(k, hi_w, u1, v1), k)))
    base = m.Part("base", solid=_minus(box(np.zeros(3), L, 2), base_holes))
    out = [base] + parts + bolts
    if oblique is None:
        oblique = bool(rng.integers(0, 3) == 0)
    if oblique:
        out = _rotated(out, _random_rotation(rng))
    return m.Assembly(tuple(out))


# --------------------------------------------------------------------------- ring on a bar


def ring_on_closed_bar(*, clearance: float = 0.25, pairs: int = 1, free_blocks: int = 0) -> m.Assembly:
    """A ring around a bar whose caps are larger than the ring's hole: no motion frees either.

    The bar (``bar``: radius 0.5 along x from 0 to 6, with caps of radius 1.25 and thickness 0.5 at
    both ends, one part) passes through the ring (``ring``: hole radius ``0.5 + clearance``, outer
    radius 1.5, thickness 0.5, at x 2.75..3.25). With ``clearance=0`` the ring's hole touches the
    bar. With ``pairs`` > 1 there are that many such pairs (``bar_1``, ``ring_1``, ...), 4 apart along
    z: each pair can leave as one rigid body while the others stay, but no pair comes apart.
    ``free_blocks`` unbolted blocks (``free_1``, ...) stand apart, below the bars, each free to leave.
    """
    if clearance < 0:
        raise ValueError("clearance must be >= 0")
    if pairs < 1:
        raise ValueError("pairs must be at least 1")
    r_bar, r_cap, t_cap, length = 0.5, 1.25, 0.5, 6.0
    r_in, r_out, x_ring, t_ring = r_bar + clearance, 1.5, 2.75, 0.5
    if r_in >= r_cap:
        raise ValueError("the ring's hole must be smaller than the caps")
    ex = np.array([1.0, 0.0, 0.0])
    parts = []
    for k in range(pairs):
        c = np.array([0.0, 0.0, 4.0 * k])
        bar = _balanced([cylinder(c - t_cap * ex, t_cap * ex, r_cap), cylinder(c, length * ex, r_bar),
                         cylinder(c + length * ex, t_cap * ex, r_cap)])
        ring = m.Difference(cylinder(c + x_ring * ex, t_ring * ex, r_out),
                            cylinder(c + (x_ring - _DELTA) * ex, (t_ring + 2 * _DELTA) * ex, r_in))
        sfx = "" if pairs == 1 else f"_{k + 1}"
        parts += [m.Part(f"bar{sfx}", solid=bar), m.Part(f"ring{sfx}", solid=ring)]
    y_floor = -r_out - 1.0
    for i in range(1, free_blocks + 1):
        x0 = -1.0 + 2.5 * (i - 1)
        parts.append(m.Part(f"free_{i}", solid=box((x0, y_floor - 1.0, -1.0), (x0 + 2.0, y_floor, 1.0), 1)))
    return m.Assembly(tuple(parts))


# ------------------------------------------------------------------------------- bolted grid


def bolted_grid(n_parts: int, seed: int = 0, *, pitch: float = 2.0) -> m.Assembly:
    """A grid of blocks bolted to one base plate, with exactly ``n_parts`` parts (at least 3).

    Layout (``+y`` is up): the base plate ``base`` (y 0..1, x 0..nx*pitch, z 0..nz*pitch) has one
    blind hole (depth 0.5) per cell. Cell (i, j) (x i*pitch.., z j*pitch..) holds a block
    ``block_I_J`` (``pitch`` square, height 0.75 to 1.5 by the seed) that touches the plate and its
    neighbours' side faces, fastened by one bolt ``bolt_I_J`` on the cell's centre (shank radius
    ``pitch/8`` through a hole of the same radius, head radius ``pitch/4`` and height ``pitch/8``
    on the block's top). About a quarter of the cells (by the seed) hold a second block
    ``top_I_J`` on the first, and their bolt goes through both. Cells fill the grid row by row
    (``nx = ceil(sqrt(cells))``); a full disassembly takes every bolt up, then every block, then the
    plate.
    """
    if n_parts < 3:
        raise ValueError("a bolted grid has at least 3 parts (a plate, a block and a bolt)")
    rng = np.random.default_rng(seed)
    rest = n_parts - 1
    # cells k and stacked cells s with 2k + s = rest, s <= k, s about a quarter of k
    s = int(round(rest * 0.25 / 2.25))
    if (rest - s) % 2:
        s += 1
    k = (rest - s) // 2
    if s > k:
        s = rest % 2
        k = (rest - s) // 2
    stacked = set(int(i) for i in rng.choice(k, size=s, replace=False)) if s else set()
    nx = int(math.ceil(math.sqrt(k)))
    nz = int(math.ceil(k / nx))
    t_base, depth = 1.0, 0.5
    r_s, r_h, h_h = pitch / 8, pitch / 4, pitch / 8
    heights = [0.75, 1.0, 1.25, 1.5]
    blocks, tops, bolts, base_holes = [], [], [], []
    for c in range(k):
        i, j = c % nx, c // nx
        x0, z0 = i * pitch, j * pitch
        xc, zc = x0 + pitch / 2, z0 + pitch / 2
        h1 = float(rng.choice(heights))
        y1 = t_base + h1
        hole = lambda ylo, yhi: cylinder((xc, ylo - _DELTA, zc), (0.0, yhi - ylo + 2 * _DELTA, 0.0), r_s)
        blocks.append(m.Part(f"block_{i}_{j}", solid=m.Difference(
            box((x0, t_base, z0), (x0 + pitch, y1, z0 + pitch), 1), hole(t_base, y1))))
        top = y1
        if c in stacked:
            h2 = float(rng.choice(heights))
            top = y1 + h2
            tops.append(m.Part(f"top_{i}_{j}", solid=m.Difference(
                box((x0, y1, z0), (x0 + pitch, top, z0 + pitch), 1), hole(y1, top))))
        bolts.append(m.Part(f"bolt_{i}_{j}", solid=bolt((xc, top, zc), (0.0, 1.0, 0.0),
                                                          top - t_base + depth, r_s, r_h, h_h),
                            attributes=(FASTENER,)))
        base_holes.append(cylinder((xc, t_base + _DELTA, zc), (0.0, -(_DELTA + depth), 0.0), r_s))
    base = m.Part("base", solid=_minus(box((0.0, 0.0, 0.0), (nx * pitch, t_base, nz * pitch), 1),
                                       base_holes))
    parts = [base] + blocks + tops + bolts
    assert len(parts) == n_parts, (len(parts), n_parts)
    return m.Assembly(tuple(parts))


# ----------------------------------------------------------------------------- equipment bay


def bay() -> m.Assembly:
    """A bolted equipment bay of 16 parts: a cover over bolt heads, with bolts of its own, and a
    counterbored plate (``+z`` is up; every bolt has a shank of radius 1/4 and a head of radius
    3/8 and height 1/4, and leaves along ``+z``).

    - ``plate``: the base plate, x 0..16, y 0..12, z 0..1, with a blind hole 1/2 deep under each
      bolt that holds something to it.
    - ``box_a`` (x 1..5, z 1..4), ``box_b`` (x 6..10, z 1..3) and ``box_c`` (x 11..15, z 1..4), all
      y 1..7, each bolted to the plate by two bolts (``box_a_bolt1``, ...) through holes of the
      shank's radius, heads on the box's top (at x 3, 8, 12; y 2.5 and 5.5).
    - ``lid``: a cover on ``box_c`` (x 11..15, y 1..7, z 4..4.75) with two pockets (radius 7/16,
      5/16 deep) over the heads of ``box_c_bolt1`` and ``box_c_bolt2``, held down by its own
      ``lid_bolt1`` and ``lid_bolt2`` (at x 14), which thread 1 deep into blind holes of ``box_c``.
      The lid holds no bolt head in place by friction: once its own bolts are out it lifts
      straight up, and only then can the box's bolts leave.
    - ``bracket``: a counterbored plate (x 1..15, y 8..11, z 1..2) fastened to the plate by
      ``bracket_bolt1`` and ``bracket_bolt2`` (at x 4 and 12, y 9.5) whose heads sit flush in
      counterbores (radius 7/16, 1/4 deep) over clearance holes of the shank's radius.

    What holds what (the shank rule of :func:`sp.heuristics.fastenings`): each box bolt holds its
    box and ``plate`` (it threads into ``plate``), not ``lid``; each lid bolt holds ``lid`` and
    ``box_c`` (it threads into ``box_c``); each bracket bolt holds ``bracket`` and ``plate`` (it
    threads into ``plate``). A complete disassembly by straight moves: the lid bolts, the lid, the
    other bolts, the boxes and the bracket, then the plate.
    """
    r_s, r_h, h_h = 0.25, 0.375, 0.25
    r_pocket, d_pocket = 0.4375, 0.3125
    up = np.array([0.0, 0.0, 1.0])
    t_plate, depth = 1.0, 0.5
    plate_holes: list = []
    parts: list[m.Part] = []
    bolts: list[m.Part] = []

    def through(x, y, z0, z1):
        return cylinder((x, y, z0 - _DELTA), (0.0, 0.0, z1 - z0 + 2 * _DELTA), r_s)

    def into_plate(name, x, y, z_top):
        bolts.append(m.Part(name, solid=bolt((x, y, z_top), up, z_top - t_plate + depth, r_s, r_h, h_h),
                            attributes=(FASTENER,)))
        plate_holes.append(cylinder((x, y, t_plate + _DELTA), (0.0, 0.0, -(_DELTA + depth)), r_s))

    ys = (2.5, 5.5)
    lid_depth = 1.0
    for name, x0, x1, top, xb in (("box_a", 1.0, 5.0, 4.0, 3.0), ("box_b", 6.0, 10.0, 3.0, 8.0),
                                  ("box_c", 11.0, 15.0, 4.0, 12.0)):
        holes = [through(xb, y, t_plate, top) for y in ys]
        if name == "box_c":
            holes += [cylinder((14.0, y, top + _DELTA), (0.0, 0.0, -(_DELTA + lid_depth)), r_s) for y in ys]
        parts.append(m.Part(name, solid=_minus(box((x0, 1.0, t_plate), (x1, 7.0, top)), holes)))
        for i, y in enumerate(ys, 1):
            into_plate(f"{name}_bolt{i}", xb, y, top)
    # the lid over box_c: pockets over box_c's bolt heads, clearance holes for its own bolts
    z0, z1 = 4.0, 4.75
    lid_holes = [cylinder((12.0, y, z0 - _DELTA), (0.0, 0.0, _DELTA + d_pocket), r_pocket) for y in ys]
    lid_holes += [through(14.0, y, z0, z1) for y in ys]
    parts.append(m.Part("lid", solid=_minus(box((11.0, 1.0, z0), (15.0, 7.0, z1)), lid_holes)))
    for i, y in enumerate(ys, 1):
        bolts.append(m.Part(f"lid_bolt{i}", solid=bolt((14.0, y, z1), up, z1 - z0 + lid_depth, r_s, r_h, h_h),
                            attributes=(FASTENER,)))
    # the counterbored bracket: the heads sit flush in counterbores
    b0, b1 = t_plate, t_plate + 1.0
    seat = b1 - h_h
    br_holes = []
    for x in (4.0, 12.0):
        br_holes += [cylinder((x, 9.5, seat), (0.0, 0.0, h_h + _DELTA), r_pocket), through(x, 9.5, b0, seat)]
    parts.append(m.Part("bracket", solid=_minus(box((1.0, 8.0, b0), (15.0, 11.0, b1)), br_holes)))
    for i, x in enumerate((4.0, 12.0), 1):
        into_plate(f"bracket_bolt{i}", x, 9.5, seat)
    plate = m.Part("plate", solid=_minus(box((0.0, 0.0, 0.0), (16.0, 12.0, t_plate)), plate_holes))
    return m.Assembly(tuple([plate] + parts + bolts))


# ------------------------------------------------------------------------- ground truth


def filled(node):
    """The tree with every cavity left out: see :func:`sp.heuristics.filled`."""
    from .heuristics import filled as _filled
    return _filled(node)


def holds(assembly: m.Assembly, fasteners=None, rel: float = 1e-3) -> dict[str, tuple[str, ...]]:
    """For each fastener, the parts its shank passes into (the part it threads into and the parts
    it clamps; not a cover over its head): :func:`sp.heuristics.fastened`, the same knowledge and
    the same code the search uses."""
    from .heuristics import fastened
    return fastened(assembly, fasteners, rel)
