"""Agreement of sp's two plan checkers: the collision world (``sp check``, :func:`sp.check.check`) and
the exact oracle (``sp check --oracle exact``, :func:`sp.oracle.check_exact`).

    python benchmarks/oracle.py plans [--ata all|none|ID,ID,...] [--work out/oracle] [--limit 120]
                                      [--only NAME,...]
    python benchmarks/oracle.py run   [--work out/oracle] [--step-fraction 0.5] [--only NAME,...]
                                      [--exact-limit SECONDS] [--results benchmarks/results/oracle]

``plans`` makes the corpus with plain ``sp plan`` (one process each, ``--reproducible``; no
``--planner`` and no ``--tolerance``: the plans a user gets, with the default chain, the tolerance
ladder and the pairs' allowances; ``--time-limit`` ``--limit`` a part query and
``--plan-time-limit`` twice that, the process killed a minute later): every scene in ``scenes/``
(the blocks model also as an assembly and a repair, and as IGES; the bay; the threaded bolts of
``scenes/threaded/``, the one with interfering flanks included), the L slot once more with
RRTConnect alone (``--planner straight,rrtconnect``, the one expert chain: its path turns), and
the ATA rotational data (``../shared/data/ata-rotational``: the 8 ``general/`` assemblies, and the
puzzles ``doublealpha``, whose parts overlap as assembled, and ``mobius_light``), seed 1. A plan
already in ``--work`` is kept; ``plans.json`` there logs each ``sp plan``.

``run`` checks every plan of the corpus with both oracles, and tampered copies of each. A tamper
must make a physically different motion, measured, not assumed: where the tampered path puts the
part at a pose more than ``GAP`` (4) tolerances, as a point set (:func:`_gap`: the largest distance
of a vertex of the part at one pose from its surface at the other, exact point-to-triangle, so a
part symmetric under the change gives about 0), from where the valid path puts it, the motion
differs. Each tamper is tried on the steps with parts present, the step with the most first, and
applied to the first where the motion differs; where none does, the plan is reported "not
applicable: the tampered path is the same motion on every step" and not counted.

- ``shortcut``: a path of three or more poses cut to its first and last pose (through the wall of
  a slot, a rod, a maze); it differs where a removed pose lies more than ``GAP`` tolerances from
  the placement on the cut path (its poses and 32 samples a segment) nearest it by how far the
  part's vertices move (a straight path cut straight is the same motion). Where no such path
  differs, a two-pose path ends at 0.3 of its length (inside the assembly), which differs where
  the valid path's far pose does;
- ``quat-order``: each tampered pose's quaternion written ``x, y, z, w`` into the ``w, x, y, z``
  slots; on a turning path (an interior pose turns) its interior poses, else every pose of the
  path (then the path no longer starts at the assembled pose, and a placement with no turn becomes
  a half-turn about z through the origin: the same motion for a part symmetric under it, such as
  a ring on a rod along z, so another step is taken). The variant taken must also be invalid by a
  ground truth apart from both oracles: its path no longer starts (a removal) or ends (an
  insertion) where the part is placed, or it puts the part into a present part (points of the part
  pulled ``GAP`` tolerances inside it, and more than twice any allowance, lie inside the other by
  winding numbers, at its poses and along its segments). A turned path that still moves freely
  from the right place is a valid plan, not a tamper (ata_06397's interior poses so turned are);
- ``swap``: a step out of order (a disassembly's last removal first, an assembly's first insertion
  last, a repair's first two removals and their insertions exchanged). The motions are the
  valid ones; what changes is which parts are present (never the same plan; it can be a valid one
  where the two steps do not meet);
- ``push``: the part first moved twice what the contact rule lets it deepen a contact (twice the
  tolerance; for a part in a pair that overlaps by ``d`` as assembled, twice ``max(tolerance,
  ALLOWANCE_MARGIN * d)``, the rule's margin) against its way out, into what it rests on, along
  the direction that takes the most of its points (just inside its surface) into a present part,
  by winding numbers on the nominal meshes; not applicable where no direction takes any in. (Two
  tolerances is less than ``GAP``: the push is measured by what it enters, not by how far);
- ``wrong-hand``: every turn of a turning path made the other way about its own screw axis (a helix
  of the wrong hand where the turn also advances along the axis); a part symmetric about that axis
  with no thread is moved the same way, so it must differ at some pose as above.

Both oracles must accept every valid plan and reject every tampered one (a tampered motion that
differs can still be free of collisions: both then accept it, shown as "both accept"). Where they
disagree (on the plan, or on a step), the output shows the exact oracle's deepest overlap on that
step, the world's verdict at that pose, and the world's first collision with the exact oracle's
measure there. ``--exact-limit`` gives each exact check that many seconds in a forked child (the
exact oracle is slow on long turning paths near contact); one not finished has no verdict and is
counted neither way. The figures go to ``--results``.json and .md (rewritten after each plan, so an
interrupted run leaves what it did).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

DATA = ROOT.parent / "shared" / "data" / "ata-rotational"
ATA_GENERAL = ("06397", "07631", "08862", "09301", "11019", "11356", "11780", "16505")
ATA_PUZZLES = ("doublealpha", "mobius_light")

SCENES = [
    # name, scene, extra arguments of sp plan: none but the operation, so that each plan is the one
    # plain `sp plan` makes (the default chain, the tolerance ladder, the pairs' allowances)
    ("blocks_model", "scenes/blocks_model.sp", []),
    ("blocks_model_assembly", "scenes/blocks_model.sp", ["--op", "assembly"]),
    ("blocks_model_repair", "scenes/blocks_model.sp", ["--op", "repair", "--target", "inblock_1"]),
    ("l_slot", "scenes/l_slot.sp", []),
    # the one expert chain: RRTConnect alone, whose path turns where the default's slides
    ("l_slot_rrtconnect", "scenes/l_slot.sp", ["--planner", "straight,rrtconnect", "--seed", "1"]),
    ("maze", "scenes/maze.sp", []),
    ("bent_rod", "scenes/bent_rod.sp", []),
    ("rotation_key", "scenes/rotation_key.sp", []),
    ("reach_faces", "scenes/reach_faces.sp", []),
    ("blocks_model_igs", "scenes/blocks_model.igs", []),
    ("bay", "scenes/bay.sp", []),
    # threaded bolts in nuts: unscrewed along a helix
    ("bolt_nut_rh", "scenes/threaded/bolt_nut_rh/scene.toml", []),
    ("bolt_nut_lh_flange", "scenes/threaded/bolt_nut_lh_flange/scene.toml", []),
    ("bolt_nut_rh_interfering", "scenes/threaded/bolt_nut_rh_interfering/scene.toml", []),
]


def _sp() -> str:
    exe = Path(sys.executable).parent / "sp"
    return str(exe) if exe.exists() else "sp"


def _load_avg() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


# ------------------------------------------------------------------------------------------- plans


def corpus(work: Path, ata) -> list[dict]:
    """The corpus' entries: name, scene file, plan file, the sp plan arguments."""
    out = [{"name": n, "scene": str(ROOT / s), "plan": str(work / f"{n}.json"), "args": a} for n, s, a in SCENES]
    for kind, ids in (("general", ATA_GENERAL), ("puzzle", ATA_PUZZLES)):
        for i in ids:
            if ata is not None and i not in ata:
                continue
            folder = DATA / kind / i
            out.append({"name": f"ata_{i}", "scene": str(work / f"ata_{i}" / "scene.toml"), "ata": str(folder),
                        "plan": str(work / f"ata_{i}.json"),
                        "args": ["--seed", "1"]})
    return out


