"""The pictures drawn headless: a still of an assembly or of one moment of a plan (matplotlib,
:func:`still`, :func:`save_png`) and the whole plan as an animated GIF (pillow, :func:`animation`,
:class:`Gif`). The parts are drawn by a z-buffer of their triangles (correct where parts touch),
with outlines where parts meet and at creases; labels, arrows, the boundary and the robot are drawn
over it. matplotlib and pillow are imported where they are used."""

from __future__ import annotations

import base64
import io
import logging
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import geometry as g
from .robot import RobotView
from .scene import arrow, box_edges, color_of, dir_label, display_meshes, track
from .states import Frame, PartView, frame_at, frames
from .style import OUT_OPACITY, ROBOT_COLOR, STATE_COLORS, Style, VizError, make_style
from .view import make_view

__all__ = ["still", "save_png", "Gif", "animation", "SUPERSAMPLE"]

log = logging.getLogger("sp")


_STILL_CLASS = None


def _mpl():
    """matplotlib's Agg canvas and a Figure that shows itself in a notebook as a PNG (a figure made
    without pyplot has no notebook display of its own)."""
    global _STILL_CLASS
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise VizError("PNG and GIF pictures need matplotlib (pip install matplotlib)") from None
    if _STILL_CLASS is None:
        class Still(Figure):
            """A matplotlib figure from :func:`still`; a notebook shows it as a PNG."""

            def _repr_png_(self) -> bytes:
                buf = io.BytesIO()
                self.savefig(buf, format="png", dpi=self.dpi, facecolor=self.get_facecolor())
                return buf.getvalue()

        _STILL_CLASS = Still
    return _STILL_CLASS, FigureCanvasAgg


def _rgb(hexcolor: str) -> np.ndarray:
    h = hexcolor.lstrip("#")
    return np.array([int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4)])


