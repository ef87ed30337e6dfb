"""The interactive pictures: a plotly figure of an assembly, of one moment of a plan, or of the whole
plan as an animation with play/pause and a slider (:func:`figure`), and one self-contained HTML page
of it (:func:`save_html`). plotly is imported where it is used."""

from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import geometry as g
from .scene import arrow, box_edges, color_of, dir_label, display_meshes, front_point, track
from .states import Frame, PartView, check_plan, frame_at, frames
from .style import OUT_OPACITY, ROBOT_COLOR, STATE_COLORS, Style, VizError, make_style
from .view import make_view

__all__ = ["figure", "save_html"]

log = logging.getLogger("sp")


def _plotly():
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise VizError("the HTML page and figure() need plotly (pip install plotly)") from None
    return go


def figure(assembly, plan=None, *, step: int | None = None, at: float = 0.5, frames_per_step: int = 8,
           frame_ms: int = 90, **style):
    """An interactive plotly figure.

    With a plan and ``step=None``: the whole plan as an animation with play/pause and a slider (one
    slider position per step). With ``step``: that moment only (see the module's "Steps"). Without
    a plan: the assembly. Options: the fields of :class:`Style`. Returns a
    ``plotly.graph_objects.Figure`` (a notebook shows it; :func:`save_html` writes it).
    """
    go = _plotly()
    st = make_style(style)
    check_plan(assembly, plan)
    if plan is not None and step is None:
        fr = frames(assembly, plan, frames_per_step, robot=st.robot)
    else:
        fr = [frame_at(assembly, plan, step or 0, at, robot=st.robot)]
    meshes = display_meshes(assembly)
    view = make_view(assembly, plan, st, fr)
    names = assembly.names
    index = {n: k for k, n in enumerate(names)}

    def mesh_data(pv: PartView, full: bool) -> dict:
        m = meshes[pv.name]
        v = g.transform_points(pv.pose, m.vertices).astype(np.float32) if len(m.vertices) else \
            np.zeros((0, 3), np.float32)
        d = {"type": "mesh3d", "x": v[:, 0], "y": v[:, 1], "z": v[:, 2]}
        if full:
            hidden = st.removed == "hide" and pv.state == "out"
            d.update(color=color_of(st, index[pv.name], pv.state),
                     opacity=OUT_OPACITY if pv.state == "out" else 1.0, visible=not hidden)
        return d

    def labels_data(f: Frame) -> dict:
        shown = [pv for pv in f.parts if not (st.removed == "hide" and pv.state == "out")]
        # in front of each part (plotly hides text inside a solid)
        c = np.array([front_point(meshes[pv.name], pv.pose, view.eye) for pv in shown]).reshape(-1, 3)
        return {"type": "scatter3d", "x": c[:, 0], "y": c[:, 1], "z": c[:, 2],
                "text": [pv.name for pv in shown]}

    def approach_data(f: Frame) -> list[dict]:
        if f.approach is None:
            return [{"type": "scatter3d", "x": [], "y": [], "z": []},
                    {"type": "cone", "x": [0], "y": [0], "z": [0], "u": [0], "v": [0], "w": [0],
                     "visible": False}]
        box = view.boundary or g.Box(view.lo, view.hi)
        a, b = arrow(box, f.approach)
        d = b - a
        return [{"type": "scatter3d", "x": [a[0], b[0]], "y": [a[1], b[1]], "z": [a[2], b[2]],
                 "text": ["approach " + dir_label(f.approach), ""]},
                {"type": "cone", "x": [b[0]], "y": [b[1]], "z": [b[2]], "u": [d[0]], "v": [d[1]], "w": [d[2]],
                 "visible": True}]

    def robot_data(f: Frame) -> list[dict]:
        if f.robot is None:
            return [{"type": "scatter3d", "x": [], "y": [], "z": []},
                    {"type": "mesh3d", "x": [], "y": [], "z": [], "i": [], "j": [], "k": []}]
        xs, ys, zs = [], [], []
        for a, b in f.robot.links:
            xs += [a[0], b[0], None]
            ys += [a[1], b[1], None]
            zs += [a[2], b[2], None]
        tool = {"type": "mesh3d", "x": [], "y": [], "z": [], "i": [], "j": [], "k": []}
        if f.robot.tool_vertices is not None:
            v, t = f.robot.tool_vertices.astype(np.float32), f.robot.tool_faces.astype(np.int32)
            tool = {"type": "mesh3d", "x": v[:, 0], "y": v[:, 1], "z": v[:, 2], "i": t[:, 0], "j": t[:, 1],
                    "k": t[:, 2]}
        return [{"type": "scatter3d", "x": xs, "y": ys, "z": zs}, tool]

    first = fr[0]
    light = 9e4 * g.unit(view.eye + 0.5 * view.up)
    traces = []
    for pv in first.parts:
        d = mesh_data(pv, True)
        m = meshes[pv.name]
        traces.append(go.Mesh3d(x=d["x"], y=d["y"], z=d["z"], i=m.faces[:, 0].astype(np.int32),
                                j=m.faces[:, 1].astype(np.int32), k=m.faces[:, 2].astype(np.int32),
                                color=d["color"], opacity=d["opacity"], visible=d["visible"], name=pv.name,
                                flatshading=True, hovertemplate=f"{pv.name}<extra></extra>",
                                lighting=dict(ambient=0.45, diffuse=0.75, specular=0.15, roughness=0.6,
                                              fresnel=0.1),
                                lightposition=dict(x=light[0], y=light[1], z=light[2]),
                                showlegend=False))
    t_labels = t_approach = t_robot = None
    if st.labels:
        t_labels = len(traces)
        d = labels_data(first)
        traces.append(go.Scatter3d(x=d["x"], y=d["y"], z=d["z"], text=d["text"], mode="text",
                                   textfont=dict(size=11, color="#222"), hoverinfo="skip", showlegend=False))
    if st.approach:
        t_approach = len(traces)
        la, co = approach_data(first)
        traces.append(go.Scatter3d(x=la["x"], y=la["y"], z=la["z"], text=la.get("text"), mode="lines+text",
                                   line=dict(color="#222", width=6), textposition="top center",
                                   hoverinfo="skip", showlegend=False))
        traces.append(go.Cone(x=co["x"], y=co["y"], z=co["z"], u=co["u"], v=co["v"], w=co["w"],
                              visible=co["visible"], anchor="tip", sizemode="absolute",
                              sizeref=0.25 * float(np.max(view.hi - view.lo)) * 0.35,
                              colorscale=[[0, "#222"], [1, "#222"]], showscale=False, hoverinfo="skip"))
    has_robot = st.robot and any(f.robot is not None for f in fr)
    if has_robot:
        t_robot = len(traces)
        arm, tool = robot_data(first)
        traces.append(go.Scatter3d(x=arm["x"], y=arm["y"], z=arm["z"], mode="lines+markers",
                                   line=dict(color=ROBOT_COLOR, width=9), marker=dict(size=4, color="#222"),
                                   name="robot", hoverinfo="skip", showlegend=False))
        traces.append(go.Mesh3d(x=tool["x"], y=tool["y"], z=tool["z"], i=tool["i"], j=tool["j"], k=tool["k"],
                                color=ROBOT_COLOR, flatshading=True, name="tool", hoverinfo="skip",
                                lighting=dict(ambient=0.45, diffuse=0.75, specular=0.15),
                                lightposition=dict(x=light[0], y=light[1], z=light[2]), showlegend=False))
    if st.boundary and view.boundary is not None:
        e = box_edges(view.boundary.lo, view.boundary.hi)
        xs, ys, zs = ([c for a, b in e for c in (a[k], b[k], None)] for k in range(3))
        traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#888", width=2, dash="dash"),
                                   hoverinfo="skip", showlegend=False, name="boundary"))
    if st.paths and plan is not None:
        xs, ys, zs = [], [], []
        for s in plan.steps:
            tr = track(meshes, s)
            for k, lst in enumerate((xs, ys, zs)):
                lst += list(tr[:, k]) + [None]
        traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#f58518", width=3,
                                                                          dash="dot"),
                                   hoverinfo="skip", showlegend=False, name="paths"))
        # the other removal paths kept per step (sp plan --paths K)
        xs, ys, zs = [], [], []
        for s in plan.steps:
            for _, alt in s.alternatives:
                tr = track(meshes, replace(s, path=np.asarray(alt, dtype=float)))
                for k, lst in enumerate((xs, ys, zs)):
                    lst += list(tr[:, k]) + [None]
        if xs:
            traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#54a24b", width=2,
                                                                              dash="dash"),
                                       hoverinfo="skip", showlegend=False, name="alternative paths"))

    size = view.hi - view.lo
    ratio = size / float(np.max(size))
    title = st.title if st.title is not None else first.caption
    axis = dict(showbackground=True, backgroundcolor="#f4f4f4", gridcolor="#ddd", zerolinecolor="#ccc")
    unit = f" [{assembly.units}]" if assembly.units else ""
    layout = dict(
        title=dict(text=title, x=0.02, xanchor="left"),
        scene=dict(xaxis=dict(range=[view.lo[0], view.hi[0]], autorange=False, title="x" + unit, **axis),
                   yaxis=dict(range=[view.lo[1], view.hi[1]], autorange=False, title="y" + unit, **axis),
                   zaxis=dict(range=[view.lo[2], view.hi[2]], autorange=False, title="z" + unit, **axis),
                   aspectmode="manual", aspectratio=dict(x=ratio[0], y=ratio[1], z=ratio[2]),
                   camera=dict(up=dict(x=view.up[0], y=view.up[1], z=view.up[2]),
                               eye=dict(x=1.7 * view.eye[0], y=1.7 * view.eye[1], z=1.7 * view.eye[2]))),
        margin=dict(l=0, r=0, t=40, b=0), paper_bgcolor="white", uirevision="sp",
        annotations=[_legend(st, view.states)],
    )
    fig = go.Figure(data=traces, layout=layout)
    if len(fr) > 1:
        frs, slider_steps = [], []
        for f in fr:
            if f.key:
                data = [mesh_data(pv, True) for pv in f.parts]
                idx = list(range(len(names)))
            else:
                data = [mesh_data(pv, False) for pv in f.parts if pv.name in f.moving]
                idx = [index[n] for n in f.moving]
            if t_labels is not None:
                data.append(labels_data(f))
                idx.append(t_labels)
            if t_approach is not None and f.key:
                data += approach_data(f)
                idx += [t_approach, t_approach + 1]
            if t_robot is not None:
                data += robot_data(f)
                idx += [t_robot, t_robot + 1]
            frs.append(go.Frame(name=f.name, data=data, traces=idx,
                                layout=dict(title=dict(text=f.caption)) if f.key and st.title is None
                                else None))
            if f.key:
                label = "assembled" if f.step == 0 else ("done" if f.step > len(plan.steps)
                                                         else f"{f.step} {', '.join(f.moving)}")
                slider_steps.append(dict(method="animate", label=label, args=[[f.name], dict(
                    mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))]))
        fig.frames = frs
        play = dict(frame=dict(duration=frame_ms, redraw=True), fromcurrent=True, transition=dict(duration=0),
                    mode="immediate")
        fig.update_layout(
            updatemenus=[dict(type="buttons", direction="left", showactive=False, x=0.02, y=0.02,
                              xanchor="left", yanchor="bottom", pad=dict(r=8, t=4),
                              buttons=[dict(label="play", method="animate", args=[None, play]),
                                       dict(label="pause", method="animate",
                                            args=[[None], dict(frame=dict(duration=0, redraw=False),
                                                               mode="immediate", transition=dict(duration=0))])])],
            sliders=[dict(active=0, x=0.16, y=0.02, len=0.82, xanchor="left", yanchor="bottom",
                          pad=dict(t=4, b=4), currentvalue=dict(prefix="step ", visible=True),
                          transition=dict(duration=0), steps=slider_steps)],
            margin=dict(l=0, r=0, t=40, b=0))
        fig.update_layout(scene_domain=dict(x=[0, 1], y=[0.1, 1]))
    return fig