def make_plans(args) -> int:
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    ata = None if args.ata == "all" else (set() if args.ata == "none" else set(args.ata.split(",")))
    entries = corpus(work, ata)
    only = set(args.only.split(",")) if args.only else None
    # the log of the plans kept from an earlier run
    old = json.loads((work / "plans.json").read_text()).get("log", []) if (work / "plans.json").exists() else []
    made = {x["name"]: x for x in old}
    for e in entries:
        if only and e["name"] not in only:
            continue
        if Path(e["plan"]).exists():
            print(f"{e['name']}: kept {e['plan']}")
            continue
        if "ata" in e:
            if not Path(e["ata"]).is_dir():
                print(f"{e['name']}: no data at {e['ata']}; left out")
                continue
            from sp.formats.meshdir import import_ata
            import_ata(Path(e["ata"]), Path(e["scene"]).parent)
        # each part query gets --limit, the whole plan twice that; the process a minute more (it
        # writes its best partial plan when the plan's budget is spent)
        cmd = [_sp(), "-q", "plan", e["scene"], "-o", e["plan"], "--reproducible", *e["args"],
               "--time-limit", f"{args.limit:g}", "--plan-time-limit", f"{2 * args.limit:g}"]
        t0 = time.time()
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=2 * args.limit + 60)
            rc = r.returncode
        except subprocess.TimeoutExpired:
            rc = "timeout"
        dt = time.time() - t0
        print(f"{e['name']}: rc {rc}, {dt:.1f} s: {' '.join(cmd[2:])}")
        made[e["name"]] = {"name": e["name"], "rc": rc, "seconds": round(dt, 2), "command": cmd[2:],
                           "stderr": (r.stderr.strip().splitlines()[-3:] if rc != "timeout" else [])}
        if rc not in (0, 2) and Path(e["plan"]).exists():
            Path(e["plan"]).unlink()
        _write_log(work, entries, made)
    _write_log(work, entries, made)
    return 0


def _write_log(work, entries, made):
    log = [made[x["name"]] for x in entries if x["name"] in made]
    (work / "plans.json").write_text(json.dumps({"entries": entries, "log": log}, indent=1))


# ---------------------------------------------------------------------------------------- tampering


def _present_counts(plan, names) -> list[int]:
    from sp.oracle import present_before
    return [len(present_before(plan, names, k) - set(s.parts)) for k, s in enumerate(plan.steps, 1)]


def _order(plan, names, ok) -> list[int]:
    """The indices of the steps that ``ok(step)`` accepts and that have parts present, the step with
    the most parts present first (then the earlier)."""
    counts = _present_counts(plan, names)
    return sorted((k for k, s in enumerate(plan.steps) if ok(s) and counts[k] > 0), key=lambda k: (-counts[k], k))


def _busiest(plan, names, ok) -> int | None:
    """The index of the step with the most parts present among those ``ok(step)`` accepts."""
    o = _order(plan, names, ok)
    return o[0] if o else None


def _with_path(plan, k, path, planner_note=None):
    steps = list(plan.steps)
    steps[k] = replace(steps[k], path=np.asarray(path, dtype=float))
    return replace(plan, steps=tuple(steps))


def _angle(q) -> float:
    """The rotation angle (radians, in [0, pi]) of quaternion ``q`` ``[w, x, y, z]``."""
    q = np.asarray(q, float)
    return 2.0 * math.acos(min(1.0, abs(float(q[0])) / float(np.linalg.norm(q))))


def _turns(q) -> bool:
    return _angle(q) > 1e-9


# ------------------------------------------------------------- is a tampered path a different motion?

GAP = 4.0
"""A tampered pose is a different placement of the part where the part there and the part at the
valid pose, as point sets, lie more than ``GAP`` tolerances apart (see :func:`_gap`)."""

