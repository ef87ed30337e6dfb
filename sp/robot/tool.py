"""The tools on the robot's flange and how they hold a part: the tool files, the gripper, socket and
suction specs, grasps, and the grasp candidates made from a part's geometry.

The tools (:class:`Tool`)
    ``scenes/tools/NAME.json``: the tool centre point (TCP) in the flange frame, a kind with typed
    settings (unknown settings are an error) and a small ``.obj`` mesh of the tool's fixed part.
    ``parallel_gripper`` (0-140 mm stroke; its two fingers are boxes placed at each grasp's
    opening), ``socket_19mm`` and ``socket_10mm`` (nutrunners whose socket takes a head of a given
    radius), ``suction_cup`` (a 20 mm cup).

Grasp candidates (:func:`grasp_candidates`), from the part's nominal mesh and attributes
    - a part with ``tool(NAME)`` uses that tool only; ``--tool`` forces one tool for every part;
    - a ``fastener``: the socket that fits its head, on the head along its axis (the head is the
      wider end about the first principal axis; the TCP on the top of the head, four turns about the
      axis); the gripper across the head as a fall-back;
    - any other part: the gripper across each pair of faces perpendicular to the removal direction
      (the principal and world axes perpendicular to it, or the inertia axes of the section for a
      mesh removed obliquely), the width taken from the section within the grip depth behind the
      front face (40 mm, 12 mm and 5 mm deep: a bolt head or a flange is gripped shallow), each
      with the fingers turned both ways; then the suction cup on flat areas of the face that faces
      the robot (a disc of the cup's radius wholly on the face, holes avoided; the three nearest the
      centre of mass).
    The tool always points along the removal direction reversed, so it comes in along the same line
    it leaves by: checking the tool and the arm along the removal path (the fingers open) checks the
    approach from outside the boundary too.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .. import geometry as g
from ..errors import RobotError
from ..geometry import direction_label
from ..model import Assembly
from .model import find_file, translation

__all__ = ["Tool", "GripperSpec", "SocketSpec", "SuctionSpec", "Grasp", "default_tools", "PartGeometry",
           "part_geometry", "grasp_candidates", "TOOL_DIRS", "direction_label"]

_REPO = Path(__file__).resolve().parents[2]
#: Where tool names (``parallel_gripper``) are looked up, in order.
TOOL_DIRS = (Path("scenes") / "tools", _REPO / "scenes" / "tools")


# ============================================================================================ tools


@dataclass(frozen=True)
class GripperSpec:
    """A parallel-jaw gripper's fingers (metres). The fingers are boxes ``finger_thickness`` along the
    opening direction (TCP x), ``finger_width`` along TCP y, ``finger_length`` along TCP z, their tips
    on the TCP plane; the pads are the last ``pad_length`` of each finger."""

    max_opening: float
    min_width: float
    finger_thickness: float
    finger_width: float
    finger_length: float
    pad_length: float
    clearance: float
    """Gap between each open finger and the part while the tool moves in (and in the collision check)."""


@dataclass(frozen=True)
class SocketSpec:
    """A socket driver: the cavity (``inner_radius``, ``engagement`` deep beyond the TCP) takes a
    fastener head of radius ``inner_radius - fit`` to ``inner_radius``."""

    inner_radius: float
    outer_radius: float
    engagement: float
    fit: float


@dataclass(frozen=True)
class SuctionSpec:
    """A suction cup: a flat disc of ``cup_radius`` (plus ``margin``) must lie on the face."""

    cup_radius: float
    margin: float


_SPECS = {"gripper": GripperSpec, "socket": SocketSpec, "suction": SuctionSpec}


@dataclass(frozen=True, eq=False)
class Tool:
    """A tool on the robot's flange: its tool centre point and its fixed mesh (metres, flange frame)."""

    name: str
    kind: str
    """``"gripper"``, ``"socket"`` or ``"suction"``."""
    path: Path
    T_flange_tcp: np.ndarray
    """``(4, 4)``: the TCP frame in the flange frame."""
    vertices: np.ndarray
    """``(v, 3)`` the fixed mesh, flange frame."""
    faces: np.ndarray
    spec: GripperSpec | SocketSpec | SuctionSpec
    description: str = ""

    @staticmethod
    def load(name_or_path) -> "Tool":
        """A tool by name (``parallel_gripper``: ``scenes/tools/parallel_gripper.json``) or path."""
        return _load_tool(str(find_file(name_or_path, TOOL_DIRS, ".json", "tool")))

    @staticmethod
    def from_json(path) -> "Tool":
        path = Path(path)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise RobotError(f"{path}: cannot read the tool: {e}") from None
        known = {"name", "kind", "description", "mesh", "tcp", "tcp_note", "gripper", "socket", "suction"}
        unknown = sorted(set(d) - known)
        if unknown:
            raise RobotError(f"{path}: unknown tool settings {', '.join(unknown)}")
        kind = d.get("kind")
        if kind not in _SPECS:
            raise RobotError(f"{path}: 'kind' must be one of {', '.join(_SPECS)}")
        raw = d.get(kind)
        cls = _SPECS[kind]
        names = {f.name for f in fields(cls)}
        if not isinstance(raw, dict) or set(raw) != names or \
                not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in raw.values()):
            raise RobotError(f"{path}: '{kind}' needs exactly the non-negative numbers "
                             f"{', '.join(sorted(names))}")
        spec = cls(**{k: float(v) for k, v in raw.items()})
        tcp = d.get("tcp")
        if not (isinstance(tcp, list) and len(tcp) == 7 and all(isinstance(x, (int, float)) for x in tcp)):
            raise RobotError(f"{path}: 'tcp' must be a pose [x, y, z, qw, qx, qy, qz] in metres")
        mesh_path = path.parent / str(d.get("mesh", ""))
        v, f = _read_obj(mesh_path)
        return Tool(str(d.get("name", path.stem)), kind, path, g.pose_matrix(tcp), v, f, spec,
                    str(d.get("description", "")))

    def finger_boxes(self, opening: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """For a gripper open to ``opening`` (metres between the pads): the two finger boxes as
        ``(size (3,), T_tcp_box (4, 4))``, metres; empty for other tools."""
        s = self.spec
        if not isinstance(s, GripperSpec):
            return []
        out = []
        for sign in (1.0, -1.0):
            T = translation([sign * (0.5 * opening + 0.5 * s.finger_thickness), 0.0, -0.5 * s.finger_length])
            out.append((np.array([s.finger_thickness, s.finger_width, s.finger_length]), T))
        return out


@functools.lru_cache(maxsize=32)
def _load_tool(path: str) -> Tool:
    return Tool.from_json(Path(path))


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise RobotError(f"{path}: cannot read the tool mesh: {e.strerror}") from None
    v, f = [], []
    for k, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            if parts[0] == "v":
                v.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                idx = [int(x.split("/")[0]) for x in parts[1:]]
                for i in range(1, len(idx) - 1):
                    f.append([idx[0] - 1, idx[i] - 1, idx[i + 1] - 1])
        except ValueError:
            raise RobotError(f"{path}:{k}: bad OBJ line") from None
    if not v or not f:
        raise RobotError(f"{path}: the tool mesh has no triangles")
    return np.array(v, dtype=np.float64), np.array(f, dtype=np.int32)


def default_tools() -> tuple[Tool, ...]:
    """Every tool of the first tool folder that has any, by name."""
    for d in TOOL_DIRS:
        d = Path(d)
        if d.is_dir():
            found = sorted(d.glob("*.json"))
            if found:
                return tuple(Tool.load(p) for p in found)
    raise RobotError("no tools found (scenes/tools/*.json)")


# =========================================================================================== grasps


@dataclass(frozen=True, eq=False)
class Grasp:
    """Where a tool holds a part: the TCP frame in the part's frame (model units)."""

    tool: Tool
    T_part_tcp: np.ndarray
    """``(4, 4)``, translation in model units."""
    tier: int
    """Preference: the lowest tier with a usable grasp wins (0 a ``tool(...)`` attribute or
    ``--tool``, 1 a socket on a fastener, 2 the gripper, 3 the suction cup)."""
    label: str
    opening: float = 0.0
    """Gripper: the open gap between the pads, metres."""
    rank: int = 0
    """Preference within a tier (0 best): the gripper's deepest grip first."""


@dataclass(frozen=True, eq=False)
class PartGeometry:
    """What grasps are made from: a part's (or a group's) nominal surface, model units."""

    v: np.ndarray
    """``(v, 3)`` vertices."""
    f: np.ndarray
    """``(t, 3)`` triangles."""
    centroid: np.ndarray
    """``(3,)`` centre of mass (uniform density)."""
    attributes: tuple
    principal: tuple
    """The parts' principal axes (:func:`sp.geometry.principal_axes`), best first."""


def part_geometry(assembly: Assembly, names, tess=None) -> PartGeometry:
    """The :class:`PartGeometry` of the parts ``names`` (a name or a tuple of names) of ``assembly``."""
    from ..mesh import part_mesh
    names = (names,) if isinstance(names, str) else tuple(names)
    vs, fs, n0 = [], [], 0
    attrs: list = []
    axes: list = []
    vol_c = np.zeros(3)
    vol = 0.0
    for nm in names:
        part = assembly.part(nm)
        mesh = part_mesh(part, tess=tess) if tess is not None else part_mesh(part)
        v = np.asarray(mesh.vertices, dtype=np.float64)
        f = np.asarray(mesh.faces, dtype=np.int64)
        vs.append(v)
        fs.append(f + n0)
        n0 += len(v)
        w = abs(float(mesh.volume)) if len(f) else 0.0
        c = np.asarray(mesh.center_mass) if w > 0 else v.mean(axis=0)
        vol_c += w * c
        vol += w
        attrs.extend(part.attributes)
        axes.extend(g.principal_axes(part))
    v = np.concatenate(vs)
    centroid = vol_c / vol if vol > 0 else v.mean(axis=0)
    return PartGeometry(v, np.concatenate(fs), centroid, tuple(attrs), tuple(axes))


def _frame(z, x) -> np.ndarray:
    """Rotation with columns ``x, z x x, z`` (``x`` orthogonalised against ``z``)."""
    z = g.unit(z)
    x = g.unit(np.asarray(x, dtype=np.float64) - np.dot(x, z) * z)
    R = np.eye(3)
    R[:, 0], R[:, 1], R[:, 2] = x, np.cross(z, x), z
    return R


def _T(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def _perpendicular(a) -> np.ndarray:
    return g.plane_frame(a)[0]


def _attr_tool(attributes) -> str | None:
    for at in attributes:
        if at.name == "tool" and at.args and isinstance(at.args[0], str):
            return at.args[0]
    return None


def grasp_candidates(geom: PartGeometry, direction, tools, scale: float, *, forced: Tool | None = None
                     ) -> tuple[list[Grasp], list[str]]:
    """Grasp candidates for a part removed along ``direction`` (unit, model frame), and the reasons
    why a tool had none. ``scale``: metres per model unit. ``forced``: only this tool (``--tool``)."""
    a = g.unit(direction)
    notes: list[str] = []
    out: list[Grasp] = []
    want = _attr_tool(geom.attributes)
    fastener = any(at.name == "fastener" for at in geom.attributes)
    if forced is not None:
        pool = [(forced, 0)]
    elif want is not None:
        match = [t for t in tools if t.name == want]
        if not match:
            try:
                match = [Tool.load(want)]
            except RobotError:
                notes.append(f"the part asks for tool {want}, which is not known")
        pool = [(t, 0) for t in match]
    else:
        pool = []
        for t in tools:
            if t.kind == "socket":
                if fastener:
                    pool.append((t, 1))
            elif t.kind == "gripper":
                pool.append((t, 2))
            else:
                pool.append((t, 3))
    for tool, tier in pool:
        before = len(out)
        if tool.kind == "socket":
            out.extend(_socket_grasps(geom, tool, tier, scale, notes))
        elif tool.kind == "gripper":
            out.extend(_gripper_grasps(geom, a, tool, tier, scale, notes))
        else:
            out.extend(_suction_grasps(geom, a, tool, tier, scale, notes))
        if len(out) == before and not any(n.startswith(tool.name) for n in notes):
            notes.append(f"{tool.name}: no place to hold the part")
    return out, notes


def _fastener_head(geom: PartGeometry) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """The head of a headed fastener: ``(top centre, outward axis, head radius, head height)`` in
    model units, from the first principal axis and the radii of the surface about it."""
    if not geom.principal:
        return None
    u = g.unit(geom.principal[0])
    c = geom.centroid
    d = geom.v - c
    t = d @ u
    r = np.linalg.norm(d - np.outer(t, u), axis=1)
    pos, neg = t > 1e-12, t < -1e-12
    if not pos.any() or not neg.any():
        return None
    rp, rn = float(r[pos].max()), float(r[neg].max())
    if abs(rp - rn) <= 0.02 * max(rp, rn):
        return None  # no end is wider: a pin or a stud, not a headed fastener
    side = 1.0 if rp > rn else -1.0
    ts = side * t
    top = float(ts.max())
    r_head = max(rp, rn)
    rim = (r >= 0.98 * r_head) & (ts > 0)
    height = top - float(ts[rim].min()) if rim.any() else 0.0
    # the axis line through the head's rim centre (the centroid may sit off the axis of a long shank)
    on = geom.v[rim]
    if len(on):
        centre_off = on.mean(axis=0) - c
        centre_off -= np.dot(centre_off, u) * u
    else:
        centre_off = np.zeros(3)
    return c + centre_off + side * top * u, side * u, r_head, height


def _socket_grasps(geom, tool: Tool, tier: int, scale: float, notes) -> list[Grasp]:
    s: SocketSpec = tool.spec
    head = _fastener_head(geom)
    if head is None:
        notes.append(f"{tool.name}: the part has no head to put a socket on")
        return []
    top, out_dir, r_head, height = head
    rh = r_head * scale
    if not (s.inner_radius - s.fit <= rh <= s.inner_radius):
        notes.append(f"{tool.name}: does not fit a head of radius {rh * 1000:.3g} mm "
                     f"(it takes {1000 * (s.inner_radius - s.fit):.3g}-{1000 * s.inner_radius:.3g} mm)")
        return []
    if height * scale <= s.engagement:
        notes.append(f"{tool.name}: the head ({height * scale * 1000:.3g} mm) is lower than the socket's "
                     f"engagement ({s.engagement * 1000:.3g} mm)")
        return []
    z = -out_dir
    x0 = _perpendicular(z)
    out = []
    for k in range(4):
        R = _frame(z, x0) @ _rot_z(k * math.pi / 2)
        out.append(Grasp(tool, _T(R, top), tier, f"{tool.name} on the head, turned {90 * k} deg"))
    return out


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _zone_points(v, f, a, lo: float, hi: float) -> np.ndarray:
    """Points of the surface whose depth along ``a`` is in ``[lo, hi]``: the vertices there and where
    the edges cross the two planes (the section's extremes lie among them)."""
    t = v @ a
    pts = [v[(t >= lo) & (t <= hi)]]
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    ta, tb = t[e[:, 0]], t[e[:, 1]]
    for plane in (lo, hi):
        cross = (ta - plane) * (tb - plane) < 0
        if cross.any():
            ea, eb = e[cross, 0], e[cross, 1]
            s = (plane - t[ea]) / (t[eb] - t[ea])
            pts.append(v[ea] + s[:, None] * (v[eb] - v[ea]))
    return np.concatenate(pts)


def _across_axes(geom: PartGeometry, a, zone) -> list[np.ndarray]:
    """Unit axes perpendicular to ``a`` to grip across: the part's principal axes and the world axes
    that are perpendicular to ``a`` (the normals of its faces, for a block); when none is, the
    inertia axes of the section near the front (a mesh removed along an oblique direction)."""
    out: list[np.ndarray] = []

    def add(b) -> None:
        b = np.asarray(b, dtype=np.float64)
        if abs(float(np.dot(b, a))) > 0.02:
            return
        b = g.unit(b - np.dot(b, a) * a)
        i = int(np.argmax(np.abs(b)))
        if b[i] < 0:
            b = -b
        if all(abs(float(np.dot(b, o))) < 0.999 for o in out):
            out.append(b + 0.0)

    for b in list(geom.principal) + [np.eye(3)[k] for k in range(3)]:
        add(b)
    if not out and len(zone) >= 3:
        x, y, _ = g.plane_frame(a)
        d = zone - zone.mean(axis=0)
        p2 = np.stack([d @ x, d @ y], axis=1)
        w, vec = np.linalg.eigh(p2.T @ p2)
        for k in np.argsort(-w):
            add(vec[0, k] * x + vec[1, k] * y)
    return out


def _gripper_grasps(geom: PartGeometry, a, tool: Tool, tier: int, scale: float, notes) -> list[Grasp]:
    s: GripperSpec = tool.spec
    t = geom.v @ a
    front, back = float(t.max()), float(t.min())
    depth = front - back
    c_max = min(s.pad_length / scale, 0.7 * depth)
    if c_max * scale < 0.002:
        notes.append(f"{tool.name}: the part is too thin along the removal direction to grip")
        return []
    # grip depths: the pads' length (or most of the part), and shallow grips for parts whose front
    # is a narrow feature (a bolt head, a flange): 12 mm and 5 mm
    depths: list[float] = []
    for c in (c_max, 0.012 / scale, 0.005 / scale):
        c = min(c, c_max)
        if all(abs(c - o) * scale > 0.001 for o in depths):
            depths.append(c)
    out = []
    widths = []
    for rank, c in enumerate(depths):
        zone = _zone_points(geom.v, geom.f, a, front - c, front)
        for b in _across_axes(geom, a, zone):
            cax = np.cross(a, b)
            pb, pc = zone @ b, zone @ cax
            w = float(pb.max() - pb.min())
            widths.append(w * scale)
            opening = w * scale + 2 * s.clearance
            if opening > s.max_opening or w * scale < s.min_width:
                continue
            origin = 0.5 * (pb.max() + pb.min()) * b + 0.5 * (pc.max() + pc.min()) * cax + (front - c) * a
            for sign in (1.0, -1.0):
                R = _frame(-a, sign * b)
                out.append(Grasp(tool, _T(R, origin), tier,
                                 f"{tool.name} across {direction_label(b)}, {c * scale * 1000:.3g} mm deep"
                                 f"{'' if sign > 0 else ' (turned)'}", opening, rank))
    if not out and widths:
        if max(widths) < s.min_width:
            notes.append(f"{tool.name}: the part is at most {max(widths) * 1000:.4g} mm across, narrower than "
                         f"the {s.min_width * 1000:.4g} mm the fingers can hold")
        else:
            notes.append(f"{tool.name}: no width of the part between {s.min_width * 1000:.4g} mm and the "
                         f"{(s.max_opening - 2 * s.clearance) * 1000:.4g} mm the fingers open to "
                         f"(it is {min(widths) * 1000:.4g} mm or more across)")
    return out


def _suction_grasps(geom: PartGeometry, a, tool: Tool, tier: int, scale: float, notes) -> list[Grasp]:
    s: SuctionSpec = tool.spec
    v, f = geom.v, geom.f
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(n, axis=1)
    ok = area2 > 0
    nn = np.zeros_like(n)
    nn[ok] = n[ok] / area2[ok, None]
    facing = ok & (nn @ a > math.cos(math.radians(1.0)))
    if not facing.any():
        notes.append(f"{tool.name}: no flat face toward the robot")
        return []
    depth = tri[:, 0] @ a
    size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    tol = 1e-6 * size
    r = (s.cup_radius + s.margin) / scale
    x, y, _ = g.plane_frame(a)
    out: list[Grasp] = []
    planes = sorted({round(float(d) / tol) for d in depth[facing]}, reverse=True)
    for key in planes[:2]:
        on = facing & (np.abs(depth - key * tol) <= 2 * tol)
        if 0.5 * float(area2[on].sum()) < math.pi * r * r:
            continue
        p2 = np.stack([tri[on] @ x, tri[on] @ y], axis=-1)  # (T, 3, 2)
        lo, hi = p2.reshape(-1, 2).min(axis=0) + r, p2.reshape(-1, 2).max(axis=0) - r
        if np.any(hi < lo):
            continue
        step = 0.5 * r
        gx = np.arange(lo[0], hi[0] + 1e-12, step)
        gy = np.arange(lo[1], hi[1] + 1e-12, step)
        if len(gx) * len(gy) > 4096:  # a big face: a coarser grid is enough
            k = math.sqrt(len(gx) * len(gy) / 4096)
            gx = np.linspace(lo[0], hi[0], max(2, int(len(gx) / k)))
            gy = np.linspace(lo[1], hi[1], max(2, int(len(gy) / k)))
        centres = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)
        ring = [np.zeros((1, 2))]
        for rr, m in ((r, 24), (0.66 * r, 16), (0.33 * r, 8)):
            ang = np.linspace(0, 2 * math.pi, m, endpoint=False)
            ring.append(rr * np.stack([np.cos(ang), np.sin(ang)], axis=1))
        ring = np.concatenate(ring)
        good = _covered(centres, ring, p2)
        if not good.any():
            continue
        cm = np.array([geom.centroid @ x, geom.centroid @ y])
        cand = centres[good]
        order = np.argsort(np.linalg.norm(cand - cm, axis=1), kind="stable")
        chosen: list[np.ndarray] = []
        for i in order:
            if all(np.linalg.norm(cand[i] - o) >= 2 * r for o in chosen):
                chosen.append(cand[i])
            if len(chosen) == 3:
                break
        d0 = float(np.mean(depth[on]))
        for cpt in chosen:
            origin = cpt[0] * x + cpt[1] * y + d0 * a
            for k in range(2):
                R = _frame(-a, x) @ _rot_z(k * math.pi)
                out.append(Grasp(tool, _T(R, origin), tier,
                                 f"{tool.name} on the {direction_label(a)} face{' (turned)' if k else ''}"))
        if out:
            break
    if not out:
        notes.append(f"{tool.name}: no flat area of {2000 * s.cup_radius:.3g} mm across on the face "
                     "toward the robot")
    return out


def _covered(centres: np.ndarray, ring: np.ndarray, tri2: np.ndarray) -> np.ndarray:
    """For each centre ``(C, 2)``: whether every point ``centre + ring`` lies in a triangle of
    ``tri2`` ``(T, 3, 2)``."""
    C, P = len(centres), len(ring)
    pts = (centres[:, None, :] + ring[None, :, :]).reshape(-1, 2)
    inside = np.zeros(len(pts), dtype=bool)
    a, b, c = tri2[:, 0], tri2[:, 1], tri2[:, 2]
    v0, v1 = b - a, c - a
    den = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    keep = np.abs(den) > 1e-30
    a, v0, v1, den = a[keep], v0[keep], v1[keep], den[keep]
    chunk = max(1, 200000 // max(1, len(a)))
    eps = 1e-9
    for i in range(0, len(pts), chunk):
        p = pts[i:i + chunk]
        d = p[:, None, :] - a[None, :, :]
        u = (d[..., 0] * v1[None, :, 1] - d[..., 1] * v1[None, :, 0]) / den[None, :]
        w = (v0[None, :, 0] * d[..., 1] - v0[None, :, 1] * d[..., 0]) / den[None, :]
        inside[i:i + chunk] = np.any((u >= -eps) & (w >= -eps) & (u + w <= 1 + eps), axis=1)
    return inside.reshape(C, P).all(axis=1)