def _legend(st: Style, states) -> dict:
    if st.color_by == "state":
        text = "  ".join(f"<span style='color:{STATE_COLORS[s]}'>\u25a0</span> {s}" for s in states)
    else:
        text = "faint: out of the assembly"
    return dict(text=text, showarrow=False, xref="paper", yref="paper", x=0.98, y=0.99, xanchor="right",
                yanchor="top", font=dict(size=12, color="#333"))


#: In the page: ``plan.html#step=K`` opens at step K (the slider follows).
_GO_TO_STEP = """
(function () {
  var gd = document.getElementById('{plot_id}');
  function go() {
    var m = /step=(\\d+)/.exec(window.location.hash);
    var frames = (gd._transitionData || {})._frames || [];
    if (!m) return;
    for (var i = 0; i < frames.length; i++) {
      if (frames[i].name.indexOf(m[1] + ':') === 0) {
        Plotly.animate(gd, [frames[i].name], {mode: 'immediate', frame: {duration: 0, redraw: true},
                                               transition: {duration: 0}});
        return;
      }
    }
  }
  go();
  window.addEventListener('hashchange', go);
})();
"""


def save_html(fig, path) -> Path:
    """Write a plotly figure as one self-contained HTML page (plotly.js embedded: works offline)."""
    from ..io import atomic_write
    path = Path(path)
    title = fig.layout.title.text if fig.layout.title and fig.layout.title.text else "sp"
    html = fig.to_html(include_plotlyjs=True, full_html=True, div_id="sp-viz", auto_play=False,
                       config={"displaylogo": False, "responsive": True}, post_script=_GO_TO_STEP,
                       default_height="96vh")
    import html as _html
    html = html.replace("<head>", f"<head><title>{_html.escape(title)}</title>", 1)
    atomic_write(path, html.encode("utf-8"))
    log.info("wrote %s", path)
    return path