_Q_POINTS = 300
"""At most this many of the part's vertices are the query points of :func:`_gap`."""


class _Shape:
    """A part's nominal surface for :func:`_gap`: its mesh (CSG meshed with chords within
    ``tol / 8``), query points (vertices), and a k-d tree of points on the surface."""

    def __init__(self, part, tol: float, thr: float):
        from scipy.spatial import cKDTree
        v, f = _mesh_of(part, tol)
        self.tri = v[f]
        rng = np.random.default_rng(0)
        self.q = v if len(v) <= _Q_POINTS else v[rng.choice(len(v), _Q_POINTS, replace=False)]
        area = 0.5 * np.linalg.norm(np.cross(self.tri[:, 1] - self.tri[:, 0], self.tri[:, 2] - self.tri[:, 0]), axis=1)
        n = int(np.clip(area.sum() / (0.5 * thr) ** 2, 2000, 100_000))
        pick = rng.choice(len(f), n, p=area / area.sum()) if area.sum() > 0 else np.zeros(0, int)
        r1, r2 = rng.random((2, n))
        a, b = np.sqrt(r1)[:, None], r2[:, None]
        t = self.tri[pick]
        pts = (1 - a) * t[:, 0] + a * (1 - b) * t[:, 1] + a * b * t[:, 2]
        self.tree = cKDTree(np.vstack([v, pts]))

    def far(self, w, thr: float) -> float:
        """The largest distance of points ``w`` (the part's frame) from the surface if it is more
        than ``thr`` (exact, point to triangle), else a bound at most ``thr``."""
        from trimesh.triangles import closest_point
        ds = self.tree.query(w)[0]  # to surface points: never less than to the surface
        if ds.max() <= thr:
            return float(ds.max())
        worst = 0.0
        for i in np.argsort(-ds):
            if ds[i] <= thr:
                break
            d = float(np.linalg.norm(closest_point(self.tri, np.repeat(w[i][None], len(self.tri), 0)) - w[i],
                                     axis=1).min())
            worst = max(worst, d)
            if d > thr:
                return d  # one point off the surface is enough: a different placement
        return worst


def _placed(x, pose) -> np.ndarray:
    from sp.oracle import quat_rotation
    return x @ quat_rotation(pose[3:7]).T + np.asarray(pose[:3], float)


def _unplaced(y, pose) -> np.ndarray:
    from sp.oracle import quat_rotation
    return (y - np.asarray(pose[:3], float)) @ quat_rotation(pose[3:7])


def _gap(shape: _Shape, pa, pb, thr: float) -> float:
    """How far apart the part at pose ``pa`` and at ``pb`` lie as point sets: the largest distance
    of a vertex of either from the other's surface (exact where it is more than ``thr``), so that a
    part symmetric under the rotation from ``pa`` to ``pb`` (a bolt turned about its axis) gives
    about 0 though each vertex moved. First the distance each vertex moved (never less): at most
    ``thr``, the placements are the same."""
    xa, xb = _placed(shape.q, pa), _placed(shape.q, pb)
    moved = float(np.linalg.norm(xa - xb, axis=1).max())
    if moved <= thr:
        return moved
    d = shape.far(_unplaced(xa, pb), thr)
    return d if d > thr else max(d, shape.far(_unplaced(xb, pa), thr))


_SHAPES: dict = {}
"""The shapes of the plan being tampered (cleared for each plan of the corpus)."""


def _shapes(plan, asm, k) -> list[tuple[str, _Shape]]:
    cache = _SHAPES
    thr = GAP * plan.tolerance
    out = []
    for name in plan.steps[k].parts:
        key = (name, plan.tolerance)
        if key not in cache:
            cache[key] = _Shape(asm.part(name), plan.tolerance, thr)
        out.append((name, cache[key]))
    return out


def _different(plan, asm, k, pairs) -> str | None:
    """``None`` where at each pair ``(valid pose, tampered pose)`` every part of step ``k`` lies
    within ``GAP`` tolerances of where the valid pose puts it (the same placement), else the
    first pose that differs and by how much (in tolerances)."""
    thr = GAP * plan.tolerance
    for i, (pa, pb) in pairs:
        for name, sh in _shapes(plan, asm, k):
            g = _gap(sh, pa, pb, thr)
            if g > thr:
                return f"pose {i + 1}: {name} {g / plan.tolerance:.3g} x tolerance off the valid placement"
    return None


def _nearest_on(path, pose, shape, n=32):
    """The pose on ``path`` (its poses, and ``n`` samples a segment) whose placement of the
    part's vertices is nearest that of ``pose`` (the distance each vertex moves)."""
    from sp.oracle import interpolate
    cands = np.vstack([interpolate(a, b, np.linspace(0, 1, n + 1)) for a, b in zip(path[:-1], path[1:])])
    x = _placed(shape.q, pose)
    best = min(range(len(cands)), key=lambda j: float(np.linalg.norm(_placed(shape.q, cands[j]) - x, axis=1).max()))
    return cands[best]


def _same_as_note(what, k, note):
    return f"{what}; {note}" if note else what


