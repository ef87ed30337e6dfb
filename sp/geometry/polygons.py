"""Self-intersection of closed 2-D polygons, in about linear time (boxes of edges that overlap)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError

__all__ = ["polygon_self_intersection", "edges_conflict"]


def polygon_self_intersection(p2, tol: float = 0.0) -> tuple[int, int] | None:
    """The first pair ``(i, j)`` of edges of the closed 2-D polygon ``p2`` ``(n, 2)`` that cross or
    overlap (adjacent edges may only share their common corner), or None for a simple polygon.

    Only edges whose boxes (padded by ``tol``) overlap are tested, found in about linear time and
    memory for the polygons of real parts (see :func:`_overlapping_boxes`): a polygon of a million
    edges is checked in seconds. A polygon that would need more than about ``50 n`` tests (many
    long edges crossing each other's boxes, like the spikes of a star) raises a SceneError saying
    that it is too complex to check.
    """
    p = np.asarray(p2, dtype=np.float64)
    n = len(p)
    if n == 0:
        return None
    if not np.all(np.isfinite(p)):
        raise SceneError("polygon has a coordinate that is not a finite number")
    a = p
    b = np.roll(p, -1, axis=0)
    lo = np.minimum(a, b) - tol
    hi = np.maximum(a, b) + tol
    for i, j in _overlapping_boxes(lo, hi).tolist():
        if edges_conflict(a, b, i, j, n, tol):
            return (i, j)
    return None


_PAIR_BUDGET = 50
"""Most box pairs per edge that polygon_self_intersection tests (beyond a fixed allowance)."""


def _too_complex(n: int, what: str) -> SceneError:
    return SceneError(f"polygon of {n} edges is too complex to check for self-intersection: {what} "
                      f"exceed the budget of {_PAIR_BUDGET} per edge (simplify the curve)")


def _overlapping_boxes(lo, hi) -> np.ndarray:
    """The pairs ``(i, j)``, ``i < j``, of the closed boxes ``[lo, hi]`` ``(n, 2)`` that overlap,
    sorted, as a ``(k, 2)`` int array.

    Candidates come from the cheapest of three schemes, each costed first in O(n log n): a sweep
    along x (each box meets the boxes that start within its x-range), the same along y, and a
    hierarchy of uniform grids (:func:`_grid_ranges`). The sweeps suit long thin axis-aligned
    edges side by side (a comb), the grids uniform or clustered edges (a dense curve, a cluster
    beside a few long edges, a diagonal staircase). Past ``4 b`` candidates or ``b`` overlapping
    pairs (``b = 50 n + 100000``) a SceneError says the polygon is too complex to check.
    """
    n = len(lo)
    budget = _PAIR_BUDGET * n + 100_000
    origin = lo.min(axis=0)
    span = float(np.max(hi.max(axis=0) - origin))
    if not math.isfinite(span):
        raise SceneError("polygon is too large to check for self-intersection")
    sweeps = []
    for ax in (0, 1):
        order = np.argsort(lo[:, ax], kind="stable")
        end = np.searchsorted(lo[order, ax], hi[order, ax], "right")
        cnt = np.maximum(end - np.arange(1, n + 1), 0)
        sweeps.append((int(cnt.sum()), order, cnt))
    cost_g = sum(int(r[2].sum()) for r in _grid_ranges(lo, hi, origin, span, counts_only=True))
    best = min(sweeps[0][0], sweeps[1][0], cost_g)
    if best > 4 * budget:
        raise _too_complex(n, "the candidate pairs")
    if best == cost_g:
        ranges = _grid_ranges(lo, hi, origin, span, counts_only=False)
    else:
        _, order, cnt = sweeps[0] if best == sweeps[0][0] else sweeps[1]
        ranges = iter([(order, np.arange(1, n + 1), cnt, order)])
    found: list[np.ndarray] = []
    nfound = 0
    for src, first, cnt, members in ranges:
        for i, j in _range_pairs(src, first, cnt, members):
            i, j = np.minimum(i, j), np.maximum(i, j)
            keep = (i != j) & np.all(lo[i] <= hi[j], axis=1) & np.all(lo[j] <= hi[i], axis=1)
            if not np.any(keep):
                continue
            found.append(np.unique(i[keep] * n + j[keep]))
            nfound += len(found[-1])
            if nfound > 2 * budget:
                found = [np.unique(np.concatenate(found))]
                nfound = len(found[0])
                if nfound > budget:
                    raise _too_complex(n, "the edge pairs whose boxes overlap")
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    keys = np.unique(np.concatenate(found))
    if len(keys) > budget:
        raise _too_complex(n, "the edge pairs whose boxes overlap")
    return np.stack([keys // n, keys % n], axis=1)


def _range_pairs(src, first, cnt, members, chunk: int = 1 << 20):
    """``(i, j)`` arrays, about ``chunk`` at a time, for every ``i = src[e]`` and ``j`` in
    ``members[first[e]:first[e] + cnt[e]]``."""
    ends = np.cumsum(cnt)
    start = 0
    while start < len(cnt):
        base = int(ends[start - 1]) if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, base + chunk, "right")))
        cc = cnt[start:stop]
        tot = int(ends[stop - 1]) - base
        if tot:
            i = np.repeat(src[start:stop], cc)
            k = np.repeat(first[start:stop] - (ends[start:stop] - cc), cc) + np.arange(base, base + tot)
            yield i, members[k]
        start = stop


def _grid_ranges(lo, hi, origin, span: float, counts_only: bool):
    """Candidates from a hierarchy of uniform grids, one level at a time, as ``(src, first, cnt,
    members)`` for :func:`_range_pairs` (``src`` and ``first`` None when ``counts_only``).

    Each box goes to the finest grid (cell sizes ``c0 4^l``, ``c0`` twice the median box size)
    whose cells are no smaller than the box, so that it lies in at most 2 x 2 of them; then every
    box looks up the boxes of its own and of every coarser level in the cells it touches there."""
    n = len(lo)
    size = np.max(hi - lo, axis=1)
    c0 = 2.0 * float(np.median(size))
    if not c0 > 0:
        pos = size[size > 0]
        c0 = float(pos.min()) if len(pos) else (span or 1.0)
    c0 = max(c0, span / 2.0 ** 30)  # cell indices below 2^31 on each axis: keys fit in int64
    R = 4.0
    level = np.zeros(n, dtype=np.int64)
    big = size > c0
    if np.any(big):
        level[big] = np.ceil(np.log(size[big] / c0) / math.log(R)).astype(np.int64)
        while True:  # rounding: no box larger than its level's cells
            short = size > c0 * R ** level
            if not np.any(short):
                break
            level[short] += 1
    ids = np.arange(n, dtype=np.int64)
    for L in np.unique(level).tolist():
        c = c0 * R ** L
        q = ids[level <= L]
        qk, qe = _cell_entries(lo[q], hi[q], origin, c, q)
        mine = level[qe] == L
        order = np.argsort(qk[mine], kind="stable")
        mk, me = qk[mine][order], qe[mine][order]
        first = np.searchsorted(mk, qk, "left")
        cnt = np.searchsorted(mk, qk, "right") - first
        yield (None, None, cnt, None) if counts_only else (qe, first, cnt, me)


def _cell_entries(lo, hi, origin, c: float, ids):
    """``(cell keys, ids)``: one entry for every cell of size ``c`` (from ``origin``) that each box
    ``[lo, hi]``, no larger than ``c``, touches: at most 2 x 2 a box."""
    i0 = np.floor((lo - origin) / c).astype(np.int64)
    i1 = np.floor((hi - origin) / c).astype(np.int64)
    keys, out = [], []
    for dx in (0, 1):
        for dy in (0, 1):
            ok = (i0[:, 0] + dx <= i1[:, 0]) & (i0[:, 1] + dy <= i1[:, 1])
            keys.append(((i0[ok, 0] + dx) << 31) + (i0[ok, 1] + dy))
            out.append(ids[ok])
    return np.concatenate(keys), np.concatenate(out)


def edges_conflict(a, b, i, j, n, tol) -> bool:
    p, r = a[i], b[i] - a[i]
    q, s = a[j], b[j] - a[j]
    adjacent = (j == i + 1) or (i == 0 and j == n - 1)
    cross = r[0] * s[1] - r[1] * s[0]
    qp = q - p
    rr, ss = float(np.dot(r, r)), float(np.dot(s, s))
    if rr == 0 or ss == 0:
        return False
    eps = tol / math.sqrt(max(rr, ss))
    if abs(cross) <= 1e-12 * math.sqrt(rr * ss):
        # parallel: conflict only when collinear and overlapping beyond a shared corner
        if abs(qp[0] * r[1] - qp[1] * r[0]) > tol * math.sqrt(rr):
            return False
        t0 = float(np.dot(qp, r)) / rr
        t1 = t0 + float(np.dot(s, r)) / rr
        lo_, hi_ = min(t0, t1), max(t0, t1)
        overlap = min(1.0, hi_) - max(0.0, lo_)
        return overlap > eps
    t = (qp[0] * s[1] - qp[1] * s[0]) / cross
    u = (qp[0] * r[1] - qp[1] * r[0]) / cross
    if adjacent:
        # they share one corner; any other common point is a fold-back
        return False
    return -eps < t < 1 + eps and -eps < u < 1 + eps
