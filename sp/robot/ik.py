"""Batched inverse kinematics of a :class:`~sp.robot.model.Robot` (pytorch-kinematics, float64): one
pose for a batch of targets (:func:`solve_ik`), a whole path for many grasps at once
(:func:`solve_path_ik`), the flange targets of grasps along a path, and the cutting of a path into
IK poses.

Inverse kinematics (:func:`solve_ik`, :func:`solve_path_ik`)
    Damped least squares, batched ``(B, n_joints)``: every iteration is one forward-kinematics and
    Jacobian evaluation of the whole batch (pytorch-kinematics, float64), dq = J^T (J J^T +
    0.01^2 I)^-1 e with e the position (m) and rotation-vector error in the base frame, at most 0.5
    rad per joint per step, joints of a turn or more of range wrapped, the others clamped to their
    limits; rows that converge (1e-6 m and 1e-6 rad, far below the plan's 1 mm and 0.5 degree) leave
    the batch. The removal path is cut into IK poses at most 2 cm (any point of the boundary) and 10
    degrees apart: a straight removal has two plan poses, but the arm must follow the whole line.
    The first pose is solved for every grasp times 8 seeded restarts in one batch; up to 4 distinct
    solutions per grasp (the arm's branches) then march along the path together, each pose starting
    from the previous pose's solution. A row fails at a pose that does not converge or where a joint
    would move more than 0.35 rad (a branch change or a singularity).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
import torch

from .. import geometry as g
from .model import DTYPE, Robot, model_to_m, pose_matrices, random_configurations

__all__ = ["IKSettings", "IKResult", "PathIK", "solve_ik", "solve_path_ik", "flange_targets",
           "random_configurations", "segment_counts", "densify"]


# ================================================================================= inverse kinematics


@dataclass(frozen=True)
class IKSettings:
    """Settings of :func:`solve_ik` and :func:`solve_path_ik` (metres, radians)."""

    iterations: int = 60
    """Iterations for a pose solved from scratch (the first pose of a path)."""
    path_iterations: int = 25
    """Iterations for a pose warm-started from the previous one."""
    pos_tol: float = 1e-6
    rot_tol: float = 1e-6
    """Convergence: far below the plan's tolerances (``POS_TOL``, ``ROT_TOL``)."""
    damping: float = 1e-2
    """Damped least squares: dq = J^T (J J^T + (damping^2 + lm |e|^2) I)^-1 e (e: the 6-vector of
    position error in metres and rotation error in radians)."""
    lm: float = 0.0
    max_step: float = 0.5
    """Largest change of any joint per iteration, radians."""
    restarts: int = 8
    """Initial configurations per grasp for the first pose of a path."""
    branches: int = 4
    """Distinct solutions of the first pose kept per grasp (elbow up/down, wrist flips, ...)."""
    jump: float = 0.35
    """Largest change of any joint between two consecutive IK poses of a path (radians); more is a
    jump (a branch change or a singularity) and fails the path."""
    seed: int = 0


@dataclass(frozen=True, eq=False)
class IKResult:
    """What :func:`solve_ik` found for each of B targets."""

    q: np.ndarray
    """``(B, n)`` joint values (within the limits)."""
    converged: np.ndarray
    """``(B,)`` bool: position and orientation within the settings' tolerances."""
    pos_err: np.ndarray
    rot_err: np.ndarray
    iterations: np.ndarray


@contextlib.contextmanager
def _threads(n: int = 1):
    """Small batches of 4x4 products run faster on one thread than on several (and do not fight
    the rest of the process for cores)."""
    old = torch.get_num_threads()
    if old != n:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if old != n:
            torch.set_num_threads(old)


def _rot_error(Rt: "torch.Tensor", R: "torch.Tensor") -> tuple["torch.Tensor", "torch.Tensor"]:
    """Rotation vector (base frame) and angle that take ``R`` to ``Rt``: log(Rt R^T), ``(B, 3)``."""
    E = Rt @ R.transpose(-1, -2)
    cos = (E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0) * 0.5
    v = torch.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], dim=1)
    sin = 0.5 * v.norm(dim=1)
    ang = torch.atan2(sin, cos)  # accurate near 0 and near a half turn, unlike acos
    k = torch.where(sin > 1e-9, ang / (2.0 * sin.clamp(min=1e-300)), 0.5 + ang * ang / 12.0)
    w = v * k.unsqueeze(1)
    # near a half turn v vanishes: take the axis from the symmetric part
    near_pi = ang > math.pi - 1e-3
    if bool(near_pi.any()):
        # (E + E^T) / 2 = cos I + (1 - cos) u u^T: the largest column of u u^T is along u
        eye3 = torch.eye(3, dtype=E.dtype)
        S = 0.5 * (E[near_pi] + E[near_pi].transpose(-1, -2)) - cos[near_pi, None, None] * eye3
        diag = torch.diagonal(S, dim1=-2, dim2=-1)
        i = torch.argmax(diag, dim=1)
        col = S[torch.arange(len(i)), :, i]
        axis = col / col.norm(dim=1, keepdim=True).clamp(min=1e-300)
        sgn = torch.sign((axis * v[near_pi]).sum(dim=1))
        sgn = torch.where(sgn == 0, torch.ones_like(sgn), sgn)
        w[near_pi] = axis * (ang[near_pi] * sgn).unsqueeze(1)
    return w, ang