def _rasterize(P: np.ndarray, width: int, height: int, chunk: int = 1 << 21) -> tuple[np.ndarray, np.ndarray]:
    """A z-buffer: for triangles ``P (n, 3, 3)`` in pixels (x right, y down, depth: larger is
    nearer), the nearest triangle at each pixel centre. Returns ``(depth, index)``, each
    ``(height * width,)``; index -1 where no triangle covers the pixel."""
    depth = np.full(width * height, -np.inf)
    index = np.full(width * height, -1, dtype=np.int64)
    if not len(P):
        return depth, index
    x, y, z = P[:, :, 0], P[:, :, 1], P[:, :, 2]
    x0 = np.clip(np.ceil(x.min(axis=1) - 0.5), 0, width).astype(np.int64)
    x1 = np.clip(np.floor(x.max(axis=1) - 0.5) + 1, 0, width).astype(np.int64)
    y0 = np.clip(np.ceil(y.min(axis=1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(y.max(axis=1) - 0.5) + 1, 0, height).astype(np.int64)
    bw, bh = np.maximum(x1 - x0, 0), np.maximum(y1 - y0, 0)
    area2 = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    keep = np.flatnonzero((bw > 0) & (bh > 0) & (np.abs(area2) > 1e-12))
    counts = bw[keep] * bh[keep]
    start = 0
    while start < len(keep):
        cum = np.cumsum(counts[start:])
        stop = start + max(1, int(np.searchsorted(cum, chunk, side="right")))
        t_sel, c = keep[start:stop], counts[start:stop]
        start = stop
        t = np.repeat(t_sel, c)
        off = np.arange(int(c.sum())) - np.repeat(np.cumsum(c) - c, c)
        px = x0[t] + off % bw[t]
        py = y0[t] + off // bw[t]
        sx, sy = px + 0.5, py + 0.5
        xa, ya, xb, yb, xc, yc = x[t, 0], y[t, 0], x[t, 1], y[t, 1], x[t, 2], y[t, 2]
        a = area2[t]
        w0 = ((xb - sx) * (yc - sy) - (xc - sx) * (yb - sy)) / a
        w1 = ((xc - sx) * (ya - sy) - (xa - sx) * (yc - sy)) / a
        w2 = 1.0 - w0 - w1
        inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9)
        if not np.any(inside):
            continue
        pix = (py * width + px)[inside]
        d = (w0 * z[t, 0] + w1 * z[t, 1] + w2 * z[t, 2])[inside]
        t = t[inside]
        np.maximum.at(depth, pix, d)
        win = d >= depth[pix]
        index[pix[win]] = t[win]
    return depth, index


SUPERSAMPLE = 2


class _Painter:
    """Draws frames into one matplotlib figure (reused for every frame of a GIF): the parts by a
    z-buffer (correct where parts touch, which the painter's algorithm is not), outlines where
    parts meet and at creases, and labels, arrows, boundary and robot drawn over it."""

    def __init__(self, assembly, plan, style: Style, all_frames: list[Frame], size, dpi: int):
        Figure, FigureCanvasAgg = _mpl()
        self.asm, self.plan, self.st = assembly, plan, style
        self.view = view = make_view(assembly, plan, style, all_frames)
        self.meshes = display_meshes(assembly)
        self.index = {n: k for k, n in enumerate(assembly.names)}
        self._cache: dict = {}
        self._where: dict[int, tuple[float, float]] = {}
        self.tri = {}
        for n in assembly.names:
            m = self.meshes[n]
            tri = m.vertices[m.faces] if len(m.faces) else np.zeros((0, 3, 3))
            nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            ln = np.linalg.norm(nrm, axis=1)
            ok = ln > 0
            nrm[ok] /= ln[ok, None]
            self.tri[n] = (tri, nrm)
        # an orthographic camera: e toward the viewer, r to the right, u up on the picture
        e = g.unit(view.eye)
        r = np.cross(view.up, e)
        if np.linalg.norm(r) < 1e-9:
            r = np.cross(g.plane_frame(e)[0], e)
        r = g.unit(r)
        u = np.cross(e, r)
        self.cam = np.stack([r, u, e])
        self.light = g.unit(e + 0.55 * view.up + 0.35 * r)
        w, h = size
        self.size = (int(w), int(h))
        self.fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi, facecolor="white")
        FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0, 0, 1, 1))
        # fit every frame's content between a title line and a legend line
        c = view.points @ self.cam.T
        lo, hi = c.min(axis=0), c.max(axis=0)
        pad = 0.03 * float(np.max(hi - lo) or 1.0)
        lo, hi = lo - pad, hi + pad
        top, bottom, side = 0.09 * h, 0.07 * h, 0.03 * w
        span = np.maximum(hi[:2] - lo[:2], 1e-12)
        self.scale = min((w - 2 * side) / span[0], (h - top - bottom) / span[1])
        self.offset = np.array([side + 0.5 * (w - 2 * side - self.scale * span[0]) - self.scale * lo[0],
                                top + 0.5 * (h - top - bottom - self.scale * span[1]) + self.scale * hi[1]])

    def project(self, pts) -> np.ndarray:
        """World points ``(n, 3)`` to picture pixels ``(n, 2)`` (x right, y down)."""
        c = np.asarray(pts, dtype=float).reshape(-1, 3) @ self.cam.T
        return np.column_stack([self.offset[0] + self.scale * c[:, 0], self.offset[1] - self.scale * c[:, 1]])

    def _triangles(self, parts: list[PartView], ss: int):
        """Front-facing triangles of ``parts`` in pixels, with their colours, parts and normals."""
        P, colors, part, normals = [], [], [], []
        for pv in parts:
            tri, nrm = self.tri[pv.name]
            if not len(tri):
                continue
            R = g.quat_matrix(pv.pose[3:7])
            n = nrm @ R.T
            front = n @ self.cam[2] > 1e-9
            tri, n = tri[front], n[front]
            c = (tri.reshape(-1, 3) @ R.T + pv.pose[:3]) @ self.cam.T
            px = np.column_stack([ss * (self.offset[0] + self.scale * c[:, 0]),
                                  ss * (self.offset[1] - self.scale * c[:, 1]), c[:, 2]])
            P.append(px.reshape(-1, 3, 3))
            shade = 0.45 + 0.55 * np.clip(n @ self.light, 0.0, 1.0)
            base = _rgb(color_of(self.st, self.index[pv.name], pv.state))
            colors.append(np.clip(base[None, :] * shade[:, None] + 0.06 * (1 - shade[:, None]), 0, 1))
            part.append(np.full(len(n), self.index[pv.name]))
            normals.append(n)
        if not P:
            return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        return np.concatenate(P), np.concatenate(colors), np.concatenate(part), np.concatenate(normals)

    def _tool_triangles(self, rv: RobotView, ss: int):
        """The robot's tool (world coordinates already), every face: its winding is not trusted."""
        tri = rv.tool_vertices[rv.tool_faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(n, axis=1)
        n[ln > 0] /= ln[ln > 0, None]
        n *= np.where(n @ self.cam[2] < 0, -1.0, 1.0)[:, None]
        c = tri.reshape(-1, 3) @ self.cam.T
        px = np.column_stack([ss * (self.offset[0] + self.scale * c[:, 0]),
                              ss * (self.offset[1] - self.scale * c[:, 1]), c[:, 2]]).reshape(-1, 3, 3)
        shade = 0.45 + 0.55 * np.clip(n @ self.light, 0.0, 1.0)
        col = np.clip(_rgb(ROBOT_COLOR)[None, :] * shade[:, None], 0, 1)
        return px, col, np.full(len(n), len(self.index)), n

    def _layer(self, f: Frame, ghosts: bool, ss: int):
        """The z-buffer of the parts that are out (``ghosts``) or not. The parts that stay still
        during a step are rasterized once per step (a GIF redraws only the moving part)."""
        w, h = self.size[0] * ss, self.size[1] * ss
        key = (f.step, ghosts, ss)
        if key not in self._cache:
            if len(self._cache) > 4:
                self._cache.clear()
            still = [pv for pv in f.parts if (pv.state == "out") == ghosts and pv.state != "moving"]
            P, col, part, nrm = self._triangles(still, ss)
            depth, idx = _rasterize(P, w, h)
            self._cache[key] = (depth, idx, col, part, nrm)
        depth, idx, col, part, nrm = self._cache[key]
        hidden = None
        moving = [pv for pv in f.parts if pv.state == "moving"] if not ghosts else []
        tool = None if ghosts or not self.st.robot or f.robot is None or f.robot.tool_vertices is None \
            else f.robot
        if moving or tool is not None:
            P, col2, part2, nrm2 = self._triangles(moving, ss)
            if tool is not None:
                Pt, colt, partt, nrmt = self._tool_triangles(tool, ss)
                P, col2 = np.concatenate([P, Pt]), np.concatenate([col2, colt])
                part2, nrm2 = np.concatenate([part2, partt]), np.concatenate([nrm2, nrmt])
            d2, i2 = _rasterize(P, w, h)
            near = d2 > depth
            # where a still part is in front of the moving part: the moving part's own buffer
            behind = (i2 >= 0) & ~near
            hidden = (np.where(behind, d2, -np.inf).reshape(h, w),
                      np.where(behind, i2 + len(col), -1).reshape(h, w))
            depth = np.where(near, d2, depth)
            idx = np.where(near, i2 + len(col), idx)
            col, part, nrm = np.concatenate([col, col2]), np.concatenate([part, part2]), np.concatenate([nrm, nrm2])
        if not np.any(idx >= 0):
            return None
        return depth.reshape(h, w), idx.reshape(h, w), col, part, nrm, hidden

    @staticmethod
    def _edges(idx, part, normals, depth, jump: float) -> np.ndarray:
        """Pixels on an outline: where the part changes, at creases and at depth jumps (tested only
        where the triangle changes, which is rare)."""
        edge = np.zeros(idx.shape, dtype=bool)
        h, w = idx.shape
        flat_i, flat_d, flat_e = idx.ravel(), depth.ravel(), edge.ravel()
        for shift in (1, w):
            a = np.flatnonzero(flat_i[:-shift] != flat_i[shift:])
            if shift == 1:
                a = a[(a % w) != w - 1]
            b = a + shift
            ia, ib = flat_i[a], flat_i[b]
            both = (ia >= 0) & (ib >= 0)
            e = ~both  # a part against the background
            pa, pb = part[np.maximum(ia, 0)], part[np.maximum(ib, 0)]
            e |= both & (pa != pb)
            same = both & (pa == pb)
            crease = np.einsum("ij,ij->i", normals[ia[same]], normals[ib[same]]) < 0.85
            with np.errstate(invalid="ignore"):
                crease |= np.abs(flat_d[a[same]] - flat_d[b[same]]) > jump
            e[np.flatnonzero(same)[crease]] = True
            flat_e[a[e]] = True
            flat_e[b[e]] = True
        return edge

    def render(self, f: Frame) -> np.ndarray:
        """The parts of a frame as an ``(h, w, 3) float`` picture."""
        ss = SUPERSAMPLE
        w, h = self.size[0] * ss, self.size[1] * ss
        img = np.ones((h, w, 3), dtype=np.float32)
        jump = 0.03 * float(np.max(self.view.hi - self.view.lo))
        solid = self._layer(f, False, ss)
        opaque_depth = np.full((h, w), -np.inf)
        pid = np.full((h, w), -1, dtype=np.int64)
        if solid is not None:
            depth, idx, col, part, nrm, hidden = solid
            hit = idx >= 0
            img[hit] = col[idx[hit]]
            pid[hit] = part[idx[hit]]
            edge = self._edges(idx, part, nrm, depth, jump)
            img[edge] *= 0.35
            opaque_depth = depth
            if self.st.xray and hidden is not None and np.any(hidden[1] >= 0):
                # the moving part shows through the parts in front of it
                d_m, i_m = hidden
                seen = i_m >= 0
                img[seen] = 0.45 * img[seen] + 0.55 * col[i_m[seen]]
                pid[seen] = part[i_m[seen]]
                e_m = self._edges(i_m, part, nrm, d_m, jump) & seen
                img[e_m] *= 0.5
        if self.st.removed == "ghost":
            ghost = self._layer(f, True, ss)
            if ghost is not None:
                depth, idx, col, part, nrm, _ = ghost
                over = (idx >= 0) & (depth > opaque_depth)
                a = OUT_OPACITY + 0.1
                img[over] = (1 - a) * img[over] + a * col[idx[over]]
                pid[over] = part[idx[over]]
                edge = self._edges(idx, part, nrm, depth, jump) & over
                img[edge] *= 0.8
        self._where = self._label_points(pid[::ss, ::ss])
        out = img[0::ss, 0::ss].copy()
        for i in range(ss):
            for j in range(ss):
                if i or j:
                    out += img[i::ss, j::ss]
        return out / (ss * ss)

    @staticmethod
    def _label_points(pid: np.ndarray) -> dict[int, tuple[float, float]]:
        """For each part seen in the picture: a pixel of it near the middle of what is seen."""
        ys, xs = np.nonzero(pid >= 0)
        ids = pid[ys, xs]
        out = {}
        if not len(ids):
            return out
        n = np.bincount(ids)
        mx, my = np.bincount(ids, xs) / np.maximum(n, 1), np.bincount(ids, ys) / np.maximum(n, 1)
        for k in np.flatnonzero(n):
            sel = ids == k
            d = (xs[sel] - mx[k]) ** 2 + (ys[sel] - my[k]) ** 2
            j = int(np.argmin(d))
            out[int(k)] = (float(xs[sel][j]) + 0.5, float(ys[sel][j]) + 0.5)
        return out

    def draw(self, f: Frame) -> None:
        ax, st = self.ax, self.st
        ax.cla()
        ax.set_axis_off()
        w, h = self.size
        ax.imshow(self.render(f), extent=(0, w, h, 0), interpolation="antialiased")
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        view = self.view
        fs = max(6.0, min(w, h) / 70)
        if st.boundary and view.boundary is not None:
            for a, b in box_edges(view.boundary.lo, view.boundary.hi):
                p = self.project([a, b])
                ax.plot(p[:, 0], p[:, 1], color="#888888", lw=0.8, ls=(0, (4, 3)))
        if st.paths and self.plan is not None:
            for s in self.plan.steps:
                p = self.project(track(self.meshes, s))
                ax.plot(p[:, 0], p[:, 1], color="#f58518", lw=1.0, ls=":")
                for _, alt in s.alternatives:
                    p = self.project(track(self.meshes, replace(s, path=np.asarray(alt, dtype=float))))
                    ax.plot(p[:, 0], p[:, 1], color="#54a24b", lw=0.8, ls="--")
        if st.robot and f.robot is not None and len(f.robot.links):
            for a, b in f.robot.links:
                p = self.project([a, b])
                ax.plot(p[:, 0], p[:, 1], color=ROBOT_COLOR, lw=3.0, solid_capstyle="round")
            p = self.project(f.robot.links.reshape(-1, 3))
            ax.plot(p[:, 0], p[:, 1], ls="none", marker="o", ms=3, color="#222222")
        if st.approach and f.approach is not None:
            a, b = arrow(view.boundary or g.Box(view.lo, view.hi), f.approach)
            pa, pb = self.project([a, b])
            ax.annotate("", xy=pb, xytext=pa, arrowprops=dict(arrowstyle="-|>", color="#222222", lw=1.6))
            ax.text(pa[0], pa[1], " approach " + dir_label(f.approach), fontsize=fs, color="#222222",
                    ha="left", va="center")
        if st.labels:
            em = 0.85 * fs * self.fig.dpi / 72
            placed: list[tuple[float, float, float, float]] = []
            for pv in f.parts:
                p = self._where.get(self.index[pv.name])
                if p is None:  # hidden behind other parts, or out and not drawn
                    continue
                # a free place near the part: the first of a few shifts up and down that overlaps no
                # label placed before
                half_w, half_h = 0.33 * em * len(pv.name) + 0.3 * em, 0.75 * em
                for dy in (0, 1, -1, 2, -2, 3, -3):
                    y = p[1] + dy * 2 * half_h
                    box = (p[0] - half_w, p[0] + half_w, y - half_h, y + half_h)
                    if not any(box[0] < b[1] and b[0] < box[1] and box[2] < b[3] and b[2] < box[3]
                               for b in placed):
                        break
                else:
                    y = p[1]
                    box = (p[0] - half_w, p[0] + half_w, y - half_h, y + half_h)
                placed.append(box)
                ax.text(p[0], y, pv.name, fontsize=fs * 0.85, ha="center", va="center", color="#111111",
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))
        ax.text(0.02 * w, 0.03 * h, st.title if st.title is not None else f.caption, fontsize=fs * 1.15,
                ha="left", va="top", color="#222222")
        if st.color_by == "state":
            x, px = 0.02 * w, fs * self.fig.dpi / 72  # pixels per em
            for s in view.states:
                c = STATE_COLORS[s]
                ax.text(x, 0.975 * h, "\u25a0", color=c, fontsize=fs * 1.2, ha="left", va="bottom")
                ax.text(x + 1.3 * px, 0.975 * h, s, color="#333333", fontsize=fs, ha="left", va="bottom")
                x += px * (2.4 + 0.6 * len(s))

    def rgb(self) -> np.ndarray:
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()


