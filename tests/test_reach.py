"""Robot and tool reach (sp.robot): the arm models, tools, grasps, batched IK, the planner's use of
reach (the blocks model with a UR5e; a scene where the robot reaches only some faces) and sp check's
re-verification of the joint values.

The forward kinematics used to judge the planner's joint values here is written from the published
DH tables (the URDF headers) in numpy: it shares nothing with sp.robot or pytorch-kinematics.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

import torch  # noqa: F401 (a dependency: missing, it fails)
import pytorch_kinematics  # noqa: F401 (a dependency: missing, it fails)

import sp  # noqa: E402
from sp import geometry as g  # noqa: E402
import torch  # noqa: E402

from sp import robot as reach  # noqa: E402
from sp.errors import RobotError  # noqa: E402
from sp.formats import load  # noqa: E402
from sp.model import UNIT_METRES  # noqa: E402
from sp.plan import Plan  # noqa: E402
from sp.search import plan  # noqa: E402
from sp.world import World  # noqa: E402

from conftest import REPO, SCENES  # noqa: E402

BLOCKS = SCENES / "blocks_model.sp"
FACES = SCENES / "reach_faces.sp"
FACES_BASE = "-600,150,0"
TOOLS = REPO / "scenes" / "tools"

# ------------------------------------------------------------------ independent forward kinematics

#: Standard DH (T_i = Rz(theta0 + q) Tz(d) Tx(a) Rx(alpha)), from the URDF headers: Universal
#: Robots' published UR5e table, and ABB's IRB 120 dimensions.
DH = {
    "ur5e": dict(theta0=[0, 0, 0, 0, 0, 0], d=[0.1625, 0, 0, 0.1333, 0.0997, 0.0996],
                 a=[0, -0.425, -0.3922, 0, 0, 0], alpha=[math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0]),
    "irb120": dict(theta0=[0, -math.pi / 2, 0, 0, 0, math.pi], d=[0.290, 0, 0, 0.302, 0, 0.072],
                   a=[0, 0.270, 0.070, 0, 0, 0],
                   alpha=[-math.pi / 2, 0, -math.pi / 2, math.pi / 2, -math.pi / 2, 0]),
}


def dh_fk(robot: str, q) -> np.ndarray:
    """tool0 in the base frame, ``(4, 4)``, from the DH table alone."""
    p = DH[robot]
    T = np.eye(4)
    for th0, d, a, al, qi in zip(p["theta0"], p["d"], p["a"], p["alpha"], q):
        th = th0 + qi
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                          [0, sa, ca, d], [0, 0, 0, 1.0]])
    return T


def quat_to_matrix(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose_to_matrix(p, scale: float = 1.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(p[3:7])
    T[:3, 3] = np.asarray(p[:3], dtype=float) * scale
    return T


def tcp_errors(robot_name: str, step, units: str) -> tuple[float, float]:
    """Largest distance (m) and angle (rad) between the TCP (DH forward kinematics of the stored
    joints, the base, the tool's TCP read from its JSON) and the grasp on the part, over the path."""
    s = UNIT_METRES[units]
    r = step.robot
    tcp = json.loads((TOOLS / f"{r['tool']}.json").read_text())["tcp"]
    T_base = pose_to_matrix(r["base"], s)
    T_tcp = pose_to_matrix(tcp)
    T_grasp = pose_to_matrix(r["grasp"], s)
    worst_p, worst_a = 0.0, 0.0
    for pose, q in zip(step.path, r["joints"]):
        actual = T_base @ dh_fk(robot_name, q) @ T_tcp
        expected = pose_to_matrix(pose, s) @ T_grasp
        worst_p = max(worst_p, float(np.linalg.norm(actual[:3, 3] - expected[:3, 3])))
        c = (np.trace(expected[:3, :3].T @ actual[:3, :3]) - 1) / 2
        worst_a = max(worst_a, math.acos(min(1.0, max(-1.0, c))))
    return worst_p, worst_a


# ------------------------------------------------------------------ shared plans (planned once)


@lru_cache(maxsize=None)
def blocks_plan(robot_name: str = "ur5e") -> Plan:
    asm = load(BLOCKS)
    return plan(asm, robot=reach.ReachChecker(asm, reach.Robot.load(robot_name)))


class Recorder:
    """A ReachChecker that remembers every answer it gave the search."""

    def __init__(self, checker):
        self.checker = checker
        self.stats = checker.stats
        self.calls: list[tuple[str, tuple, bool, str]] = []

    def reach(self, part, path, direction, world):
        r = self.checker.reach(part, path, direction, world)
        self.calls.append((part, tuple(np.round(np.asarray(direction, dtype=float), 6) + 0.0), r.ok, r.reason))
        return r

    def feasible(self, part, path, direction, world):
        r = self.reach(part, path, direction, world)
        return r.ok, r.reason

    def attach(self, step, world):
        return self.checker.attach(step, world)


@lru_cache(maxsize=None)
def faces_plan() -> tuple[Plan, Recorder]:
    asm = load(FACES)
    rec = Recorder(reach.ReachChecker(asm, reach.Robot.load("ur5e"), base=reach.parse_pose(FACES_BASE)))
    return plan(asm, robot=rec), rec


# ------------------------------------------------------------------ robots


@pytest.mark.parametrize("name", ["ur5e", "irb120"])
def test_chain_is_float64_and_matches_the_published_dh_table(name):
    robot = reach.Robot.load(name)
    assert robot.n == 6 and robot.chain.dtype == torch.float64
    rng = np.random.default_rng(0)
    q = rng.uniform(-math.pi, math.pi, size=(64, 6))
    got = robot.flange(q)
    want = np.array([dh_fk(name, qi) for qi in q])
    assert np.max(np.abs(got - want)) < 1e-12


def test_zero_poses_of_the_urdf_headers():
    ur = reach.Robot.load("ur5e").flange(np.zeros((1, 6)))[0]
    assert np.allclose(ur[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-12)
    abb = reach.Robot.load("irb120").flange(np.zeros((1, 6)))[0]
    assert np.allclose(abb[:3, 3], [0.374, 0, 0.630], atol=1e-12)
    assert np.allclose(g.matrix_quat(abb[:3, :3]), [math.sqrt(0.5), 0, math.sqrt(0.5), 0], atol=1e-12)


@pytest.mark.parametrize("name", ["ur5e", "irb120"])
def test_limits_and_collision_shapes_come_from_the_urdf(name):
    import xml.etree.ElementTree as ET
    robot = reach.Robot.load(name)
    root = ET.parse(REPO / "scenes" / "robots" / f"{name}.urdf").getroot()
    moving = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    assert list(robot.joint_names) == [j.get("name") for j in moving]
    assert np.allclose(robot.lower, [float(j.find("limit").get("lower")) for j in moving])
    assert np.allclose(robot.upper, [float(j.find("limit").get("upper")) for j in moving])
    assert len(robot.shapes) == len(root.findall("link/collision"))
    assert {s.kind for s in robot.shapes} <= {"cylinder", "box"}
    assert 0.5 < robot.horizontal_reach < robot.max_reach < 1.5


def test_bad_urdf_and_unknown_names(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
                   "<parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(RobotError, match="limit"):
        reach.Robot.from_urdf(bad)
    with pytest.raises(RobotError, match="ur5e"):
        reach.Robot.load("no_such_robot")
    with pytest.raises(RobotError, match="parallel_gripper"):
        reach.Tool.load("no_such_tool")


# ------------------------------------------------------------------ tools


def test_tools_of_scenes_tools():
    tools = {t.name: t for t in reach.default_tools()}
    assert {"parallel_gripper", "socket_19mm", "socket_10mm", "suction_cup"} <= set(tools)
    for t in tools.values():
        assert len(t.faces) and t.vertices.min() >= -0.2 and t.vertices.max() <= 0.3
        # the TCP is at the far end of the tool's mesh, along the flange's z
        assert t.T_flange_tcp[2, 3] >= t.vertices[:, 2].max() - (t.spec.engagement if t.kind == "socket" else 0) - 1e-9
    gr = tools["parallel_gripper"]
    fingers = gr.finger_boxes(0.05)
    assert len(fingers) == 2 and np.isclose(abs(fingers[0][1][0, 3]) - 0.005, 0.025)
    assert tools["socket_19mm"].finger_boxes(0.05) == []


def test_tool_settings_are_typed(tmp_path):
    d = json.loads((TOOLS / "suction_cup.json").read_text())
    d["suction"]["colour"] = 1
    (tmp_path / "x.json").write_text(json.dumps(d))
    (tmp_path / "suction_cup.obj").write_text((TOOLS / "suction_cup.obj").read_text())
    with pytest.raises(RobotError, match="exactly"):
        reach.Tool.from_json(tmp_path / "x.json")
    d = json.loads((TOOLS / "suction_cup.json").read_text())
    d["magic"] = True
    (tmp_path / "y.json").write_text(json.dumps(d))
    with pytest.raises(RobotError, match="unknown tool settings magic"):
        reach.Tool.from_json(tmp_path / "y.json")


# ------------------------------------------------------------------ grasps


def _grasps(part, direction, **kw):
    asm = load(BLOCKS)
    rc = reach.ReachChecker(asm, reach.Robot.load("ur5e"), **kw)
    return reach.grasp_candidates(rc.geometry((part,)), np.asarray(direction, float), rc.tools, rc.scale,
                                  forced=rc.forced)


def test_a_fastener_gets_the_socket_that_fits_its_head_along_its_axis():
    grasps, notes = _grasps("lbolt_1", (0, 1, 0))
    sockets = [x for x in grasps if x.tool.kind == "socket"]
    assert sockets and {x.tool.name for x in sockets} == {"socket_19mm"}
    assert any("socket_10mm" in n and "does not fit" in n for n in notes)
    for x in sockets:
        assert np.allclose(x.T_part_tcp[:3, 3], [1, 8.25, 1])          # the top of the head
        assert np.allclose(x.T_part_tcp[:3, 2], [0, -1, 0])            # along the axis, into the bolt
        assert x.tier < min(y.tier for y in grasps if y.tool.kind != "socket")


def test_a_block_is_gripped_across_faces_perpendicular_to_its_removal():
    grasps, _ = _grasps("topblock_1", (0, 1, 0))
    grip = [x for x in grasps if x.tool.kind == "gripper"]
    assert grip
    for x in grip:
        z, xa = x.T_part_tcp[:3, 2], x.T_part_tcp[:3, 0]
        assert np.allclose(z, [0, -1, 0])                              # the tool points along -removal
        assert abs(xa @ [0, 1, 0]) < 1e-12                             # the fingers close across it
        width = 2.0 if abs(xa[0]) > 0.5 else 4.0                       # topblock is 2 x 1 x 4 in
        assert np.isclose(x.opening, width * 0.0254 + 2 * x.tool.spec.clearance)
        assert 5.0 < x.T_part_tcp[1, 3] < 6.0                          # inside the part, below its top


def test_the_suction_cup_avoids_the_hole_in_the_face():
    grasps, _ = _grasps("inblock_1", (1, 0, 0))
    cups = [x for x in grasps if x.tool.kind == "suction"]
    assert cups
    r_cup = (cups[0].tool.spec.cup_radius + cups[0].tool.spec.margin) / 0.0254
    for x in cups:
        c = x.T_part_tcp[:3, 3]
        assert np.isclose(c[0], 5.0)                                   # on the x = 5 face
        assert np.hypot(c[1] - 2, c[2] - 2) >= 0.25 + r_cup - 1e-9     # clear of bhole1_10
        assert 1 + r_cup - 1e-9 <= c[1] <= 3 - r_cup + 1e-9 and 1 + r_cup - 1e-9 <= c[2] <= 3 - r_cup + 1e-9


def test_tool_option_forces_one_tool():
    grasps, _ = _grasps("topblock_1", (0, 1, 0), tool=reach.Tool.load("suction_cup"))
    assert grasps and {x.tool.name for x in grasps} == {"suction_cup"}
    assert {x.tier for x in grasps} == {0}


def test_base_in_front_of_the_approach_face():
    asm = load(BLOCKS)
    robot = reach.Robot.load("ur5e")
    w = World(asm)
    for a in np.eye(3).tolist() + (-np.eye(3)).tolist():
        a = np.asarray(a)
        p = reach.base_pose(w.boundary, a, robot, reach.BasePlacement(), 0.0254)
        R = g.quat_matrix(p[3:7])
        assert np.allclose(R[:, 0], -a)                                # facing the assembly
        face = float(np.dot(np.abs(a), 0.5 * w.boundary.size) + a @ w.boundary.center)
        dist = (float(p[:3] @ a) - face) * 0.0254
        assert np.isclose(dist, 0.8 * robot.horizontal_reach)


# ------------------------------------------------------------------ IK


def test_batched_ik_solves_reachable_targets_and_equals_the_loop():
    robot = reach.Robot.load("ur5e")
    q_true = reach.random_configurations(robot, 400, seed=1)
    # away from singularities (where damped least squares creeps): the smallest singular value of
    # the Jacobian at least 0.02
    J = robot.chain.jacobian_tensor(torch.tensor(q_true)).numpy()
    q_true = q_true[np.linalg.svd(J, compute_uv=False).min(axis=1) >= 0.02][:200]
    T = robot.flange(q_true)
    q0 = reach.random_configurations(robot, 200, seed=2)
    st = reach.IKSettings()
    r = reach.solve_ik(robot, T, q0, st)
    assert r.q.shape == (200, 6) and r.converged.shape == (200,)
    ok = r.converged & robot.within_limits(r.q)
    assert ok.mean() >= 0.8  # one random start; the planner uses several
    R = st.restarts
    many = reach.solve_ik(robot, np.repeat(T, R, axis=0), reach.random_configurations(robot, 200 * R, seed=3), st)
    assert (many.converged & robot.within_limits(many.q)).reshape(200, R).any(axis=1).mean() >= 0.98
    assert np.all(r.pos_err[ok] <= st.pos_tol) and np.all(r.rot_err[ok] <= st.rot_tol)
    got = robot.flange(r.q[ok])
    assert np.max(np.abs(got - T[ok])) < 1e-5
    for i in range(0, 200, 40):  # one at a time: the same answer
        one = reach.solve_ik(robot, T[i:i + 1], q0[i:i + 1], st)
        assert one.converged[0] == r.converged[i] and np.allclose(one.q[0], r.q[i], atol=1e-9)


def test_path_ik_marches_without_jumps():
    robot = reach.Robot.load("ur5e")
    # a 20 cm straight line of the flange, pointing down, in front of the robot
    poses = []
    for s in np.linspace(0, 1, 11):
        T = np.eye(4)
        T[:3, :3] = np.diag([1.0, -1.0, -1.0])
        T[:3, 3] = [0.5, -0.1 + 0.2 * s, 0.2]
        poses.append(T)
    pik = reach.solve_path_ik(robot, np.array(poses)[None], reach.random_configurations(robot, 8, 0))
    assert pik.ok.any()
    for i in np.nonzero(pik.ok)[0]:
        assert np.max(np.abs(np.diff(pik.joints[i], axis=0))) <= reach.IKSettings().jump
        assert np.max(np.abs(robot.flange(pik.joints[i]) - np.array(poses))) < 1e-5
        assert pik.margin[i] == pytest.approx(robot.margin(pik.joints[i]))


# ------------------------------------------------------------------ units


def test_a_unitless_scene_is_refused_with_how_to_give_units(tmp_path):
    text = BLOCKS.read_text().replace("units(inch).", "")
    (tmp_path / "nounits.sp").write_text(text)
    asm = load(tmp_path / "nounits.sp")
    assert asm.units is None
    opts = reach.ReachOptions("ur5e")
    with pytest.raises(RobotError) as e:
        reach.reach_checker(asm, opts)
    assert "units(mm)." in str(e.value) and "--units" in str(e.value)
    from sp.cli import main
    assert main(["plan", str(tmp_path / "nounits.sp"), "--robot", "ur5e", "-o", str(tmp_path / "p.json")]) == 1
    # --units gives them
    asm = load(tmp_path / "nounits.sp", units="inch")
    assert reach.reach_checker(asm, opts).scale == 0.0254


def test_robot_base_option():
    assert np.allclose(reach.parse_pose("1,2,3"), [1, 2, 3, 1, 0, 0, 0])
    assert np.allclose(reach.parse_pose("1,2,3,0,0,0,2"), [1, 2, 3, 0, 0, 0, 1])
    for bad in ("1,2", "a,b,c", "1,2,3,0,0,0,0"):
        with pytest.raises(RobotError, match="robot-base"):
            reach.parse_pose(bad)


# ------------------------------------------------------------------ the blocks model (must show)


def test_blocks_model_every_step_reachable_and_checked():
    p = blocks_plan("ur5e")
    assert p.complete and len(p.steps) == 12
    asm = load(BLOCKS)
    robot = reach.Robot.load("ur5e")
    for s in p.steps:
        r = s.robot
        assert r["reachable"] is True and r["name"] == "ur5e"
        assert len(r["joints"]) == len(s.path) and all(len(q) == 6 for q in r["joints"])
        assert np.all(robot.within_limits(np.array(r["joints"])))
        # a fastener (the bolts) is turned out with the socket that fits its head; any other part is
        # gripped or held by suction, never by a socket
        if s.part.startswith(("sbolt", "lbolt")):
            assert r["tool"] == "socket_19mm", (s.part, r["tool"])
        else:
            assert r["tool"] in ("parallel_gripper", "suction_cup"), (s.part, r["tool"])
    assert {s.robot["tool"] for s in p.steps} >= {"socket_19mm", "parallel_gripper"}
    rep = sp.check(asm, p)
    assert rep.ok, rep.problems
    # and after a JSON round trip
    assert sp.check(asm, Plan.loads(p.dumps())).ok


@pytest.mark.parametrize("robot", ["ur5e"])
def test_fk_of_the_chosen_joints_reproduces_the_grasp_along_every_path(robot):
    """Independent of the IK code (and of pytorch-kinematics): DH forward kinematics in numpy."""
    p = blocks_plan(robot)
    for s in p.steps:
        dp, da = tcp_errors(robot, s, p.units)
        assert dp <= 1e-3 and da <= math.radians(0.5), (s.part, dp, da)
        assert dp < 1e-5 and da < 1e-4  # converged far below the tolerance


def test_the_assembly_plan_reverses_the_joints():
    asm = load(BLOCKS)
    a = blocks_plan("ur5e").assembly()
    assert a.steps[0].robot["joints"][-1] == blocks_plan("ur5e").steps[-1].robot["joints"][0]
    assert sp.check(asm, a).ok


def test_reach_is_deterministic_for_a_seed():
    asm = load(BLOCKS)
    robot = reach.Robot.load("ur5e")
    step = blocks_plan("ur5e").steps[0]
    out = []
    for _ in range(2):
        rc = reach.ReachChecker(asm, robot, ik=reach.IKSettings(seed=7))
        out.append(rc.attach(replace(step, robot=None), World(asm)).robot)
    assert out[0] == out[1]


# ------------------------------------------------------------------ sp check rejects tampering


@lru_cache(maxsize=None)
def _world_before(k: int):
    """The checker's view of step ``k`` of the blocks plan: a world with the parts present then."""
    asm = load(BLOCKS)
    p = blocks_plan("ur5e")
    w = World(asm, tolerance=p.tolerance)
    w.set_present(set(asm.names) - {q for s in p.steps[:k + 1] for q in s.parts})
    return asm, p, w


def _problems(k: int, robot_rec: dict, present=None) -> list[str]:
    asm, p, w = _world_before(k)
    if present is not None:
        saved = w.present
        w.set_present(present)
    try:
        s = replace(p.steps[k], robot=robot_rec)
        return reach.check_step_robot(asm, p, s, w)
    finally:
        if present is not None:
            w.set_present(saved)


def test_check_accepts_the_plan_step():
    assert _problems(0, blocks_plan("ur5e").steps[0].robot) == []


def test_check_rejects_a_joint_off_the_grasp():
    rec = json.loads(json.dumps(blocks_plan("ur5e").steps[0].robot))
    rec["joints"][1][2] += 0.01
    msgs = _problems(0, rec)
    assert msgs and "from the grasp" in msgs[0] and "pose 2" in msgs[0]


def test_check_rejects_joints_beyond_their_limits():
    rec = json.loads(json.dumps(blocks_plan("ur5e").steps[0].robot))
    rec["joints"][0][2] += 2 * math.pi  # the elbow: the same pose, but outside [-pi, pi]
    msgs = _problems(0, rec)
    assert any("elbow_joint" in m and "outside" in m for m in msgs)


def test_check_rejects_a_jump_between_poses():
    robot = reach.Robot.load("ur5e")
    rec = json.loads(json.dumps(blocks_plan("ur5e").steps[0].robot))
    q = np.array(rec["joints"])
    # another IK branch for the last pose: its forward kinematics is right, but the arm cannot get
    # there along the path from the first pose's joints
    T = robot.flange(q[-1:])
    seeds = reach.random_configurations(robot, 64, 3)
    r = reach.solve_ik(robot, np.repeat(T, 64, axis=0), seeds)
    other = [x for x, c in zip(r.q, r.converged) if c and np.max(np.abs(__import__("sp.robot.ik", fromlist=["_wrap"])._wrap(x - q[-1]))) > 0.5]
    assert other
    rec["joints"][-1] = [float(v) for v in other[0]]
    msgs = _problems(0, rec)
    assert msgs and ("jump" in msgs[0] or "cannot follow" in msgs[0])


def test_check_finds_the_tool_in_a_present_part():
    """base_1 leaves last, gripped across y; with every part still present the fingers are in
    topblock_1 and overhang_1."""
    p = blocks_plan("ur5e")
    k = len(p.steps) - 1
    assert p.steps[k].part == "base_1"
    asm = load(BLOCKS)
    msgs = _problems(k, p.steps[k].robot, present=set(asm.names) - {"base_1"})
    assert msgs and any("overlaps" in m for m in msgs)


def test_check_needs_units():
    asm, p, w = _world_before(0)
    nounits = replace(asm, units=None)
    msgs = reach.check_step_robot(nounits, replace(p, units=None), p.steps[0], w)
    assert msgs and "units(mm)." in msgs[0]


# ------------------------------------------------------------------ only some faces reachable


def test_faces_scene_plans_without_a_robot():
    asm = load(FACES)
    assert asm.units == "mm"
    assert plan(asm).complete


def test_faces_unreachable_part_is_reported_and_the_rest_removed():
    p, rec = faces_plan()
    assert not p.complete
    assert [(u.parts, u.reason) for u in p.unresolved] == [(("far_block",), "unreachable")]
    assert sorted(q for s in p.steps for q in s.parts) == sorted(["plate", "fin", "stop_block", "rail", "slider"])
    assert all(s.robot["reachable"] for s in p.steps)
    assert all(not ok for part, _, ok, _ in rec.calls if part == "far_block")
    assert sp.check(load(FACES), p).ok


def test_faces_order_changes_when_the_tool_does_not_fit():
    p, rec = faces_plan()
    order = [s.part for s in p.steps]
    first_fin = next(c for c in rec.calls if c[0] == "fin")
    assert first_fin[2] is False and "stop_block" in first_fin[3]   # the fingers would hit it
    assert order.index("stop_block") < order.index("fin")
    assert np.allclose(p.steps[order.index("fin")].approach, first_fin[1])  # same approach, later


def test_faces_approach_changes_when_a_direction_is_unreachable():
    p, rec = faces_plan()
    failed = {c[1] for c in rec.calls if c[0] == "slider" and not c[2]}
    assert failed
    step = next(s for s in p.steps if s.part == "slider")
    assert tuple(np.round(step.approach, 6) + 0.0) not in failed


def test_faces_fixed_base_is_the_same_for_every_step():
    p, _ = faces_plan()
    assert all(np.allclose(s.robot["base"], reach.parse_pose(FACES_BASE)) for s in p.steps)


# ------------------------------------------------------------------ the command line (slow)


@pytest.mark.slow
def test_cli_plan_and_check_with_a_robot(tmp_path):
    from sp.cli import main
    out = tmp_path / "blocks.json"
    assert main(["-q", "plan", str(BLOCKS), "--robot", "ur5e", "-o", str(out)]) == 0
    d = json.loads(out.read_text())
    assert all(s["robot"]["joints"] for s in d["steps"])
    assert main(["-q", "check", str(BLOCKS), str(out)]) == 0
    out2 = tmp_path / "faces.json"
    assert main(["-q", "plan", str(FACES), "--robot", "ur5e", f"--robot-base={FACES_BASE}",
                 "-o", str(out2)]) == 2
    assert main(["-q", "check", str(FACES), str(out2)]) == 0


@pytest.mark.slow
def test_irb120_plans_the_blocks_model():
    p = blocks_plan("irb120")
    assert p.complete and sp.check(load(BLOCKS), p).ok
    for s in p.steps:
        dp, da = tcp_errors("irb120", s, p.units)
        assert dp <= 1e-3 and da <= math.radians(0.5)