def solve_ik(robot: Robot, targets, q0, settings: IKSettings = IKSettings(), iterations: int | None = None
             ) -> IKResult:
    """Damped-least-squares IK for a batch: flange poses ``targets`` ``(B, 4, 4)`` in the base frame
    (metres) from initial joint values ``q0`` ``(B, n)``. One batched forward-kinematics and
    Jacobian evaluation per iteration; converged rows drop out of the batch. Joints are clamped to
    their limits after every step."""
    T = torch.as_tensor(np.asarray(targets, dtype=np.float64) if not torch.is_tensor(targets) else targets,
                        dtype=DTYPE).reshape(-1, 4, 4)
    q = robot.q_tensor(q0).clone()
    B = q.shape[0]
    if T.shape[0] != B:
        raise ValueError(f"{T.shape[0]} targets but {B} initial configurations")
    q = robot.bring_within_limits(q)
    its = settings.iterations if iterations is None else iterations
    done = torch.zeros(B, dtype=torch.bool)
    n_it = torch.zeros(B, dtype=torch.long)
    pos_err = torch.full((B,), math.inf, dtype=DTYPE)
    rot_err = torch.full((B,), math.inf, dtype=DTYPE)
    chain = robot.chain
    eye = torch.eye(6, dtype=DTYPE)
    lam2 = settings.damping ** 2
    act = torch.arange(B)
    with torch.no_grad(), _threads(1):
        for it in range(its + 1):
            if len(act) == 0:
                break
            qa = q[act]
            A = chain.forward_kinematics_tensor(qa)
            Tc = A[robot.tool_frame]
            ep = T[act, :3, 3] - Tc[:, :3, 3]
            er, ang = _rot_error(T[act, :3, :3], Tc[:, :3, :3])
            pe = ep.norm(dim=1)
            pos_err[act] = pe
            rot_err[act] = ang
            conv = (pe <= settings.pos_tol) & (ang <= settings.rot_tol)
            done[act[conv]] = True
            if it == its:
                break
            keep = ~conv
            act, qa, A, ep, er = act[keep], qa[keep], A[:, keep], ep[keep], er[keep]
            if len(act) == 0:
                break
            J = chain.jacobian_tensor(qa, all_transforms=A)
            e = torch.cat([ep, er], dim=1)
            damp = lam2 + settings.lm * (e * e).sum(dim=1)
            M = J @ J.transpose(1, 2) + damp[:, None, None] * eye
            dq = (J.transpose(1, 2) @ torch.linalg.solve(M, e.unsqueeze(2))).squeeze(2)
            big = dq.abs().amax(dim=1, keepdim=True)
            dq = dq * torch.clamp(settings.max_step / big.clamp(min=1e-300), max=1.0)
            q[act] = robot.bring_within_limits(qa + dq)
            n_it[act] += 1
    return IKResult(q.numpy().copy(), done.numpy().copy(), pos_err.numpy().copy(), rot_err.numpy().copy(),
                    n_it.numpy().copy())


@dataclass(frozen=True, eq=False)
class PathIK:
    """What :func:`solve_path_ik` found: one row per (grasp, branch) that solved the first pose."""

    grasp: np.ndarray
    """``(M,)`` index of the grasp (the first axis of the targets)."""
    joints: np.ndarray
    """``(M, K, n)`` joint values at every pose (rows that failed keep the poses they reached)."""
    ok: np.ndarray
    """``(M,)`` bool: every pose converged, within limits, no jump."""
    failed_at: np.ndarray
    """``(M,)`` the first pose that failed, ``K`` when none."""
    margin: np.ndarray
    """``(M,)`` smallest distance of a joint to its limit along the path (radians; -inf when failed)."""
    targets: int
    """IK targets solved in all (for the statistics)."""
    first_ok: np.ndarray
    """``(G,)`` bool: whether each grasp's first pose was solved."""


