"""Agreement of sp's two plan checkers: the collision world (``sp check``, :func:`sp.plan.check`) and
the exact oracle (``sp check --oracle exact``, :func:`sp.oracle.check_exact`).

    python benchmarks/oracle.py plans [--ata all|none|ID,ID,...] [--work out/oracle] [--limit 120]
    python benchmarks/oracle.py run   [--work out/oracle] [--step-fraction 0.5] [--only NAME,...]
                                      [--results benchmarks/results/oracle]

``plans`` makes the corpus with ``sp plan`` (one process each, explicit ``--planner`` chains, so it
does not depend on the default chain): every scene in ``scenes/*.sp`` with a chain that solves it
(the blocks model also as an assembly and a repair; the L slot also with RRTConnect, whose path
turns), and the ATA rotational data (``../shared/data/ata-rotational``: the 8 ``general/``
assemblies, and the puzzles ``doublealpha``, whose parts overlap as assembled, and
``mobius_light``) with the chain ``straight, axis-path, follow, hinge, ompl-se3`` at tolerance
0.006, seed 1, ``--time-limit`` 120. A plan already in ``--work`` is kept.

``run`` checks every plan of the corpus with both oracles, and tampered copies of each:

- ``shortcut``: a path of three or more poses cut to its first and last pose (through the wall of
  a slot, a rod, a maze); a two-pose path ends at 0.3 of its length (inside the assembly);
- ``quat-order``: the quaternions of a turning path's interior poses written ``x, y, z, w`` where
  ``w, x, y, z`` belongs (every pose's, where no interior pose turns: then the path no longer
  starts at the assembled pose);
- ``swap``: a step out of order (a disassembly's last removal first, an assembly's first insertion
  last, a repair's first two removals and their insertions exchanged);
- ``push``: the part first moved twice the tolerance against its way out, into what it rests on;
- ``wrong-hand``: every turn of a turning path made the other way about its own screw axis (a helix
  of the wrong hand where the turn also advances along the axis).

Each tamper is applied to the step with the most parts present that it changes. Both oracles must
accept every valid plan and reject every tampered one. Where they disagree (on the plan, or on a
step), the output shows the exact oracle's deepest overlap on that step, the world's verdict at that
pose, and the world's first collision with the exact oracle's measure there. The figures go to
``--results``.json and .md.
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
ATA_CHAIN = "straight,axis-path,follow,hinge,ompl-se3"

SCENES = [
    # name, scene, extra arguments of sp plan
    ("blocks_model", "scenes/blocks_model.sp", ["--planner", "straight"]),
    ("blocks_model_assembly", "scenes/blocks_model.sp", ["--planner", "straight", "--op", "assembly"]),
    ("blocks_model_repair", "scenes/blocks_model.sp", ["--planner", "straight", "--op", "repair",
                                                       "--target", "inblock_1"]),
    ("l_slot", "scenes/l_slot.sp", ["--planner", "straight,axis-path"]),
    ("l_slot_rrtconnect", "scenes/l_slot.sp", ["--planner", "straight,rrtconnect", "--seed", "1",
                                               "--time-limit", "60"]),
    ("maze", "scenes/maze.sp", ["--planner", "straight,axis-path"]),
    ("bent_rod", "scenes/bent_rod.sp", ["--planner", "straight,axis-path,follow"]),
    ("rotation_key", "scenes/rotation_key.sp", ["--planner", "straight,hinge"]),
    ("reach_faces", "scenes/reach_faces.sp", ["--planner", "straight,axis-path"]),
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
                        "args": ["--planner", ATA_CHAIN, "--tolerance", "0.006", "--seed", "1",
                                 "--time-limit", "120"]})
    return out


def make_plans(args) -> int:
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    ata = None if args.ata == "all" else (set() if args.ata == "none" else set(args.ata.split(",")))
    entries = corpus(work, ata)
    log = []
    for e in entries:
        if Path(e["plan"]).exists():
            print(f"{e['name']}: kept {e['plan']}")
            continue
        if "ata" in e:
            if not Path(e["ata"]).is_dir():
                print(f"{e['name']}: no data at {e['ata']}; left out")
                continue
            from sp.formats.meshdir import import_ata
            import_ata(Path(e["ata"]), Path(e["scene"]).parent)
        cmd = [_sp(), "-q", "plan", e["scene"], "-o", e["plan"], "--reproducible", *e["args"]]
        t0 = time.time()
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=args.limit + 60)
            rc = r.returncode
        except subprocess.TimeoutExpired:
            rc = "timeout"
        dt = time.time() - t0
        print(f"{e['name']}: rc {rc}, {dt:.1f} s: {' '.join(cmd[2:])}")
        log.append({"name": e["name"], "rc": rc, "seconds": round(dt, 2), "command": cmd[2:]})
        if rc not in (0, 2) and Path(e["plan"]).exists():
            Path(e["plan"]).unlink()
    (work / "plans.json").write_text(json.dumps({"entries": entries, "log": log}, indent=1))
    return 0


# ---------------------------------------------------------------------------------------- tampering


def _present_counts(plan, names) -> list[int]:
    from sp.oracle import present_before
    return [len(present_before(plan, names, k) - set(s.parts)) for k, s in enumerate(plan.steps, 1)]


def _busiest(plan, names, ok) -> int | None:
    """The index of the step with the most parts present among those ``ok(step)`` accepts."""
    counts = _present_counts(plan, names)
    cands = [k for k, s in enumerate(plan.steps) if ok(s) and counts[k] > 0]
    if not cands:
        return None
    return max(cands, key=lambda k: (counts[k], -k))


def _with_path(plan, k, path, planner_note=None):
    steps = list(plan.steps)
    steps[k] = replace(steps[k], path=np.asarray(path, dtype=float))
    return replace(plan, steps=tuple(steps))


def _turns(q) -> bool:
    from sp.oracle import _rotation_angle
    return _rotation_angle(q, [1.0, 0, 0, 0]) > 1e-9


def t_shortcut(plan, names):
    k = _busiest(plan, names, lambda s: len(s.path) >= 3)
    if k is not None:
        p = plan.steps[k].path
        return _with_path(plan, k, [p[0], p[-1]]), f"step {k + 1}: {len(p)} poses cut to the first and last"
    k = _busiest(plan, names, lambda s: True)
    if k is None:
        return None, "no step with parts present"
    from sp.oracle import interpolate
    p = plan.steps[k].path
    a, b = (p[0], p[1]) if plan.steps[k].action == "remove" else (p[-1], p[-2])
    mid = interpolate(a, b, [0.3])[0]
    new = [a, mid] if plan.steps[k].action == "remove" else [mid, a]
    return _with_path(plan, k, new), f"step {k + 1}: ends at 0.3 of its first segment"


def t_quat_order(plan, names):
    def xyzw(p):
        p = np.array(p, dtype=float)
        p[3:7] = [p[4], p[5], p[6], p[3]]
        return p
    k = _busiest(plan, names, lambda s: len(s.path) >= 3 and any(_turns(p[3:7]) for p in s.path[1:-1]))
    if k is not None:
        p = plan.steps[k].path
        return _with_path(plan, k, [p[0]] + [xyzw(x) for x in p[1:-1]] + [p[-1]]), \
            f"step {k + 1}: interior poses' quaternions as x,y,z,w"
    k = _busiest(plan, names, lambda s: True)
    if k is None:
        return None, "no step with parts present"
    return _with_path(plan, k, [xyzw(x) for x in plan.steps[k].path]), \
        f"step {k + 1}: every pose's quaternion as x,y,z,w (no interior pose turns)"


def t_swap(plan, names):
    steps = list(plan.steps)
    if len(steps) < 2:
        return None, "one step"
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


def t_push(plan, names, asm=None):
    """The part moved 2 x tolerance into a neighbour, before its path: along the axis direction (or
    against its way out) that takes the most of its vertices inside a present part (by winding
    numbers on the nominal meshes)."""
    from sp.oracle import present_before
    if asm is None:
        raise ValueError("push needs the assembly")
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
        v, f = _mesh_of(asm.part(s.part), tol)
        # points just inside the part's surface (vertices pulled in by tol/2 along their normals): a
        # push along a face leaves them off the neighbour's face, a push into it takes them inside
        tri = v[f]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        vn = np.zeros_like(v)
        for c in range(3):
            np.add.at(vn, f[:, c], fn)
        vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
        rng = np.random.default_rng(0)
        pick = np.arange(len(v)) if len(v) <= 400 else rng.choice(len(v), 400, replace=False)
        pts = v[pick] - 0.5 * tol * vn[pick]
        others = [_mesh_of(asm.part(o), tol) for o in sorted(present_before(plan, names, k + 1) - {s.part})]
        best, best_u = 0, None
        for u in dirs:
            moved = pts + 2 * tol * u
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
        pushed[:3] += 2 * tol * best_u
        new = [path[0], pushed] + list(path[1:])
        if s.action == "insert":
            new = new[::-1]
        return _with_path(plan, k, new), (f"step {k + 1}: first moved 2 x tolerance along "
                                          f"[{', '.join(f'{x:.3g}' for x in best_u)}] ({best} of {len(pts)} "
                                          "sampled points then inside a neighbour)")
    return None, "no step whose part a push of 2 x tolerance takes into a neighbour"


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


def t_wrong_hand(plan, names):
    from sp.oracle import quat_rotation
    k = _busiest(plan, names, lambda s: any(_turns(p[3:7]) for p in s.path))
    if k is None:
        return None, "no turning step"
    path = plan.steps[k].path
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
    return _with_path(plan, k, new), f"step {k + 1}: every turn the other way ({'a helix' if screw else 'no screw'})"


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


def check_one(asm, plan, step_fraction):
    from sp import oracle as eo
    from sp.plan import check
    t0 = time.time()
    w = check(asm, plan)
    tw = time.time() - t0
    t0 = time.time()
    e = eo.check_exact(asm, plan, step_fraction=step_fraction)
    te = time.time() - t0
    dis = eo.compare(w.problems, e)
    rows = []
    for d in dis:
        rows.append({"step": d.step, "world": list(d.world), "exact": list(d.exact),
                     "explain": explain(asm, plan, d, w.tolerance, e)})
    deepest = max((o for o in e.worst), key=lambda o: o.measured / o.allowed, default=None)
    return {
        "world_ok": w.ok, "exact_ok": e.ok, "world_problems": list(w.problems), "exact_problems": list(e.problems),
        "world_checks": w.checks, "world_resolution": w.resolution, "world_seconds": round(tw, 2),
        "exact_poses": e.poses, "exact_swept": e.swept, "exact_intersections": e.intersections,
        "exact_step": e.step, "exact_step_fraction": e.step_fraction, "tolerance": e.tolerance,
        "exact_seconds": round(te, 2), "assembled_overlaps": {f"{a}|{b}": v for (a, b), v in e.assembled.items()},
        "deepest": None if deepest is None else deepest.line(),
        "disagreements": rows,
    }


def run(args) -> int:
    from sp.errors import SpError
    from sp.formats import load
    from sp.plan import Plan
    work = Path(args.work)
    meta = json.loads((work / "plans.json").read_text()) if (work / "plans.json").exists() else None
    entries = meta["entries"] if meta else corpus(work, None)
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
        variants = [("valid", plan, "as planned")]
        for tname, fn in TAMPERS.items():
            tp, what = fn(plan, asm.names, asm) if tname == "push" else fn(plan, asm.names)
            if tp is None:
                print(f"{e['name']} {tname}: not applicable ({what})")
                results.append({"plan": e["name"], "variant": tname, "applicable": False, "what": what})
                continue
            variants.append((tname, tp, what))
        for vname, p, what in variants:
            r = check_one(asm, p, args.step_fraction)
            r.update({"plan": e["name"], "variant": vname, "applicable": True, "what": what,
                      "steps": len(p.steps), "complete": p.complete})
            results.append(r)
            loads.append(_load_avg())
            expect = vname == "valid"
            flag = "" if (r["world_ok"] == expect and r["exact_ok"] == expect) else "  <-- "
            if r["world_ok"] != r["exact_ok"]:
                flag += "DISAGREE"
            elif r["world_ok"] != expect:
                flag += "both wrong"
            print(f"{e['name']:<24} {vname:<11} world {'ok  ' if r['world_ok'] else 'FAIL'} ({r['world_seconds']:.1f} s, "
                  f"{r['world_checks']} checks)  exact {'ok  ' if r['exact_ok'] else 'FAIL'} ({r['exact_seconds']:.1f} s, "
                  f"{r['exact_poses']} poses, {r['exact_swept']} swept){flag}")
            for d in r["disagreements"]:
                print(f"    disagreement at {'the plan' if d['step'] is None else 'step ' + str(d['step'])}:")
                for ln in d["world"]:
                    print(f"      world: {ln}")
                for ln in d["exact"]:
                    print(f"      exact: {ln}")
                for ln in d["explain"]:
                    print(f"      {ln}")
    summary = summarise(results)
    summary.update({"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                    "seconds": round(time.time() - t_start, 1), "load_min": round(min(loads), 2),
                    "load_max": round(max(loads), 2), "step_fraction": args.step_fraction,
                    "plan_log": meta["log"] if meta else []})
    out = Path(args.results)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps({"summary": summary, "results": results}, indent=1) + "\n")
    out.with_suffix(".md").write_text(markdown(summary, results))
    print(json.dumps({k: v for k, v in summary.items() if k != "plan_log"}, indent=1))
    print(f"wrote {out.with_suffix('.json')} and {out.with_suffix('.md')}")
    return 0


def summarise(results) -> dict:
    done = [r for r in results if r.get("applicable")]
    valid = [r for r in done if r["variant"] == "valid"]
    tampered = [r for r in done if r["variant"] != "valid"]
    by_kind = {}
    for t in TAMPERS:
        rs = [r for r in tampered if r["variant"] == t]
        by_kind[t] = {"plans": len(rs), "world_rejected": sum(not r["world_ok"] for r in rs),
                      "exact_rejected": sum(not r["exact_ok"] for r in rs),
                      "not_applicable": sum(1 for r in results if r["variant"] == t and not r.get("applicable"))}
    return {
        "plans": len(done), "valid_plans": len(valid), "tampered_plans": len(tampered),
        "valid_accepted_world": sum(r["world_ok"] for r in valid),
        "valid_accepted_exact": sum(r["exact_ok"] for r in valid),
        "tampered_rejected_world": sum(not r["world_ok"] for r in tampered),
        "tampered_rejected_exact": sum(not r["exact_ok"] for r in tampered),
        "plan_verdict_disagreements": sum(r["world_ok"] != r["exact_ok"] for r in done),
        "step_disagreements": sum(len(r["disagreements"]) for r in done),
        "exact_poses": sum(r["exact_poses"] for r in done),
        "exact_swept": sum(r["exact_swept"] for r in done),
        "exact_intersections": sum(r["exact_intersections"] for r in done),
        "world_checks": sum(r["world_checks"] for r in done),
        "world_seconds": round(sum(r["world_seconds"] for r in done), 1),
        "exact_seconds": round(sum(r["exact_seconds"] for r in done), 1),
        "by_tamper": by_kind,
    }


def markdown(s, results) -> str:
    L = ["# Two oracles, one corpus: `sp check` (world) against `sp check --oracle exact`", "",
         f"`python benchmarks/oracle.py run` on {s['date']}, {s['seconds']} s, load {s['load_min']} to "
         f"{s['load_max']}. Exact oracle: no point of a moving part moves more than {s['step_fraction']:g} "
         "of the plan's tolerance between two samples (translated segments: the volume the part sweeps).", "",
         "| | plans | world | exact |", "|---|---|---|---|",
         f"| valid plans accepted | {s['valid_plans']} | {s['valid_accepted_world']} | {s['valid_accepted_exact']} |",
         f"| tampered plans rejected | {s['tampered_plans']} | {s['tampered_rejected_world']} | "
         f"{s['tampered_rejected_exact']} |"]
    for t, b in s["by_tamper"].items():
        L.append(f"| - {t} ({b['not_applicable']} not applicable) | {b['plans']} | {b['world_rejected']} | "
                 f"{b['exact_rejected']} |")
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
        e = "ok" if r["exact_ok"] else "rejects: " + "; ".join(r["exact_problems"])[:160]
        L.append(f"| {r['plan']} | {r['variant']} | {r['what']} | {w} | {e} | {r['tolerance']:.4g} | "
                 f"{r['exact_step']:.3g} | {(r['deepest'] or '')[:140]} |")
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
    a.add_argument("--limit", type=float, default=120)
    b = sub.add_parser("run")
    b.add_argument("--work", default=str(ROOT / "out" / "oracle"))
    b.add_argument("--step-fraction", type=float, default=0.5)
    b.add_argument("--only", help="plan names, comma-separated")
    b.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "oracle"))
    args = ap.parse_args(argv)
    return make_plans(args) if args.cmd == "plans" else run(args)


if __name__ == "__main__":
    sys.exit(main())
