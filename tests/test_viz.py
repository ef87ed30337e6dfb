"""sp.viz and ``sp show``: part states along a plan, the PNG still, the GIF, the HTML page (and, in
headless Chromium, that the page draws the parts and holds its animation frames)."""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import sp
from sp import geometry as g
from sp.plan import Plan, Step, Unresolved

import matplotlib  # noqa: F401 (a dependency: missing, it fails)
import plotly  # noqa: F401 (a dependency: missing, it fails)
import PIL  # noqa: F401 (a dependency: missing, it fails)

import sp.viz as viz  # noqa: E402
from PIL import Image, ImageSequence  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = ROOT / "scenes" / "blocks_model.sp"


@pytest.fixture(scope="module")
def asm():
    return sp.load(BLOCKS)


@pytest.fixture(scope="module")
def plan(asm):
    return sp.plan(asm, scene="scenes/blocks_model.sp")


@pytest.fixture(scope="module")
def plan_file(plan, tmp_path_factory):
    p = tmp_path_factory.mktemp("plan") / "blocks_model.plan.json"
    plan.save(p)
    return p


def _rgb(path_or_image) -> np.ndarray:
    im = path_or_image if isinstance(path_or_image, Image.Image) else Image.open(path_or_image)
    return np.asarray(im.convert("RGB")).astype(int)


def _near(img: np.ndarray, hexcolor: str, tol: int = 60) -> float:
    """Fraction of the pixels within ``tol`` (sum of channel differences) of a colour's hue
    family: the colour scaled by any shade between 0.4 and 1.1."""
    c = np.array([int(hexcolor[i:i + 2], 16) for i in (1, 3, 5)], dtype=float)
    px = img.reshape(-1, 3).astype(float)
    s = np.clip((px @ c) / (c @ c), 0.4, 1.1)
    return float(np.mean(np.abs(px - s[:, None] * c[None, :]).sum(axis=1) < tol))