def t_shortcut(plan, asm):
    """A path of three or more poses cut to its first and last; if the cut path passes within
    ``GAP`` tolerances of every removed pose's placement (a straight path), the next step; else a
    two-pose path ending at 0.3 of its first segment."""
    names = asm.names
    if not _order(plan, names, lambda s: True):
        return None, "no step with parts present"
    for k in _order(plan, names, lambda s: len(s.path) >= 3):
        p = plan.steps[k].path
        new = [p[0], p[-1]]
        pairs = [(i, (p[i], _nearest_on(new, p[i], sh))) for i in range(1, len(p) - 1)
                 for _, sh in _shapes(plan, asm, k)[:1]]
        note = _different(plan, asm, k, pairs)
        if note:
            return _with_path(plan, k, new), f"step {k + 1}: {len(p)} poses cut to the first and last ({note})"
    from sp.oracle import interpolate
    for k in _order(plan, names, lambda s: True):
        p = plan.steps[k].path
        a, b = (p[0], p[1]) if plan.steps[k].action == "remove" else (p[-1], p[-2])
        mid = interpolate(a, b, [0.3])[0]
        new = [a, mid] if plan.steps[k].action == "remove" else [mid, a]
        note = _different(plan, asm, k, [(1, (b, mid))])
        if note:
            return _with_path(plan, k, new), f"step {k + 1}: ends at 0.3 of its first segment ({note})"
    return None, "the tampered path is the same motion on every step"


def _xyzw(p):
    p = np.array(p, dtype=float)
    p[3:7] = [p[4], p[5], p[6], p[3]]
    return p


def _inner_points(part, tol, depth, n=400):
    """Up to ``n`` of the part's vertices (nominal mesh), each pulled ``depth`` inside along its
    normal: a point that lies inside another part marks an overlap at least that deep there."""
    v, f = _mesh_of(part, tol)
    tri = v[f]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    vn = np.zeros_like(v)
    for c in range(3):
        np.add.at(vn, f[:, c], fn)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
    rng = np.random.default_rng(0)
    pick = np.arange(len(v)) if len(v) <= n else rng.choice(len(v), n, replace=False)
    return v[pick] - depth * vn[pick]


def _enters(plan, asm, k, path, idx) -> str | None:
    """Whether the tampered ``path`` of step ``k`` puts its part into a part present then, at a
    pose of ``idx`` or on a segment next to one (sampled so that no point of the part moves more
    than a quarter of its smallest extent between samples, at most 64 a segment), by more than
    ``GAP`` tolerances and more than twice any allowance of the plan: points of the part pulled
    that deep inside it lie inside the other's nominal mesh (winding numbers). A ground truth apart
    from both oracles: such a pose is a collision."""
    from sp.oracle import interpolate, present_before
    s = plan.steps[k]
    if len(s.parts) != 1:
        return None
    tol = plan.tolerance
    depth = max([GAP * tol] + [2.0 * d for _a, _b, d in plan.allowances])
    part = asm.part(s.part)
    pts = _inner_points(part, tol, depth)
    v, _f = _mesh_of(part, tol)
    extent = float(np.min(v.max(axis=0) - v.min(axis=0)))
    reach = float(np.max(np.linalg.norm(v, axis=1)))
    others = [(o, *_mesh_of(asm.part(o), tol)) for o in sorted(present_before(plan, asm.names, k + 1) - {s.part})]
    path = np.asarray(path, dtype=float)
    segs = sorted({j for i in idx for j in (i - 1, i) if 0 <= j < len(path) - 1})
    poses = [(i, path[i]) for i in idx]
    for j in segs:
        a, b = path[j], path[j + 1]
        travel = float(np.linalg.norm(b[:3] - a[:3])) + _angle(_qmul(b[3:7], a[3:7] * [1, -1, -1, -1])) * reach
        n = int(min(64, max(2, math.ceil(travel / max(0.25 * extent, 1e-12)))))
        poses += [(j, x) for x in interpolate(a, b, np.linspace(0.0, 1.0, n + 1)[1:-1])]
    for i, pose in poses:
        moved = _placed(pts, pose)
        for o, ov, of in others:
            near = np.all((moved >= ov.min(axis=0)) & (moved <= ov.max(axis=0)), axis=1)
            if near.any():
                n_in = int(np.sum(_winding(moved[near], ov, of) > 0.75))
                if n_in:
                    return (f"near pose {i + 1}: {n_in} of {len(pts)} points of {s.part} "
                            f"{depth / tol:.3g} x tolerance deep inside {o}")
    return None


def t_quat_order(plan, asm):
    """Quaternions written ``x, y, z, w`` where ``w, x, y, z`` belongs: on a turning path its
    interior poses, else (or where that enters nothing) every pose of the path; the first step
    (most parts present first) where a tampered pose puts the part more than ``GAP`` tolerances
    (as a point set) from where the valid pose puts it, *and* either off the part's placement at
    the path's placed end (a jump the format forbids) or into a present part (:func:`_enters`): a
    tampered rotation that still moves freely from the right place is a valid plan, not a tamper."""
    names = asm.names
    turning = set(_order(plan, names, lambda s: len(s.path) >= 3 and any(_turns(p[3:7]) for p in s.path[1:-1])))
    order = [k for k in _order(plan, names, lambda s: True) if k in turning] + \
            [k for k in _order(plan, names, lambda s: True) if k not in turning]
    if not order:
        return None, "no step with parts present"
    free = None
    for k in order:
        p = plan.steps[k].path
        variants = []
        if k in turning:
            variants.append(([p[0]] + [_xyzw(x) for x in p[1:-1]] + [p[-1]], range(1, len(p) - 1),
                             "interior poses' quaternions as x,y,z,w"))
        variants.append(([_xyzw(x) for x in p], range(len(p)),
                         "every pose's quaternion as x,y,z,w" + ("" if k in turning else " (no interior pose turns)")))
        # the end of the path where the part is placed (a removal's first pose, an insertion's last)
        placed = 0 if plan.steps[k].action == "remove" else len(p) - 1
        for new, idx, what in variants:
            note = _different(plan, asm, k, [(i, (p[i], new[i])) for i in idx])
            if not note:
                continue
            moved = placed in idx and _different(plan, asm, k, [(placed, (p[placed], new[placed]))])
            why = ("the path no longer starts where the part is" if plan.steps[k].action == "remove" else
                   "the path no longer ends where the part goes") if moved else _enters(plan, asm, k, new, list(idx))
            if why:
                return _with_path(plan, k, new), f"step {k + 1}: {what} ({note}; {why})"
            free = free or f"step {k + 1}: {what} moves freely ({note})"
    if free:
        return None, f"no tampered path enters a present part (first: {free})"
    return None, "the tampered path is the same motion on every step"


