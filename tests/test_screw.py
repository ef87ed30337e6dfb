"""Screw removals on threads modelled here (sp.threads), where the true axis and pitch are known.

The model: the true helix is free, a straight pull and the wrong hand are not. The fit: exact on an
analytic helicoid; the lead refinement and the planner's fit find the modelled pitch and hand. The
planner: a helical removal of the right hand and pitch that passes the independent check; the
other hand is blocked; ``sp.plan(asm, planners=("straight", "screw"))`` is complete and checks.
The planner's runs take seconds to tens of seconds on the 2-core machine (collision checks of a
thread in contact cost about 20 ms each); the longer ones are marked slow.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sp import geometry as g
from sp import threads as T
from sp.errors import PlanningError, SceneError
from sp.query import RemovalQuery, Status
from sp.world import World

from planners.screw import Screw, ScrewPlanner, contact_points, fit_screw, refine_screw, screw_pose

# small, coarse models (fast collision checks): 2 to 3 turns engaged
REPO = Path(__file__).resolve().parents[1]

SMALL = dict(length=1.5, nut_height=0.9, segments=12, per_turn=16, clearance=0.06)
# shorter still, for the planner (about 1.5 turns to unscrew)
SHORT = dict(length=1.0, nut_height=0.5, segments=12, per_turn=24, clearance=0.06)


def _world(**kw):
    spec = T.ThreadSpec(**{**SMALL, **kw})
    asm = T.bolt_and_nut(spec)
    return spec, asm, World(asm)


# ------------------------------------------------------------------------------------ the model


@pytest.mark.parametrize("pitch,hand", [(0.6, "right"), (0.8, "left")])
def test_true_helix_is_free_straight_and_wrong_hand_are_not(pitch, hand):
    spec, asm, w = _world(pitch=pitch, hand=hand)
    assert not w.collisions("bolt", g.IDENTITY)
    # a straight pull either way along the axis hits the nut at once
    for d in (np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])):
        sw = w.sweep("bolt", d, w.exit_distance("bolt", d))
        assert sw.blockers == {"nut"}
        assert sw.free_distance < 0.1 * spec.pitch
    # the true helix (the sense that lifts the head off the nut) is free for a full turn
    sense = 1.0 if spec.lead > 0 else -1.0
    for th in np.linspace(0.0, 2 * math.pi, 25)[1:]:
        assert w.is_valid("bolt", T.screw_pose(spec, sense * th)), th
    # the wrong hand (same pitch) and the other sense are blocked within a twelfth of a turn
    wrong = T.ThreadSpec(**{**SMALL, "pitch": pitch, "hand": "left" if hand == "right" else "right"})
    assert not w.is_valid("bolt", T.screw_pose(wrong, sense * math.pi / 6))
    assert not w.is_valid("bolt", T.screw_pose(spec, -sense * math.pi / 6))


def test_interfering_flanks_get_an_allowance():
    spec, asm, w = _world(pitch=0.6, clearance=-0.02)
    assert ("bolt", "nut") in w.allowances
    assert w.allowances[("bolt", "nut")] < 0.05 * 2 * spec.radius
    assert not w.collisions("bolt", g.IDENTITY)
    # at whole layers of the bolt the true helix keeps the overlap as assembled
    layer = 2 * math.pi / (spec.per_turn * spec.bolt_refine)
    for k in (1, 5, 12):
        assert w.is_valid("bolt", T.screw_pose(spec, k * layer))


def test_bad_thread_parameters_are_errors():
    with pytest.raises(SceneError, match="hand"):
        T.ThreadSpec(hand="up")
    with pytest.raises(SceneError, match="pitch"):
        T.ThreadSpec(pitch=-1.0)
    with pytest.raises(SceneError, match="clearance"):
        T.ThreadSpec(clearance=0.2)


def test_write_scene_round_trip(tmp_path):
    from sp.formats import load
    spec = T.ThreadSpec(**SMALL)
    asm = T.bolt_and_nut(spec)
    path = T.write_scene(asm, tmp_path / "pair")
    back = load(path)
    assert back.names == ("bolt", "nut")
    for a, b in zip(asm.parts, back.parts):
        va = np.sort(np.asarray(a.mesh.vertices), axis=0)
        vb = np.sort(np.asarray(b.mesh.vertices), axis=0)
        assert va.shape == vb.shape and np.allclose(va, vb, atol=1e-12)


# ------------------------------------------------------------------------------------ the fit


def _helicoid(axis, point, lead, n=4000, seed=0):
    """Points and exact normals of a helical surface (a worm of an off-centre circle)."""
    rng = np.random.default_rng(seed)
    a = g.unit(axis)
    u, v, _ = g.plane_frame(a)
    phi = rng.uniform(0, 2 * math.pi, n)      # angle about the axis of the section's turn
    psi = rng.uniform(0, 2 * math.pi, n)      # angle around the section's circle
    e, r = 0.15, 0.85
    # the section (in the plane at height lead * phi): a circle of radius r about (e, 0), turned by phi
    cx, cy = e + r * np.cos(psi), r * np.sin(psi)
    x = cx * np.cos(phi) - cy * np.sin(phi)
    y = cx * np.sin(phi) + cy * np.cos(phi)
    z = lead * phi
    P = np.asarray(point) + x[:, None] * u + y[:, None] * v + z[:, None] * a
    # tangents: d/dpsi and d/dphi of the surface
    dpsi = (-r * np.sin(psi) * np.cos(phi) - r * np.cos(psi) * np.sin(phi))[:, None] * u + \
           (-r * np.sin(psi) * np.sin(phi) + r * np.cos(psi) * np.cos(phi))[:, None] * v
    dphi = (-y)[:, None] * u + x[:, None] * v + lead * a
    N = np.cross(dpsi, dphi)
    N /= np.linalg.norm(N, axis=1)[:, None]
    return P, N, np.ones(n)


@pytest.mark.parametrize("lead", [0.6 / (2 * math.pi), -0.9 / (2 * math.pi)])
def test_fit_screw_recovers_an_exact_helicoid(lead):
    axis = g.unit([0.3, -0.2, 1.0])
    point = np.array([0.4, -1.1, 0.7])
    P, N, W = _helicoid(axis, point, lead)
    s = fit_screw(P, N, W)
    assert s is not None
    assert abs(abs(float(np.dot(s.axis, axis))) - 1) < 1e-9
    assert np.linalg.norm(np.cross(s.point - point, axis)) < 1e-8
    assert s.lead == pytest.approx(lead, rel=1e-8)
    assert s.hand == ("right" if lead > 0 else "left")


def test_fit_screw_says_none_for_a_prism():
    # a box's faces admit translations only along its edges: no screw
    P = np.array([[x, y, z] for x in (-1, 1) for y in np.linspace(-1, 1, 5) for z in np.linspace(0, 3, 7)], float)
    N = np.array([[np.sign(p[0]), 0, 0] for p in P])
    Q = P[:, [1, 0, 2]]
    M = N[:, [1, 0, 2]]
    s = fit_screw(np.vstack([P, Q]), np.vstack([N, M]), np.ones(2 * len(P)))
    assert s is None or abs(s.lead) > 1e3


@pytest.mark.parametrize("pitch,hand", [(0.5, "right"), (0.6, "right"), (0.8, "left")])
def test_refine_screw_finds_the_modelled_axis_and_pitch(pitch, hand):
    """From an axis tilted and shifted by 0.01 and a lead 10 % short, the refinement the planner
    uses recovers the thread's pitch, hand and axis."""
    spec = T.ThreadSpec(pitch=pitch, hand=hand)
    bolt = T.bolt_and_nut(spec).parts[0]
    v = np.asarray(bolt.mesh.vertices)
    thread = v[(v[:, 2] > 0.1) & (v[:, 2] < spec.nut_height - 0.1)]
    rough = Screw(g.unit([0.01, 0.0, 1.0]), np.array([0.01, 0.0, 0.0]), 0.9 * spec.lead)
    s = refine_screw(rough, thread, float(np.ptp(thread, axis=0).max()))
    assert s.pitch == pytest.approx(pitch, rel=0.01)
    assert s.hand == hand
    assert abs(float(s.axis[2])) > 1 - 1e-5