def assert_shows_parts(img: np.ndarray, min_fraction: float = 0.03, colors=("present",)) -> None:
    """Not blank: many colours, enough non-background pixels, and the state colours asked for."""
    flat = img.reshape(-1, 3)
    background = np.all(flat >= 245, axis=1)
    assert 1 - background.mean() > min_fraction, "the picture is (almost) empty"
    assert len(np.unique(flat // 8, axis=0)) > 20, "the picture has too few colours to show parts"
    for state in colors:
        assert _near(img, viz.STATE_COLORS[state]) > 0.002, f"no {state} part in the picture"


# ------------------------------------------------------------------------------------ states


def test_states_along_a_disassembly(asm, plan):
    n = len(plan.steps)
    f0 = viz.frame_at(asm, plan, 0)
    assert [pv.name for pv in f0.parts] == list(asm.names)
    assert {pv.state for pv in f0.parts} == {"present"}
    assert all(np.allclose(pv.pose, g.IDENTITY) for pv in f0.parts)
    k = 3
    f = viz.frame_at(asm, plan, k, at=0.5)
    moving = plan.steps[k - 1].part
    states = {pv.name: pv.state for pv in f.parts}
    assert states[moving] == "moving"
    for s in plan.steps[:k - 1]:
        assert states[s.part] == "out"
    for s in plan.steps[k:]:
        assert states[s.part] == "present"
    pose = {pv.name: pv.pose for pv in f.parts}[moving]
    path = plan.steps[k - 1].path
    assert np.allclose(pose[:3], 0.5 * (path[0, :3] + path[-1, :3]))
    assert f.approach is not None and "remove " + moving in f.caption
    end = viz.frame_at(asm, plan, n + 1)
    assert {pv.state for pv in end.parts} == {"out"}
    with pytest.raises(viz.VizError, match="step must be"):
        viz.frame_at(asm, plan, n + 2)


def test_states_along_an_assembly(asm, plan):
    ap = plan.assembly()
    f0 = viz.frame_at(asm, ap, 0)
    assert {pv.state for pv in f0.parts} == {"out"}
    first = {pv.name: pv.pose for pv in f0.parts}
    for s in ap.steps:
        assert np.allclose(first[s.part], s.path[0])
    end = viz.frame_at(asm, ap, len(ap.steps) + 1)
    assert {pv.state for pv in end.parts} == {"present"}
    assert all(np.allclose(pv.pose, g.IDENTITY) for pv in end.parts)


def test_frames_of_an_animation(asm, plan):
    fr = viz.frames(asm, plan, frames_per_step=4)
    n = len(plan.steps)
    assert len(fr) == 1 + n * 5 + 1
    assert len({f.name for f in fr}) == len(fr)
    keys = [f for f in fr if f.key]
    assert [f.step for f in keys] == list(range(n + 2))


def test_repair_group_and_unresolved_states(asm):
    """A part moved twice (a repair), a group moving as one, and an unresolved part."""
    up = np.array([0.0, 1.0, 0.0])
    out = np.array([[0, 0, 0, 1, 0, 0, 0], [0, 9, 0, 1, 0, 0, 0]], dtype=float)
    steps = (Step("lbolt_1", "remove", out, "straight", up),
             Step(("lbolt_2", "overhang_1"), "remove", out, "straight", up),
             Step("lbolt_1", "insert", out[::-1].copy(), "straight", -up))
    p = Plan("repair", steps, 1e-3, g.Box(np.full(3, -0.1), np.full(3, 9.0)), False,
             (Unresolved(("base_1",), "blocked", ("inblock_1",)),), target="lbolt_1")
    st = lambda f: {pv.name: pv.state for pv in f.parts}  # noqa: E731
    f2 = viz.frame_at(asm, p, 2, at=1.0)
    assert st(f2)["lbolt_2"] == st(f2)["overhang_1"] == "moving"
    assert st(f2)["lbolt_1"] == "out" and st(f2)["base_1"] == "unresolved"
    end = viz.frame_at(asm, p, 4)
    assert st(end)["lbolt_1"] == "present" and st(end)["overhang_1"] == "out"
    assert np.allclose({pv.name: pv.pose for pv in end.parts}["lbolt_1"], g.IDENTITY)


def test_curved_path_is_followed(asm):
    """A path of several poses with a rotation: the part passes through every pose in order."""
    q = g.quat_from_axis_angle([0, 0, 1], math_pi := np.pi / 2)
    path = np.array([g.IDENTITY, g.pose([0, 2, 0]), g.pose([0, 2, 0], q), g.pose([3, 2, 0], q)])
    p = Plan("disassembly", (Step("lbolt_1", "remove", path, "axis-path", None),), 1e-3,
             g.Box(np.zeros(3), np.ones(3)), False)
    fr = viz.frames(asm, p, frames_per_step=30)
    poses = np.array([pv.pose for f in fr if f.step == 1 for pv in f.parts if pv.name == "lbolt_1"])
    assert np.allclose(poses[0], path[0]) and np.allclose(poses[-1], path[-1])
    angles = [g.quat_angle(x[3:]) for x in poses]
    assert np.all(np.diff(angles) >= -1e-9) and max(angles) == pytest.approx(math_pi)
    assert np.all(np.diff(poses[:, 0]) >= -1e-12) and np.all(np.diff(poses[:, 1]) >= -1e-12)


def test_plan_of_another_scene_is_an_error(asm):
    p = Plan("disassembly", (Step("nosuch", "remove", np.array([g.IDENTITY, g.pose([1, 0, 0])]), "straight"),),
             1e-3, g.Box(np.zeros(3), np.ones(3)), True, scene="other.sp")
    with pytest.raises(viz.VizError, match="nosuch.*other.sp"):
        viz.figure(asm, p)


def test_unknown_option_is_an_error(asm):
    with pytest.raises(viz.VizError, match="unknown drawing option"):
        viz.still(asm, colour="red")
    with pytest.raises(viz.VizError, match="color_by"):
        viz.still(asm, color_by="rainbow")


# ------------------------------------------------------------------------------------ pictures


def test_png_still_of_the_assembly_and_of_a_step(asm, plan, tmp_path):
    out = viz.save_png(viz.still(asm, labels=True, boundary=True, size=(640, 480)), tmp_path / "a.png")
    img = _rgb(out)
    assert img.shape == (480, 640, 3)
    assert_shows_parts(img, 0.08)
    out = viz.save_png(viz.still(asm, plan, step=6, at=0.5, approach=True, boundary=True, paths=True,
                                 labels=True), tmp_path / "s6.png")
    img = _rgb(out)
    assert img.shape == (700, 900, 3)
    assert_shows_parts(img, 0.05, colors=("present", "moving", "out"))


def test_png_colour_by_part(asm, tmp_path):
    img = _rgb(viz.save_png(viz.still(asm, color_by="part", size=(400, 300)), tmp_path / "p.png"))
    assert_shows_parts(img, 0.05, colors=())
    seen = sum(_near(img, c) > 0.002 for c in viz.PART_COLORS)
    assert seen >= 4, "parts are not in colours of their own"


def test_zbuffer_shows_the_nearer_part(asm, tmp_path):
    """Where two parts touch, the nearer one is drawn (the painter's algorithm gets this wrong):
    looking down -y at the assembly, the topblock (on top of the base) covers the base."""
    fig = viz.still(asm, eye=(0, 1, 0), up=(0, 0, -1), color_by="part", size=(300, 300))
    img = _rgb(viz.save_png(fig, tmp_path / "top.png"))
    top = viz.PART_COLORS[asm.names.index("topblock_1") % len(viz.PART_COLORS)]
    assert _near(img, top) > 0.03


def test_gif_of_the_plan(asm, plan, tmp_path):
    calls = []
    gif = viz.animation(asm, plan, frames_per_step=2, size=(320, 240),
                        progress=lambda done, total: calls.append((done, total)))
    n = len(plan.steps)
    assert gif.frames == 1 + 3 * n + 1 and calls[-1] == (gif.frames, gif.frames)
    path = gif.save(tmp_path / "plan.gif")
    assert path.stat().st_size < 400_000
    im = Image.open(path)
    assert im.format == "GIF" and im.size == (320, 240) and im.n_frames == gif.frames
    frames = [_rgb(f.copy()) for f in ImageSequence.Iterator(im)]
    assert_shows_parts(frames[0], 0.03)
    assert_shows_parts(frames[len(frames) // 2], 0.03)
    assert max(_near(f, viz.STATE_COLORS["moving"]) for f in frames) > 0.01, "no moving part"
    assert np.all(frames[0][0, 0] == 255), "the background is not white"

    assert np.abs(frames[0] - frames[-1]).sum() > 0, "the animation does not change"
    assert "data:image/gif;base64," in gif._repr_html_()


def test_gif_needs_a_plan(asm):
    with pytest.raises(viz.VizError, match="needs a plan"):
        viz.animation(asm, None)


def test_plotly_figure_frames_and_controls(asm, plan):
    fig = viz.figure(asm, plan, frames_per_step=3, labels=True, approach=True, boundary=True)
    n = len(plan.steps)
    assert len(fig.frames) == 1 + 4 * n + 1
    meshes = [t for t in fig.data if t.type == "mesh3d"]
    assert [t.name for t in meshes] == list(asm.names)
    slider = fig.layout.sliders[0]
    assert len(slider.steps) == n + 2
    assert slider.steps[0].label == "assembled" and slider.steps[-1].label == "done"
    labels = [b.label for b in fig.layout.updatemenus[0].buttons]
    assert labels == ["play", "pause"]
    assert fig.layout.updatemenus[0].buttons[0].args[1]["fromcurrent"] is True
    # the key frame of a step recolours every part; the others move only the step's part
    key = fig.frames[1 + 4 * 2]
    assert key.name == "3:0.0000" and len([d for d in key.data if d.type == "mesh3d"]) == len(asm.names)
    mid = fig.frames[2 + 4 * 2]
    assert [d for d in mid.data if d.type == "mesh3d"][0].x is not None
    assert len([d for d in mid.data if d.type == "mesh3d"]) == 1
    static = viz.figure(asm, plan, step=4)
    assert not static.frames
    assert "remove " + plan.steps[3].part in static.layout.title.text


def test_html_is_self_contained(asm, plan, tmp_path):
    path = viz.save_html(viz.figure(asm, plan, frames_per_step=2), tmp_path / "plan.html")
    text = path.read_text()
    assert "<title>" in text and 'id="sp-viz"' in text
    assert not re.search(r"<script[^>]+src=", text), "the page loads a script from elsewhere"
    assert "plotly.js v" in text or "Plotly" in text
    assert path.stat().st_size < 12_000_000


def test_save_dispatches_by_suffix(asm, plan, tmp_path):
    assert viz.save(asm, plan, tmp_path / "x.png", step=2).stat().st_size > 1000
    with pytest.raises(viz.VizError, match=r"\.html, \.png or \.gif"):
        viz.save(asm, plan, tmp_path / "x.jpg")


# ------------------------------------------------------------------------------------ robot


def _robot_plan(plan, joints):
    steps = tuple(Step(s.part, s.action, s.path, s.planner, s.approach,
                       {"name": "ur5e", "base": [0, 0, 0, 1, 0, 0, 0], "tool": "parallel_gripper",
                        "grasp": [0, 0, 0, 1, 0, 0, 0], "joints": [joints] * len(s.path), "reachable": True})
                  for s in plan.steps)
    return Plan(plan.operation, steps, plan.tolerance, plan.boundary, plan.complete, scene=plan.scene)


def test_robot_links_from_forward_kinematics(asm, plan, tmp_path):
    rp = _robot_plan(plan, [0.0] * 6)
    f = viz.frame_at(asm, rp, 1, at=0.5)
    links = f.robot.links
    assert links.ndim == 3 and links.shape[1:] == (2, 3) and len(links) >= 5
    # the URDF's note: at q = 0, tool0 is at (-0.8172, -0.2329, 0.0628) m; the scene is in inches
    tip = np.array([-0.8172, -0.2329, 0.0628]) / 0.0254
    assert np.linalg.norm(links[-1, 1] - tip) < 1e-3 / 0.0254
    # the tool holds the moving part where the grasp says (here: the TCP at the part's origin)
    assert f.robot.tool_vertices is not None and len(f.robot.tool_faces)
    held = {pv.name: pv.pose for pv in f.parts}[plan.steps[0].part]
    assert np.max(np.linalg.norm(f.robot.tool_vertices - held[:3], axis=1)) < 0.3 / 0.0254
    fig = viz.figure(asm, rp, frames_per_step=1)
    assert [t.name for t in fig.data if t.name in ("robot", "tool")] == ["robot", "tool"]
    assert viz.frame_at(asm, rp, 1, robot=False).robot is None
    img = _rgb(viz.save_png(viz.still(asm, rp, step=1, size=(400, 300)), tmp_path / "r.png"))
    assert_shows_parts(img, 0.01)


def test_robot_without_urdf_is_an_error(asm, plan):
    rp = _robot_plan(plan, [0.0] * 6)
    bad = Plan(rp.operation, tuple(Step(s.part, s.action, s.path, s.planner, s.approach,
                                        dict(s.robot, name="no_such_robot")) for s in rp.steps),
               rp.tolerance, rp.boundary, rp.complete)
    with pytest.raises(viz.VizError, match="no_such_robot.*--no-robot"):
        viz.frame_at(asm, bad, 1)


# ------------------------------------------------------------------------------------ the CLI


def _sp(*argv, capsys):
    from sp.cli import main
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_sp_show_writes_html_png_gif(plan_file, tmp_path, capsys):
    outs = [tmp_path / "p.html", tmp_path / "p.png", tmp_path / "p.gif"]
    code, out, err = _sp("show", BLOCKS, "--plan", plan_file, *[x for o in outs for x in ("-o", o)],
                         "--frames-per-step", "2", "--size", "320x240", "--labels", "--json", capsys=capsys)
    assert code == 0, err
    written = json.loads(out)["written"]
    assert [w["kind"] for w in written] == ["html", "png", "gif"]
    assert all(Path(w["path"]).stat().st_size == w["bytes"] > 0 for w in written)
    assert Image.open(outs[1]).size == (320, 240)


def test_sp_show_assembly_only(tmp_path, capsys):
    code, out, err = _sp("show", BLOCKS, "-o", tmp_path / "a.png", "--color-by", "part", capsys=capsys)
    assert code == 0, err
    assert "wrote" in err and out == ""
    assert_shows_parts(_rgb(tmp_path / "a.png"), 0.05, colors=())


@pytest.mark.parametrize("args, message", [
    (["-o", "x.gif"], "give --plan"),
    (["-o", "x.jpg"], "use .html, .png or .gif"),
    (["--plan", "nosuch.json", "-o", "x.png"], "nosuch.json"),
])
def test_sp_show_errors(args, message, tmp_path, capsys):
    argv = [a if not a.startswith("x.") else str(tmp_path / a) for a in args]
    code, out, err = _sp("show", BLOCKS, *argv, capsys=capsys)
    assert code == 1 and message in err and "Traceback" not in err


def test_sp_show_help_has_an_example(capsys):
    with pytest.raises(SystemExit):
        _sp("show", "--help", capsys=capsys)
    out = capsys.readouterr().out
    assert "sp show scenes/blocks_model.sp --plan plan.json -o plan.html" in out


# ------------------------------------------------------------------------------------ the browser

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
                  "--no-first-run", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--hide-scrollbars", "--mute-audio"]


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("CI needs Debian's chromium for the browser test (apt-get install -y chromium)")
        pytest.skip("no chromium on PATH (Debian: apt-get install -y chromium)")
    return exe


def _browse(tmp_path, url: str, *extra, budget_ms: int = 8000) -> subprocess.CompletedProcess:
    exe = _chromium()
    profile = tmp_path / "chromium-profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--window-size=1000,700",
                           f"--virtual-time-budget={budget_ms}", *extra, url],
                          capture_output=True, text=True, timeout=180)


@pytest.fixture(scope="module")
def page(asm, plan, tmp_path_factory):
    d = tmp_path_factory.mktemp("page")
    return viz.save_html(viz.figure(asm, plan, frames_per_step=3, labels=True, approach=True), d / "plan.html")


def test_html_page_draws_the_parts_in_chromium(page, tmp_path):
    shot = tmp_path / "shot.png"
    r = _browse(tmp_path, page.as_uri() + "#step=6", f"--screenshot={shot}")
    assert shot.exists(), r.stderr[-2000:]
    img = _rgb(shot)
    assert img.shape[:2] == (700, 1000)
    assert_shows_parts(img, 0.03, colors=("present", "moving"))


PROBE = """<script>
function spProbe() {
  var gd = document.getElementById('sp-viz');
  if (!gd || !gd._transitionData || !gd._fullLayout) { return setTimeout(spProbe, 100); }
  var frames = gd._transitionData._frames;
  var last = frames[frames.length - 1];
  var r = {frames: frames.length, traces: gd.data.length,
           meshes: gd.data.filter(function (t) { return t.type === 'mesh3d'; }).length,
           slider: gd.layout.sliders[0].steps.length, canvas: document.querySelectorAll('canvas').length,
           last_opacity: last.data[0].opacity, title_before: gd.layout.title.text};
  Plotly.animate(gd, [last.name], {mode: 'immediate', frame: {duration: 0, redraw: true},
                                   transition: {duration: 0}});
  var tries = 0;
  (function wait() {
    if (gd.layout.title.text === r.title_before && tries++ < 50) { return setTimeout(wait, 100); }
    r.title_after = gd.layout.title.text;
    r.opacity_after = gd.data[0].opacity;
    var pre = document.createElement('pre');
    pre.id = 'probe';
    pre.textContent = JSON.stringify(r);
    document.body.appendChild(pre);
  })();
}
setTimeout(spProbe, 500);
</script></body>"""


def test_html_page_holds_the_animation_in_chromium(page, plan, tmp_path):
    probe = tmp_path / "probe.html"
    probe.write_text(page.read_text().replace("</body>", PROBE, 1))
    r = _browse(tmp_path, probe.as_uri(), "--dump-dom")
    m = re.search(r'<pre id="probe">(.*?)</pre>', r.stdout)
    assert m, "the page did not run: " + r.stderr[-2000:]
    got = json.loads(m.group(1).replace("&quot;", '"'))
    n = len(plan.steps)
    assert got["frames"] == 1 + 4 * n + 1
    assert got["meshes"] == 12 and got["slider"] == n + 2 and got["canvas"] >= 1
    assert got["last_opacity"] == pytest.approx(viz.OUT_OPACITY)
    # the page plays: going to the last frame recolours the parts and retitles the page
    assert "assembled" in got["title_before"] and "done" in got["title_after"]
    assert got["opacity_after"] == pytest.approx(viz.OUT_OPACITY)
