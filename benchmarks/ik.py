"""Batched inverse kinematics against a Python loop, on the same grasp-and-pose targets, in one run.

    python benchmarks/ik.py [--targets 1000] [--robot ur5e] [--seed 0] [--out benchmarks/results]

The targets are what sp.robot solves while planning ``scenes/blocks_model.sp`` (units inch): for
every step of the plan made without a robot, every grasp candidate of the moving part times every
IK pose of its removal path (the path cut at 2 cm), as flange poses in the frame of the base that
stands in front of the step's approach face; the first ``--targets`` of them, in plan order. Each
target gets one initial configuration, drawn from a seeded generator within the joint limits; both
ways start from the same one, with the same settings (the defaults of :class:`sp.robot.IKSettings`:
at most 60 damped-least-squares iterations, convergence at 1e-6 m and 1e-6 rad).

- batched: one :func:`sp.robot.solve_ik` call with all targets, ``(B, n_joints)``;
- loop: :func:`sp.robot.solve_ik` once per target, ``(1, n_joints)``, in a Python loop;
- also, for reference: the batched call with the planner's restarts per target (8; success: any
  restart converged), and pytorch-kinematics' own ``PseudoInverseIK`` (its defaults, the same
  tolerances and iteration limit) on the same targets and initial configurations.

Success: converged within the joint limits (a grasp candidate may be out of reach: 100 % is not
expected from one start). Both ways run on one thread (torch.set_num_threads(1)), as sp does.
Writes ``ik.json`` and ``ik.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def targets(n: int, robot_name: str) -> tuple[np.ndarray, object]:
    from sp.formats import load
    from sp.robot import ReachChecker, Robot
    from sp.search import plan
    from sp.world import World
    asm = load(ROOT / "scenes" / "blocks_model.sp")
    plain = plan(asm)
    rc = ReachChecker(asm, Robot.load(robot_name))
    world = World(asm)
    out = []
    for step in plain.steps:
        _, grasps, T = rc.ik_problem(step.part, step.path, step.approach, world)
        out.extend(T.reshape(-1, 4, 4))
        world.remove(step.part) if isinstance(step.part, str) else [world.remove(p) for p in step.part]
        if len(out) >= n:
            break
    if len(out) < n:
        raise SystemExit(f"only {len(out)} targets in the blocks model")
    return np.array(out[:n]), rc.robot


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--targets", type=int, default=1000)
    ap.add_argument("--robot", default="ur5e")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args(argv)
    import torch
    import pytorch_kinematics as pk
    from sp.robot import IKSettings, random_configurations, solve_ik
    torch.set_num_threads(1)
    T, robot = targets(a.targets, a.robot)
    n = len(T)
    st = IKSettings()
    q0 = random_configurations(robot, n, a.seed)

    def success(q, conv):
        return conv & robot.within_limits(q)

    solve_ik(robot, T[:8], q0[:8], st)  # warm-up (first torch calls)
    t0 = time.perf_counter()
    rb = solve_ik(robot, T, q0, st)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    loop_q = np.zeros_like(q0)
    loop_conv = np.zeros(n, dtype=bool)
    loop_it = np.zeros(n, dtype=np.int64)
    for i in range(n):
        r = solve_ik(robot, T[i:i + 1], q0[i:i + 1], st)
        loop_q[i], loop_conv[i], loop_it[i] = r.q[0], r.converged[0], r.iterations[0]
    t_loop = time.perf_counter() - t0
    ok_b, ok_l = success(rb.q, rb.converged), success(loop_q, loop_conv)
    both = ok_b & ok_l
    agree = float(np.max(np.abs(rb.q[both] - loop_q[both]))) if both.any() else float("nan")

    R = st.restarts
    qr = random_configurations(robot, n * R, a.seed + 1)
    t0 = time.perf_counter()
    rr = solve_ik(robot, np.repeat(T, R, axis=0), qr, st)
    t_restart = time.perf_counter() - t0
    ok_r = success(rr.q, rr.converged).reshape(n, R).any(axis=1)

    ik = pk.PseudoInverseIK(robot.chain, pos_tolerance=st.pos_tol, rot_tolerance=st.rot_tol,
                            retry_configs=torch.tensor(q0[:1], dtype=torch.float64),
                            joint_limits=torch.tensor(np.stack([robot.lower, robot.upper], 1)),
                            max_iterations=st.iterations, early_stopping_no_improvement=None)
    # one initial configuration per problem: the constructor only takes configurations shared by
    # every problem, solve() accepts (problems, retries, dof)
    ik.initial_config = torch.tensor(q0, dtype=torch.float64).reshape(n, 1, robot.n)
    t0 = time.perf_counter()
    sol = ik.solve(pk.Transform3d(matrix=torch.tensor(T, dtype=torch.float64), dtype=torch.float64))
    t_pk = time.perf_counter() - t0
    pk_q = sol.solutions.reshape(n, robot.n).numpy()
    ok_pk = success(pk_q, sol.converged.reshape(n).numpy())

    res = {
        "robot": robot.name, "targets": n, "seed": a.seed, "threads": 1,
        "batched": {"seconds": round(t_batch, 4), "success": round(float(ok_b.mean()), 4),
                    "mean_iterations": round(float(rb.iterations.mean()), 2)},
        "loop": {"seconds": round(t_loop, 4), "success": round(float(ok_l.mean()), 4),
                 "mean_iterations": round(float(loop_it.mean()), 2)},
        "ratio_loop_over_batched": round(t_loop / t_batch, 2),
        "same_answer": {"both_succeeded": int(both.sum()), "max_joint_difference_rad": agree,
                        "success_differs": int((ok_b != ok_l).sum())},
        "batched_with_restarts": {"restarts": R, "configurations": n * R, "seconds": round(t_restart, 4),
                                  "success": round(float(ok_r.mean()), 4)},
        "pytorch_kinematics_PseudoInverseIK": {"seconds": round(t_pk, 4), "success": round(float(ok_pk.mean()), 4)},
        "machine": {"python": sys.version.split()[0], "torch": torch.__version__, "cpu": platform.processor()
                    or platform.machine(), "cores": os.cpu_count(), "load_1min": round(os.getloadavg()[0], 2)},
    }
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ik.json").write_text(json.dumps(res, indent=2) + "\n")
    md = [f"# Batched IK vs a Python loop ({robot.name}, {n} grasp-and-pose targets of the blocks model, CPU, 1 thread)",
          "", "| way | seconds | success | mean iterations |", "|---|---|---|---|",
          f"| batched, one call (B = {n}) | {t_batch:.3f} | {ok_b.mean():.1%} | {rb.iterations.mean():.1f} |",
          f"| loop, one target per call | {t_loop:.3f} | {ok_l.mean():.1%} | {loop_it.mean():.1f} |",
          f"| batched, {R} restarts per target (B = {n * R}) | {t_restart:.3f} | {ok_r.mean():.1%} | |",
          f"| pytorch-kinematics PseudoInverseIK, batched | {t_pk:.3f} | {ok_pk.mean():.1%} | |",
          "", f"Ratio loop / batched: **{t_loop / t_batch:.1f}x**. Where both converged the joint values agree "
          f"to {agree:.2g} rad; success differs on {int((ok_b != ok_l).sum())} targets.",
          f"Load average before the run: {res['machine']['load_1min']} on {os.cpu_count()} cores.", ""]
    (out / "ik.md").write_text("\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