def test_screw_pose_is_a_helix_about_an_offset_axis():
    s = Screw(np.array([0.0, 0.0, 1.0]), np.array([2.0, 0.0, 0.0]), 0.1)
    p = screw_pose(s, math.pi)
    moved = g.transform_points(p, np.array([[2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    assert np.allclose(moved[0], [2.0, 0.0, 0.1 * math.pi])     # a point of the axis slides along it
    assert np.allclose(moved[1], [1.0, 0.0, 0.1 * math.pi])     # a point 1 off it turns half round


# ------------------------------------------------------------------------------------ the planner


def test_planner_settings_and_refusals():
    with pytest.raises(PlanningError):
        ScrewPlanner(max_seconds=0)
    with pytest.raises(PlanningError):
        ScrewPlanner(step_deg=90)
    spec, asm, w = _world()
    r = ScrewPlanner().plan(RemovalQuery(("bolt", "nut"), w, (np.array([0.0, 0.0, 1.0]),)))
    assert r.status is Status.BLOCKED and "groups" in r.tried[0]


def test_planner_on_a_free_part_is_honest_within_its_time():
    # the nut alone (bolt removed): a screw is not needed, but any screw found must leave the boundary
    spec, asm, w = _world()
    w.remove("bolt")
    r = ScrewPlanner(max_seconds=5.0, scan=False).plan(
        RemovalQuery("nut", w, (np.array([0.0, 0.0, 1.0]),), time_limit=5.0))
    # nothing holds the nut: its start is valid, and a screw, if it finds one, leaves the boundary
    # along a path the world accepts
    assert r.status is not Status.INVALID_START
    if r.found:
        assert w.outside_boundary("nut", r.path[-1])
        assert all(w.check_motion("nut", a, b).valid for a, b in zip(r.path[:-1], r.path[1:]))


def _short(**kw):
    spec = T.ThreadSpec(**{**SHORT, **kw})
    asm = T.bolt_and_nut(spec)
    return spec, asm, World(asm)


@pytest.mark.parametrize("pitch,hand", [(0.5, "right"), (0.4, "left")])
def test_fitted_screw_has_the_true_axis_pitch_and_hand(pitch, hand):
    spec, asm, w = _short(pitch=pitch, hand=hand)
    own, others = contact_points(w, "bolt")
    found = ScrewPlanner()._fitted(own, others, float(np.max(w.part_box("bolt").size)))
    best = found[0][0]
    assert best.hand == hand
    assert best.pitch == pytest.approx(pitch, rel=0.02)
    assert abs(float(best.axis[2])) > 1 - 1e-4
    assert np.linalg.norm(np.cross(best.point, best.axis)) < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("pitch,hand", [(0.7, "right"), (0.4, "left")])
def test_planner_unscrews_the_bolt_with_the_right_hand_and_pitch(pitch, hand):
    spec, asm, w = _short(pitch=pitch, hand=hand)
    # a generous budget: the outcome must not depend on the machine's speed
    r = ScrewPlanner(max_seconds=600.0).plan(
        RemovalQuery("bolt", w, (np.array([0.0, 0.0, 1.0]),), time_limit=600.0))
    assert r.found, r.tried
    assert r.detail["hand"] == hand
    assert r.detail["pitch"] == pytest.approx(pitch, rel=0.02)
    path = r.path
    assert np.allclose(path[0], g.IDENTITY)
    assert w.outside_boundary("bolt", path[-1])
    # it turned (a helix, not a straight pull) and every segment of it is valid at a quarter of the
    # world's resolution, as the plan format interpolates it
    assert max(g.quat_angle(p[3:7]) for p in path) > math.pi / 2
    for a, b in zip(path[:-1], path[1:]):
        assert w.check_motion("bolt", a, b, resolution=w.resolution / 4).valid
    # the other hand about the same axis is blocked within a tenth of a turn, both ways
    wrong = Screw(np.array([0.0, 0.0, 1.0]), np.zeros(3), -spec.lead, "wrong hand")
    for sense in (1, -1):
        q = screw_pose(wrong, sense * 2 * math.pi / 10)
        assert not w.check_motion("bolt", g.IDENTITY, q, resolution=w.resolution / 4).valid
    # and a straight pull along the axis
    d = np.array([0.0, 0.0, 1.0])
    assert w.sweep("bolt", d, w.exit_distance("bolt", d)).blockers == {"nut"}


@pytest.mark.slow
@pytest.mark.parametrize("pitch,hand", [(0.5, "right"), (0.4, "left")])
def test_plan_straight_and_screw_is_complete_and_checks(pitch, hand):
    import sp
    spec, asm, w = _short(pitch=pitch, hand=hand)
    plan = sp.plan(asm, planners=("straight", "screw"), time_limit=None, query_time_limit=600.0,
                   planner_settings={"screw": {"max_seconds": 600.0}})
    assert plan.complete
    screws = [s for s in plan.steps if max(g.quat_angle(p[3:7]) for p in np.asarray(s.path)) > 1.0]
    assert screws, "the first part out should leave by a screw"
    report = sp.check(asm, plan)
    assert report.ok, report.problems


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["bolt_nut_rh", "bolt_nut_lh_flange"])
def test_plain_plan_unscrews_the_shipped_bolts(scene):
    """``sp plan`` with no flags on the shipped threaded pairs: the default chain and budget find
    the helix (a screw cut short by its first slice resumes where it stopped, first in the next
    round), and the plan passes the independent check."""
    import sp
    asm = sp.load(REPO / "scenes" / "threaded" / scene)
    plan = sp.plan(asm)
    assert plan.complete, plan.unresolved
    assert plan.steps[0].planner == "screw"
    assert max(g.quat_angle(q[3:7]) for q in np.asarray(plan.steps[0].path)) > 1.0
    report = sp.check(asm, plan)
    assert report.ok, report.problems


@pytest.mark.slow
def test_planner_unscrews_interfering_flanks():
    """Flanks that overlap as assembled: the pair's allowance (its overlap, with the plan's margin
    for a faceted thread's variation between layers) lets the true helix out, and the plan checks."""
    import sp
    spec, asm, w = _short(pitch=0.5, clearance=-0.02, per_turn=36)
    assert ("bolt", "nut") in w.allowances
    r = ScrewPlanner(max_seconds=60.0).plan(
        RemovalQuery("bolt", w, (np.array([0.0, 0.0, 1.0]),), time_limit=60.0))
    assert r.found
    plan = sp.plan(asm, planners=("straight", "screw"))
    assert plan.complete and sp.check(asm, plan).ok