def t_swap(plan, asm):
    steps = list(plan.steps)
    if len(steps) < 2:
        return None, f"{'one step' if steps else 'no step'}"
    if plan.operation == "disassembly":
        steps = [steps[-1]] + steps[:-1]
        what = f"last removal ({'/'.join(plan.steps[-1].parts)}) first"
    elif plan.operation == "assembly":
        steps = steps[1:] + [steps[0]]
        what = f"first insertion ({'/'.join(plan.steps[0].parts)}) last"
    else:
        rem = [k for k, s in enumerate(steps) if s.action == "remove"]
        ins = [k for k, s in enumerate(steps) if s.action == "insert"]
        if len(rem) < 2:
            return None, "a repair of one removal"
        a, b = rem[0], rem[1]
        steps[a], steps[b] = steps[b], steps[a]
        ia, ib = ins[-1], ins[-2]
        steps[ia], steps[ib] = steps[ib], steps[ia]
        what = "the first two removals (and their insertions) exchanged"
    return replace(plan, steps=tuple(steps)), what


def _winding(points, v, f) -> np.ndarray:
    """The generalised winding number of each point with respect to the closed mesh ``(v, f)``
    (solid angles, Van Oosterom and Strackee): about 1 inside, 0 outside. Used only to aim the
    ``push`` tamper (a third method, apart from both oracles)."""
    out = np.zeros(len(points))
    tri = v[f]
    for i0 in range(0, len(points), 64):
        P = points[i0:i0 + 64]
        a, b, c = (tri[None, :, k, :] - P[:, None, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        det = np.einsum("pij,pij->pi", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("pij,pij->pi", a, b) * lc + np.einsum("pij,pij->pi", b, c) * la
               + np.einsum("pij,pij->pi", c, a) * lb)
        out[i0:i0 + 64] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


def _mesh_of(part, tol):
    from sp.mesh import Tessellation, part_mesh
    m = part_mesh(part, tess=Tessellation(chord_rel=math.inf, chord_abs=tol / 8))
    return np.asarray(m.vertices, float), np.asarray(m.faces, int)


def t_push(plan, asm):
    """The part moved into a neighbour by twice what the contact rule lets it deepen a contact,
    before its path: along the axis direction (or against its way out) that takes the most of its
    vertices inside a present part (by winding numbers on the nominal meshes)."""
    from sp.oracle import allowed_overlap, present_before
    names = asm.names
    counts = _present_counts(plan, names)
    order = sorted(range(len(plan.steps)), key=lambda k: (-counts[k], k))
    tol = plan.tolerance
    for k in order:
        s = plan.steps[k]
        if counts[k] == 0 or len(s.parts) != 1:
            continue
        path = s.path if s.action == "remove" else s.path[::-1]
        dirs = []
        for a, b in zip(path[:-1], path[1:]):
            d = b[:3] - a[:3]
            if np.linalg.norm(d) > 0:
                dirs.append(-d / np.linalg.norm(d))
                break
        dirs += [sg * e for e in np.eye(3) for sg in (1.0, -1.0)]
        # points just inside the part's surface (vertices pulled in by tol/2 along their normals): a
        # push along a face leaves them off the neighbour's face, a push into it takes them inside
        pts = _inner_points(asm.part(s.part), tol, 0.5 * tol)
        # twice the rule's slack: the tolerance, or the margin of a pair that overlaps as assembled
        push = 2.0 * max([tol] + [allowed_overlap(d, tol) - d for a, b, d in plan.allowances if s.part in (a, b)])
        others = [_mesh_of(asm.part(o), tol) for o in sorted(present_before(plan, names, k + 1) - {s.part})]
        best, best_u = 0, None
        for u in dirs:
            moved = pts + push * u
            inside = np.zeros(len(pts), bool)
            for ov, of in others:
                near = np.all((moved >= ov.min(axis=0)) & (moved <= ov.max(axis=0)), axis=1)
                if near.any():
                    inside[near] |= _winding(moved[near], ov, of) > 0.75  # on a face: 1/2
            n_in = int(inside.sum())
            if n_in > best:
                best, best_u = n_in, u
        if best_u is None:
            continue
        pushed = np.array(path[0], dtype=float)
        pushed[:3] += push * best_u
        new = [path[0], pushed] + list(path[1:])
        if s.action == "insert":
            new = new[::-1]
        return _with_path(plan, k, new), (f"step {k + 1}: first moved {push / tol:.3g} x tolerance along "
                                          f"[{', '.join(f'{x:.3g}' for x in best_u)}] ({best} of {len(pts)} "
                                          "sampled points then inside a neighbour)")
    return None, "no step whose part a push of twice the rule's slack takes into a neighbour"


def _quat_of_axis_angle(u, th) -> np.ndarray:
    return np.concatenate([[math.cos(th / 2)], math.sin(th / 2) * np.asarray(u, float)])


def _axis_angle(q):
    """``(unit axis, angle in [0, pi])`` of the rotation of quaternion ``q`` ``[w, x, y, z]``."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    th = 2 * math.atan2(s, q[0])
    return (q[1:] / s if s > 0 else np.array([0.0, 0, 1])), th


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _wrong_hand_path(path):
    from sp.oracle import quat_rotation
    new = [np.array(path[0], dtype=float)]
    screw = False
    qn, tn = np.asarray(path[0][3:7], float), path[0][:3].copy()
    for a, b in zip(path[:-1], path[1:]):
        # the segment's relative motion x -> R x + t, a screw about the line through c along u
        qrel = _qmul(b[3:7], a[3:7] * [1, -1, -1, -1])
        R = quat_rotation(qrel)
        t = b[:3] - R @ a[:3]
        u, th = _axis_angle(qrel)
        h = float(t @ u)
        if th > 1e-9:
            c = np.linalg.lstsq(np.eye(3) - R, t - h * u, rcond=None)[0]
            q2 = _quat_of_axis_angle(u, -th)          # the same turn the other way
            R2 = quat_rotation(q2)
            t2 = (np.eye(3) - R2) @ c + h * u
            screw = screw or abs(h) > 1e-9
        else:
            q2, R2, t2 = qrel, R, t
        qn, tn = _qmul(q2, qn), R2 @ tn + t2
        qn = qn / np.linalg.norm(qn)
        if qn[0] < 0:
            qn = -qn
        new.append(np.concatenate([tn, qn]))
    return new, screw


def t_wrong_hand(plan, asm):
    """Every turn of a turning path made the other way about its own screw axis (a helix of the
    other hand where it also advances); the first step (most parts present first) where some pose
    then puts the part more than ``GAP`` tolerances from its valid placement (a part symmetric about
    the axis, turned with no thread, is the same motion either way)."""
    order = _order(plan, asm.names, lambda s: any(_turns(p[3:7]) for p in s.path))
    if not order:
        return None, "no turning step"
    for k in order:
        path = plan.steps[k].path
        new, screw = _wrong_hand_path(path)
        note = _different(plan, asm, k, [(i, (path[i], new[i])) for i in range(1, len(path))])
        if note:
            return _with_path(plan, k, new), (f"step {k + 1}: every turn the other way "
                                              f"({'a helix' if screw else 'no screw'}; {note})")
    return None, "the tampered path is the same motion on every step"



TAMPERS = {"shortcut": t_shortcut, "quat-order": t_quat_order, "swap": t_swap, "push": t_push,
           "wrong-hand": t_wrong_hand}


# ------------------------------------------------------------------------------------------ checking


def explain(asm, plan, d, world_tol, ex) -> list[str]:
    """The poses and the two measurements for a disagreement (as ``sp check --oracle both``)."""
    from sp import oracle as eo
    from sp.geometry import interpolate
    from sp.mesh import Tessellation
    from sp.world import World
    if d.step is None:
        return []
    world = World(asm, tolerance=world_tol, resolution_scale=0.25,
                  tessellation=Tessellation(chord_rel=math.inf, chord_abs=world_tol / 16))
    s = plan.steps[d.step - 1]
    world.set_present(eo.present_before(plan, asm.names, d.step) - set(s.parts))
    out = []
    for o in d.deepest[:3]:
        hit = world.collisions(o.part, np.array(o.pose))
        out.append(f"exact's deepest: {o.line()}; world there: "
                   + (f"collides with {', '.join(sorted(hit))}" if hit else "free"))
    for part in s.parts:
        for j, (a, b) in enumerate(zip(s.path[:-1], s.path[1:]), 1):
            mc = world.check_motion(part, a, b)
            if mc.valid:
                continue
            pose = interpolate(a, b, mc.last_valid)
            ov = eo.overlaps_at(asm, part, sorted(mc.blockers), pose, ex.tolerance)
            out.append(f"world's first collision: {part} with {', '.join(sorted(mc.blockers))} at segment {j}, "
                       f"s~{mc.last_valid:.4f}, pose [{', '.join(f'{x:.6g}' for x in pose)}]; exact there: "
                       + ", ".join(f"{kk} {v:.4g}" for kk, v in ov.items()))
            break
    return out


def _exact(asm, plan, step_fraction, limit):
    """``("ok", report)``, ``("timeout", None)`` or ``("error", message)``: the exact check in a
    forked child (:func:`sp.check.check_exact_within`), given ``limit`` seconds (``None``: no
    limit, in this process)."""
    from sp import oracle as eo
    from sp.check import NoVerdict, check_exact_within
    try:
        if limit is None:
            return "ok", eo.check_exact(asm, plan, step_fraction=step_fraction)
        rep = check_exact_within(asm, plan, limit, step_fraction=step_fraction)
    except Exception as ex:  # noqa: BLE001 - reported in the table
        return "error", f"{type(ex).__name__}: {ex}"
    return ("timeout", None) if isinstance(rep, NoVerdict) else ("ok", rep)


def check_one(asm, plan, step_fraction, exact_limit=None):
    from sp import oracle as eo
    from sp.check import check
    t0 = time.time()
    w = check(asm, plan)
    tw = time.time() - t0
    t0 = time.time()
    kind, e = _exact(asm, plan, step_fraction, exact_limit)
    te = time.time() - t0
    common = {"world_ok": w.ok, "world_problems": list(w.problems), "world_checks": w.checks,
              "world_resolution": w.resolution, "world_seconds": round(tw, 2), "exact_seconds": round(te, 2)}
    if kind != "ok":
        # no verdict: not counted as accepted or rejected
        why = f"not finished within {exact_limit:g} s" if kind == "timeout" else f"could not check: {e}"
        return {**common, "exact_ok": None, "exact_problems": [why], "exact_poses": 0, "exact_swept": 0,
                "exact_intersections": 0, "exact_step": None, "exact_step_fraction": step_fraction,
                "tolerance": plan.tolerance, "assembled_overlaps": {}, "deepest": None, "disagreements": []}
    dis = eo.compare(w.problems, e)
    rows = []
    for d in dis:
        rows.append({"step": d.step, "world": list(d.world), "exact": list(d.exact),
                     "explain": explain(asm, plan, d, w.tolerance, e)})
    deepest = max((o for o in e.worst), key=lambda o: o.measured / o.allowed, default=None)
    return {
        **common, "exact_ok": e.ok, "exact_problems": list(e.problems),
        "exact_poses": e.poses, "exact_swept": e.swept, "exact_intersections": e.intersections,
        "exact_step": e.step, "exact_step_fraction": e.step_fraction, "tolerance": e.tolerance,
        "assembled_overlaps": {f"{a}|{b}": v for (a, b), v in e.assembled.items()},
        "deepest": None if deepest is None else deepest.line(),
        "disagreements": rows,
    }


def run(args) -> int:
    from sp.errors import SpError
    from sp.formats import load
    from sp.plan import Plan
    work = Path(args.work)
    meta = json.loads((work / "plans.json").read_text()) if (work / "plans.json").exists() else None
    entries = corpus(work, None)
    only = set(args.only.split(",")) if args.only else None
    results = []
    t_start = time.time()
    loads = [_load_avg()]
    for e in entries:
        if only and e["name"] not in only:
            continue
        if not Path(e["plan"]).exists():
            print(f"{e['name']}: no plan (run `plans` first, or it failed); left out")
            continue
        try:
            asm = load(e["scene"])
            plan = Plan.load(e["plan"])
        except SpError as ex:
            print(f"{e['name']}: {ex}; left out")
            continue
        _SHAPES.clear()
        variants = [("valid", plan, "as planned")]
        for tname, fn in TAMPERS.items():
            tp, what = fn(plan, asm)
            if tp is None:
                print(f"{e['name']} {tname}: not applicable ({what})")
                results.append({"plan": e["name"], "variant": tname, "applicable": False, "what": what})
                continue
            variants.append((tname, tp, what))
        for vname, p, what in variants:
            r = check_one(asm, p, args.step_fraction, args.exact_limit or None)
            r.update({"plan": e["name"], "variant": vname, "applicable": True, "what": what,
                      "steps": len(p.steps), "complete": p.complete})
            results.append(r)
            loads.append(_load_avg())
            expect = vname == "valid"
            flag = "" if (r["world_ok"] == expect and r["exact_ok"] == expect) else "  <-- "
            if r["exact_ok"] is None:
                flag += "exact: " + r["exact_problems"][0] + ("" if r["world_ok"] == expect else "; world wrong")
            elif r["world_ok"] != r["exact_ok"]:
                flag += "DISAGREE"
            elif r["world_ok"] != expect:
                flag += "both accept" if r["world_ok"] else "both reject"
            ex = "n/a " if r["exact_ok"] is None else ("ok  " if r["exact_ok"] else "FAIL")
            print(f"{e['name']:<24} {vname:<11} world {'ok  ' if r['world_ok'] else 'FAIL'} ({r['world_seconds']:.1f} s, "
                  f"{r['world_checks']} checks)  exact {ex} ({r['exact_seconds']:.1f} s, "
                  f"{r['exact_poses']} poses, {r['exact_swept']} swept){flag}", flush=True)
            for d in r["disagreements"]:
                print(f"    disagreement at {'the plan' if d['step'] is None else 'step ' + str(d['step'])}:")
                for ln in d["world"]:
                    print(f"      world: {ln}")
                for ln in d["exact"]:
                    print(f"      exact: {ln}")
                for ln in d["explain"]:
                    print(f"      {ln}")
        write(args, results, t_start, loads, meta, final=False)  # what is done so far
    summary = write(args, results, t_start, loads, meta, final=True)
    print(json.dumps({k: v for k, v in summary.items() if k != "plan_log"}, indent=1))
    print(f"wrote {Path(args.results).with_suffix('.json')} and {Path(args.results).with_suffix('.md')}")
    return 0


def write(args, results, t_start, loads, meta, final: bool) -> dict:
    summary = summarise(results)
    summary.update({"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                    "seconds": round(time.time() - t_start, 1), "load_min": round(min(loads), 2),
                    "load_max": round(max(loads), 2), "step_fraction": args.step_fraction,
                    "exact_limit": args.exact_limit or None, "only": args.only, "finished": final,
                    "plan_log": meta["log"] if meta else []})
    out = Path(args.results)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps({"summary": summary, "results": results}, indent=1) + "\n")
    out.with_suffix(".md").write_text(markdown(summary, results))
    return summary


def summarise(results) -> dict:
    done = [r for r in results if r.get("applicable")]
    valid = [r for r in done if r["variant"] == "valid"]
    tampered = [r for r in done if r["variant"] != "valid"]
    by_kind = {}
    for t in TAMPERS:
        rs = [r for r in tampered if r["variant"] == t]
        by_kind[t] = {"plans": len(rs), "world_rejected": sum(not r["world_ok"] for r in rs),
                      "exact_rejected": sum(r["exact_ok"] is False for r in rs),
                      "exact_unfinished": sum(r["exact_ok"] is None for r in rs),
                      "not_applicable": sum(1 for r in results if r["variant"] == t and not r.get("applicable"))}
    return {
        "plans": len(done), "valid_plans": len(valid), "tampered_plans": len(tampered),
        "valid_accepted_world": sum(r["world_ok"] for r in valid),
        "valid_accepted_exact": sum(r["exact_ok"] is True for r in valid),
        "valid_unfinished_exact": sum(r["exact_ok"] is None for r in valid),
        "tampered_rejected_world": sum(not r["world_ok"] for r in tampered),
        "tampered_rejected_exact": sum(r["exact_ok"] is False for r in tampered),
        "tampered_unfinished_exact": sum(r["exact_ok"] is None for r in tampered),
        "plan_verdict_disagreements": sum(r["exact_ok"] is not None and r["world_ok"] != r["exact_ok"] for r in done),
        "step_disagreements": sum(len(r["disagreements"]) for r in done),
        "exact_poses": sum(r["exact_poses"] for r in done),
        "exact_swept": sum(r["exact_swept"] for r in done),
        "exact_intersections": sum(r["exact_intersections"] for r in done),
        "world_checks": sum(r["world_checks"] for r in done),
        "world_seconds": round(sum(r["world_seconds"] for r in done), 1),
        "exact_seconds": round(sum(r["exact_seconds"] for r in done), 1),
        "corpus": sorted({r["plan"] for r in done}),
        "by_tamper": by_kind,
    }


def markdown(s, results) -> str:
    opts = "".join(f" --{k.replace('_', '-')} {s[k]:g}" if isinstance(s[k], float) else f" --{k} {s[k]}"
                   for k in ("only", "exact_limit") if s.get(k))
    unf = lambda n: f" ({n} not finished)" if n else ""  # noqa: E731
    L = ["# Two oracles, one corpus: `sp check` (world) against `sp check --oracle exact`", "",
         f"`python benchmarks/oracle.py run{opts}` on {s['date']}, {s['seconds']} s, load {s['load_min']} to "
         f"{s['load_max']}{'' if s.get('finished', True) else ' (INTERRUPTED: the plans done so far)'}. "
         f"Exact oracle: no point of a moving part moves more than {s['step_fraction']:g} "
         "of the plan's tolerance between two samples (translated segments: the volume the part sweeps)"
         + (f"; each exact check given {s['exact_limit']:g} s (one not finished in that time has no verdict and "
            "is counted neither way)" if s.get("exact_limit") else "") + ".", "",
         f"Corpus ({len(s['corpus'])} plans): {', '.join(s['corpus'])}.", "",
         "| | plans | world | exact |", "|---|---|---|---|",
         f"| valid plans accepted | {s['valid_plans']} | {s['valid_accepted_world']} | {s['valid_accepted_exact']}"
         f"{unf(s['valid_unfinished_exact'])} |",
         f"| tampered plans rejected | {s['tampered_plans']} | {s['tampered_rejected_world']} | "
         f"{s['tampered_rejected_exact']}{unf(s['tampered_unfinished_exact'])} |"]
    for t, b in s["by_tamper"].items():
        L.append(f"| - {t} ({b['not_applicable']} not applicable) | {b['plans']} | {b['world_rejected']} | "
                 f"{b['exact_rejected']}{unf(b['exact_unfinished'])} |")
    L += [f"| poses / checks | | {s['world_checks']} collision checks | {s['exact_poses']} poses sampled, "
          f"{s['exact_swept']} sweeps, {s['exact_intersections']} exact intersections |",
          f"| seconds | | {s['world_seconds']} | {s['exact_seconds']} |", "",
          f"Disagreements: {s['plan_verdict_disagreements']} plans, {s['step_disagreements']} steps.", "",
          "| plan | variant | tamper | world | exact | tolerance | exact step | exact's deepest overlap |",
          "|---|---|---|---|---|---|---|---|"]
    for r in results:
        if not r.get("applicable"):
            L.append(f"| {r['plan']} | {r['variant']} | not applicable: {r['what']} | | | | | |")
            continue
        w = "ok" if r["world_ok"] else "rejects: " + "; ".join(r["world_problems"])[:160]
        e = ("no verdict: " + r["exact_problems"][0] if r["exact_ok"] is None else
             "ok" if r["exact_ok"] else "rejects: " + "; ".join(r["exact_problems"])[:160])
        es = "" if r["exact_step"] is None else f"{r['exact_step']:.3g}"
        L.append(f"| {r['plan']} | {r['variant']} | {r['what']} | {w} | {e} | {r['tolerance']:.4g} | "
                 f"{es} | {(r['deepest'] or '')[:140]} |")
    dis = [(r, d) for r in results if r.get("applicable") for d in r["disagreements"]]
    if dis:
        L += ["", "## Disagreements", ""]
        for r, d in dis:
            L.append(f"- {r['plan']} {r['variant']}, {'the plan' if d['step'] is None else 'step ' + str(d['step'])}:")
            for ln in d["world"]:
                L.append(f"  - world: {ln}")
            for ln in d["exact"]:
                L.append(f"  - exact: {ln}")
            for ln in d["explain"]:
                L.append(f"  - {ln}")
    if s.get("plan_log"):
        L += ["", "## Plans made", ""]
        for p in s["plan_log"]:
            L.append(f"- {p['name']}: rc {p['rc']}, {p['seconds']} s: `sp {' '.join(p['command'])}`")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("plans")
    a.add_argument("--ata", default="all", help="all, none, or ids (06397,doublealpha,...)")
    a.add_argument("--work", default=str(ROOT / "out" / "oracle"))
    a.add_argument("--limit", type=float, default=120,
                   help="seconds for each part query (the plan: twice that)")
    a.add_argument("--only", help="plan names, comma-separated")
    b = sub.add_parser("run")
    b.add_argument("--work", default=str(ROOT / "out" / "oracle"))
    b.add_argument("--step-fraction", type=float, default=0.5)
    b.add_argument("--only", help="plan names, comma-separated")
    b.add_argument("--exact-limit", type=float, default=0,
                   help="seconds for each exact check (a forked child); 0: no limit")
    b.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "oracle"))
    args = ap.parse_args(argv)
    return make_plans(args) if args.cmd == "plans" else run(args)


if __name__ == "__main__":
    sys.exit(main())