def solve_path_ik(robot: Robot, targets, seeds, settings: IKSettings = IKSettings()) -> PathIK:
    """IK along paths for G grasps at once: ``targets`` ``(G, K, 4, 4)`` flange poses (base frame,
    metres) of K consecutive path poses; ``seeds`` ``(R, n)`` initial configurations.

    The first pose is solved for all G x R combinations in one batch; up to ``settings.branches``
    distinct solutions per grasp are kept, and each then marches along the path, pose k starting
    from the solution at pose k - 1 (one batched call per pose for every surviving row). A row
    fails at a pose that does not converge or needs a joint to move more than ``settings.jump``.
    Joints whose range exceeds a turn are then shifted by whole turns, the same along the path, to
    the largest margin from their limits.
    """
    T = np.asarray(targets, dtype=np.float64)
    G, K = T.shape[:2]
    seeds = np.asarray(seeds, dtype=np.float64).reshape(-1, robot.n)
    R = len(seeds)
    n = robot.n
    first = solve_ik(robot, np.repeat(T[:, 0], R, axis=0), np.tile(seeds, (G, 1)), settings)
    count = G * R
    rows: list[int] = []
    qs: list[np.ndarray] = []
    conv = first.converged.reshape(G, R)
    qfirst = first.q.reshape(G, R, n)
    for gi in range(G):
        kept: list[np.ndarray] = []
        for ri in range(R):
            if not conv[gi, ri]:
                continue
            q = qfirst[gi, ri]
            if all(np.max(np.abs(_wrap(q - k))) > 0.05 for k in kept):
                kept.append(q)
                if len(kept) >= settings.branches:
                    break
        rows.extend([gi] * len(kept))
        qs.extend(kept)
    M = len(rows)
    grasp = np.array(rows, dtype=np.int64)
    joints = np.zeros((M, K, n))
    ok = np.ones(M, dtype=bool)
    failed_at = np.full(M, K, dtype=np.int64)
    if M:
        joints[:, 0] = np.array(qs)
    live = np.arange(M)
    for k in range(1, K):
        if len(live) == 0:
            break
        res = solve_ik(robot, T[grasp[live], k], joints[live, k - 1], settings, settings.path_iterations)
        count += len(live)
        step = np.max(np.abs(res.q - joints[live, k - 1]), axis=1)
        good = res.converged & (step <= settings.jump)
        joints[live, k] = res.q
        bad = live[~good]
        ok[bad] = False
        failed_at[bad] = k
        live = live[good]
    margin = np.full(M, -math.inf)
    for i in np.nonzero(ok)[0]:
        joints[i] = _best_turns(robot, joints[i])
        margin[i] = float(robot.margin(joints[i]))
        if margin[i] < 0:
            ok[i] = False
    return PathIK(grasp, joints, ok, failed_at, margin, count, conv.any(axis=1))


def _wrap(x):
    return (np.asarray(x) + math.pi) % (2 * math.pi) - math.pi


def _best_turns(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``q`` ``(K, n)`` with whole turns added per joint (the same along the path) to maximise the
    margin from the limits."""
    q = q.copy()
    for j in range(robot.n):
        if robot.upper[j] - robot.lower[j] <= 2 * math.pi + 1e-9:
            continue
        best, best_m = 0, -math.inf
        for k in range(-3, 4):
            v = q[:, j] + 2 * math.pi * k
            m = float(np.min(np.minimum(v - robot.lower[j], robot.upper[j] - v)))
            if m > best_m + 1e-12:
                best, best_m = k, m
        q[:, j] += 2 * math.pi * best
    return q


def flange_targets(base, grasps, poses, scale: float) -> np.ndarray:
    """Flange poses ``(G, K, 4, 4)`` in the base frame (metres) that put each grasp's TCP on the part
    at each of ``poses`` ``(K, 7)`` (model units); ``base`` ``(7,)`` model units."""
    T_bm = np.linalg.inv(model_to_m(g.pose_matrix(base), scale))
    P = model_to_m(pose_matrices(poses), scale)
    out = np.zeros((len(grasps), len(P), 4, 4))
    for i, gr in enumerate(grasps):
        out[i] = T_bm @ P @ model_to_m(gr.T_part_tcp, scale) @ np.linalg.inv(gr.tool.T_flange_tcp)
    return out


# ====================================================================================== path sampling


def segment_counts(path: np.ndarray, radius: float, step: float, turn: float | None) -> list[int]:
    """How many pieces each segment of ``path`` ``(k, 7)`` is cut into so that no point within
    ``radius`` of the model origin moves more than ``step`` (and no piece turns more than ``turn``)."""
    out = []
    for a, b in zip(path[:-1], path[1:]):
        dq = g.compose(b, g.inverse(a))
        ang = g.quat_angle(dq[3:7])
        length = float(np.linalg.norm(b[:3] - a[:3])) + ang * radius
        n = math.ceil(length / step - 1e-9) if step > 0 else 1
        if turn:
            n = max(n, math.ceil(ang / turn - 1e-9))
        out.append(max(1, n))
    return out


def densify(path: np.ndarray, counts: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The path with every segment cut into ``counts`` pieces: poses ``(K, 7)``, the index of each
    original pose among them ``(k,)``, and each pose's segment and fraction ``(K, 2)``."""
    poses = [path[0]]
    where = [(0, 0.0)]
    idx = [0]
    for s, n in enumerate(counts):
        for i in range(1, n + 1):
            poses.append(g.interpolate(path[s], path[s + 1], i / n))
            where.append((s, i / n))
        idx.append(len(poses) - 1)
    return np.array(poses), np.array(idx, dtype=np.int64), np.array(where)