def still(assembly, plan=None, *, step: int | None = None, at: float = 0.5, size=(900, 700), dpi: int = 100,
          **style):
    """A still picture (matplotlib, works headless): the assembly, or the moment ``at`` of step
    ``step`` of ``plan`` (default: the assembled state). Returns a ``matplotlib.figure.Figure``;
    :func:`save_png` writes it."""
    st = make_style(style)
    f = frame_at(assembly, plan, step or 0, at, robot=st.robot)
    p = _Painter(assembly, plan, st, [f], size, dpi)
    p.draw(f)
    return p.fig


def save_png(fig, path) -> Path:
    """Write a matplotlib figure (from :func:`still`) as a PNG."""
    from ..io import atomic_write
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi, facecolor=fig.get_facecolor())
    atomic_write(Path(path), buf.getvalue())
    log.info("wrote %s", path)
    return Path(path)


@dataclass(frozen=True)
class Gif:
    """An animated GIF in memory: ``data`` is the file. A notebook shows it."""

    data: bytes = field(repr=False)
    frames: int = 0
    size: tuple[int, int] = (0, 0)
    durations_ms: tuple[int, ...] = field(repr=False, default=())

    def save(self, path) -> Path:
        from ..io import atomic_write
        atomic_write(Path(path), self.data)
        log.info("wrote %s (%d frames)", path, self.frames)
        return Path(path)

    def _repr_html_(self) -> str:
        return f'<img src="data:image/gif;base64,{base64.b64encode(self.data).decode()}" ' \
               f'width="{self.size[0]}" height="{self.size[1]}"/>'


def animation(assembly, plan, *, frames_per_step: int = 5, size=(480, 360), dpi: int = 80,
              frame_ms: int = 90, hold_ms: int = 700, colors: int = 64, progress=None, **style) -> Gif:
    """The whole plan as an animated GIF: the assembled state, each step in ``frames_per_step``
    frames (a short hold at the start of each step), the end held. ``progress(done, total)`` is
    called after each frame. Returns a :class:`Gif`."""
    if plan is None:
        raise VizError("an animation needs a plan (sp show SCENE --plan PLAN -o OUT.gif)")
    try:
        from PIL import Image
    except ImportError:
        raise VizError("GIF animations need pillow (pip install pillow)") from None
    st = make_style(style)
    fr = frames(assembly, plan, frames_per_step, robot=st.robot)
    p = _Painter(assembly, plan, st, fr, size, dpi)
    images, durations = [], []
    for k, f in enumerate(fr):
        p.draw(f)
        images.append(Image.fromarray(p.rgb()))
        first_or_last = k == 0 or k == len(fr) - 1
        durations.append(2 * hold_ms if first_or_last else (hold_ms // 2 if f.key else frame_ms))
        if progress is not None:
            progress(k + 1, len(fr))
    # one palette for every frame (no flicker), from a strip of a few frames
    sample = [images[i] for i in sorted({0, len(images) // 3, 2 * len(images) // 3, len(images) - 1})]
    strip = Image.new("RGB", (images[0].width, images[0].height * len(sample)))
    for i, im in enumerate(sample):
        strip.paste(im, (0, i * im.height))
    pal = strip.quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    entries = np.array(pal.getpalette()[:3 * colors], dtype=np.int64).reshape(-1, 3)
    # the background stays pure white: the entry nearest to white becomes white
    entries[int(np.argmin(np.abs(entries - 255).sum(axis=1)))] = 255
    flat_palette = entries.astype(np.uint8).ravel().tolist()
    q = []
    for im in images:
        # exact nearest-colour mapping (pillow's own maps near-whites together), per distinct colour
        a = np.asarray(im, dtype=np.int64).reshape(-1, 3)
        packed = (a[:, 0] << 16) | (a[:, 1] << 8) | a[:, 2]
        uniq, inv = np.unique(packed, return_inverse=True)
        rgb = np.column_stack([uniq >> 16, (uniq >> 8) & 255, uniq & 255])
        nearest = np.argmin(((rgb[:, None, :] - entries[None, :, :]) ** 2).sum(axis=2), axis=1)
        p_im = Image.fromarray(nearest[inv].astype(np.uint8).reshape(im.height, im.width))  # "L"
        p_im.putpalette(flat_palette)
        q.append(p_im)
    buf = io.BytesIO()
    q[0].save(buf, format="GIF", save_all=True, append_images=q[1:], duration=durations, loop=0,
              optimize=False, disposal=1)
    w, h = images[0].size
    return Gif(buf.getvalue(), len(images), (w, h), tuple(durations))
