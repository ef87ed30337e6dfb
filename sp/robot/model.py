"""The robot arms: URDF loading, the pytorch-kinematics chains, the link shapes, the built-in robots
(``scenes/robots/``), and the conversions between model units and the robot's metres.

The robot (:class:`Robot`)
    A serial arm from a URDF (``scenes/robots/``): the chain from the root link (the base frame) to
    ``tool0`` (the flange), as a float64 :class:`pytorch_kinematics.SerialChain`. The URDF is parsed
    here with ``xml.etree`` (pytorch-kinematics' parser rounds joint origins to float32 and drops
    ``<collision>``): joint limits, and one collision shape per ``<collision>`` element of a link on
    the chain (cylinder, capsule, box, sphere; a mesh stands in as its box).

Units
    The robot, the tools and the IK work in metres and radians; the scene, the world and the plan's
    poses (``base``, ``grasp``: the TCP in the part's frame) in model units; ``Assembly.units``
    converts (``sp.model.UNIT_METRES``). A robot on a unitless scene is refused with a message that
    says how to give units. :func:`model_to_m` and :func:`pose_matrices` are the conversions the
    other modules share.

torch and pytorch-kinematics are imported by the modules of :mod:`sp.robot` only; ``import sp``
does not import them.
"""

from __future__ import annotations

import functools
import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import geometry as g
from ..errors import RobotError

try:
    import torch
    import pytorch_kinematics as pk
    from pytorch_kinematics.frame import Frame, Joint, Link
except ImportError as _e:  # pragma: no cover - the dependencies are in pyproject.toml
    raise RobotError(f"robot reach needs torch and pytorch-kinematics ({_e}); "
                     "install them: pip install torch pytorch-kinematics") from None

__all__ = ["Robot", "LinkShape", "ROBOT_DIRS", "random_configurations", "DTYPE", "find_file", "translation",
           "model_to_m", "pose_matrices"]

log = logging.getLogger("sp")

DTYPE = torch.float64

_REPO = Path(__file__).resolve().parents[2]
#: Where robot names (``ur5e``) are looked up, in order.
ROBOT_DIRS = (Path("scenes") / "robots", _REPO / "scenes" / "robots")


# ============================================================================================ robot


@dataclass(frozen=True, eq=False)
class LinkShape:
    """One collision shape of a robot link, from a URDF ``<collision>`` element."""

    link: str
    kind: str
    """``"cylinder"``, ``"capsule"`` (both along their local z, centred), ``"box"`` or ``"sphere"``."""
    size: tuple[float, ...]
    """Metres: cylinder and capsule ``(radius, length)``, box ``(x, y, z)``, sphere ``(radius,)``."""
    T_link_shape: np.ndarray
    """``(4, 4)``: the shape's frame in the link frame (metres)."""

    @property
    def half_extents(self) -> np.ndarray:
        """``(3,)`` half sizes of the shape's box in its own frame (metres)."""
        if self.kind == "box":
            return 0.5 * np.asarray(self.size, dtype=np.float64)
        if self.kind == "sphere":
            return np.full(3, self.size[0])
        r, length = self.size
        return np.array([r, r, 0.5 * length + (r if self.kind == "capsule" else 0.0)])


def _floats(text: str | None, n: int, what: str, default: str | None = None) -> list[float]:
    if text is None:
        text = default
    try:
        vals = [float(x) for x in (text or "").split()]
    except ValueError:
        vals = []
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what} needs {n} numbers, not {text!r}")
    return vals


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _origin(el) -> np.ndarray:
    T = np.eye(4)
    if el is None:
        return T
    xyz = _floats(el.get("xyz"), 3, "origin xyz", "0 0 0")
    rpy = _floats(el.get("rpy"), 3, "origin rpy", "0 0 0")
    T[:3, :3] = _rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return T


def _tf(T: np.ndarray):
    return pk.Transform3d(matrix=torch.tensor(T, dtype=DTYPE), dtype=DTYPE)


class Robot:
    """A serial arm from a URDF, in metres and radians.

    ``joint_names``, ``lower``, ``upper`` ``(n,)``: the moving joints from the base to the tool link,
    in chain order; ``shapes``: the collision shapes of the links on that chain; ``chain``: the
    float64 :class:`pytorch_kinematics.SerialChain` from the root link (the base frame) to
    ``tool_link`` (the flange: ``tool0`` when the URDF has it).
    """

    def __init__(self, name: str, path: Path, chain, joint_names, lower, upper,
                 shapes: tuple[LinkShape, ...], tool_link: str, urdf_name: str):
        self.name = name
        self.path = path
        self.urdf_name = urdf_name
        self.chain = chain
        self.joint_names = tuple(joint_names)
        self.n = len(self.joint_names)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.shapes = tuple(shapes)
        self.tool_link = tool_link
        self.frame_index = {n: int(i) for n, i in chain.frame_to_idx.items()}
        self.tool_frame = self.frame_index[tool_link]
        self.shape_frames = np.array([self.frame_index[s.link] for s in self.shapes], dtype=np.int64)
        self._lo_t = torch.tensor(self.lower, dtype=DTYPE)
        self._hi_t = torch.tensor(self.upper, dtype=DTYPE)
        # revolute joints whose range is a whole turn or more wrap around instead of stopping
        revolute = [f.joint.joint_type == "revolute" for f in chain._serial_frames if f.joint.joint_type != "fixed"]
        self._wraps = torch.tensor([r and (hi - lo) >= 2 * math.pi - 1e-9
                                    for r, lo, hi in zip(revolute, self.lower, self.upper)])
        #: how far the flange gets from the base's z axis (metres; the largest of 4096 seeded
        #: random configurations)
        q = random_configurations(self, 4096, 0, full=True)
        p = self.flange(q)[:, :3, 3]
        self.horizontal_reach = float(np.max(np.linalg.norm(p[:, :2], axis=1)))
        #: how far the flange gets from the base origin (metres, the same sample)
        self.max_reach = float(np.max(np.linalg.norm(p, axis=1)))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, {self.n} joints, {self.path})"

    def chain_frames(self) -> list[int]:
        """The frame indices of :meth:`fk`'s first axis in chain order, base first (the links to
        draw a stick figure through)."""
        return sorted(self.frame_index.values())

    # ------------------------------------------------------------------ loading

    @staticmethod
    def load(name_or_path) -> "Robot":
        """A robot by name (``ur5e``: ``scenes/robots/ur5e.urdf``) or by URDF path (cached)."""
        return _load_robot(str(find_file(name_or_path, ROBOT_DIRS, ".urdf", "robot")))

    @staticmethod
    def from_urdf(path, name: str | None = None) -> "Robot":
        path = Path(path)
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            raise RobotError(f"{path}: cannot read the URDF: {e}") from None
        try:
            return _robot_from_xml(root, path, name or path.stem)
        except ValueError as e:
            raise RobotError(f"{path}: {e}") from None

    # ------------------------------------------------------------------ kinematics

    def q_tensor(self, q) -> "torch.Tensor":
        return torch.as_tensor(np.asarray(q, dtype=np.float64) if not torch.is_tensor(q) else q,
                               dtype=DTYPE).reshape(-1, self.n)

    def fk(self, q) -> np.ndarray:
        """Every frame's pose in the base frame: ``(F, B, 4, 4)`` for joint values ``(B, n)``."""
        with torch.no_grad():
            return self.chain.forward_kinematics_tensor(self.q_tensor(q)).numpy()

    def flange(self, q) -> np.ndarray:
        """The tool link's pose in the base frame, ``(B, 4, 4)``."""
        return self.fk(q)[self.tool_frame]

    def bring_within_limits(self, q: "torch.Tensor") -> "torch.Tensor":
        """``q`` ``(B, n)`` brought within the limits: joints with a turn or more of range by whole
        turns (the same pose), the others by clamping."""
        two_pi = 2 * math.pi
        wrapped = self._lo_t + torch.remainder(q - self._lo_t, two_pi)
        q = torch.where(self._wraps & ((q < self._lo_t) | (q > self._hi_t)), wrapped, q)
        return torch.maximum(torch.minimum(q, self._hi_t), self._lo_t)

    def within_limits(self, q, slack: float = 1e-9) -> np.ndarray:
        q = np.asarray(q, dtype=np.float64)
        return np.all((q >= self.lower - slack) & (q <= self.upper + slack), axis=-1)

    def margin(self, q) -> np.ndarray:
        """Smallest distance (radians) of any joint to its nearest limit, over the last axis and any
        leading path axis: ``(B, K, n)`` -> ``(B,)``, ``(K, n)`` -> scalar."""
        q = np.asarray(q, dtype=np.float64)
        m = np.minimum(q - self.lower, self.upper - q)
        return m.min(axis=(-1, -2)) if q.ndim >= 2 else m.min(axis=-1)


@functools.lru_cache(maxsize=16)
def _load_robot(path: str) -> Robot:
    return Robot.from_urdf(Path(path))


def find_file(name_or_path, dirs, suffix: str, what: str) -> Path:
    """The file ``name_or_path`` (an existing ``suffix`` file), or ``NAME + suffix`` in the first of
    ``dirs`` that has it (a :class:`RobotError` that lists the known names when none has)."""
    p = Path(str(name_or_path))
    if p.suffix == suffix and p.is_file():
        return p.resolve()
    stem = p.stem if p.suffix == suffix else str(name_or_path)
    for d in dirs:
        cand = Path(d) / f"{stem}{suffix}"
        if cand.is_file():
            return cand.resolve()
    known = sorted({c.stem for d in dirs if Path(d).is_dir() for c in Path(d).glob(f"*{suffix}")})
    raise RobotError(f"no {what} {str(name_or_path)!r}: give a {suffix} file or one of "
                     f"{', '.join(known) or '(none found)'}")


def _robot_from_xml(root, path: Path, name: str) -> Robot:
    if root.tag != "robot":
        raise ValueError("not a URDF (the root element is not <robot>)")
    links = {}
    for i, ln in enumerate(root.findall("link"), 1):
        lname = ln.get("name")
        if not lname:
            raise ValueError(f"<link> number {i} has no name")
        links[lname] = ln
    joints = root.findall("joint")
    by_child = {}
    for j in joints:
        par, ch = j.find("parent"), j.find("child")
        if par is None or ch is None:
            raise ValueError(f"joint {j.get('name')!r} needs <parent> and <child>")
        for role, el in (("parent", par), ("child", ch)):
            if el.get("link") not in links:
                raise ValueError(f"joint {j.get('name')!r}: its {role} {el.get('link')!r} is not a <link>")
        by_child[ch.get("link")] = j
    roots = [n for n in links if n not in by_child]
    if len(roots) != 1:
        raise ValueError(f"a robot needs exactly one root link, found {', '.join(roots) or 'none'}")
    parents = {j.find("parent").get("link") for j in joints}
    leaves = [n for n in links if n not in parents]
    tool_link = next((n for n in ("tool0", "flange", "ee_link") if n in links), None)
    if tool_link is None:
        if len(leaves) != 1:
            raise ValueError("no tool0 link and more than one leaf link: cannot tell the flange")
        tool_link = leaves[0]
    # the serial chain from the root to the tool link
    path_joints = []
    cur = tool_link
    seen = {cur: 0}  # the links walked so far, child to parent, and their order
    while cur in by_child:
        j = by_child[cur]
        path_joints.append(j)
        cur = j.find("parent").get("link")
        if cur in seen:  # a link that is its own ancestor: the walk would never end
            loop = [ln for ln, k in seen.items() if k >= seen[cur]] + [cur]
            raise ValueError(f"a cycle of joints: link {cur!r} is its own ancestor "
                             f"({' -> '.join(reversed(loop))}, parent to child)")
        seen[cur] = len(seen)
    path_joints.reverse()
    base = roots[0]
    frame_root = Frame(base, link=Link(base), joint=Joint(dtype=DTYPE))
    frame_root.children = []
    cur_frame = frame_root
    names, lower, upper = [], [], []
    chain_links = [base]
    for j in path_joints:
        jtype = j.get("type")
        jname = j.get("name")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ValueError(f"joint {jname!r}: type {jtype!r} is not supported")
        kind = {"continuous": "revolute"}.get(jtype, jtype)
        ax = j.find("axis")
        axis = _floats(ax.get("xyz") if ax is not None else None, 3, f"joint {jname!r} axis", "1 0 0")
        if not np.linalg.norm(axis) > 0:
            raise ValueError(f"joint {jname!r}: zero axis")
        limits = None
        if kind != "fixed":
            lim = j.find("limit")
            if jtype == "continuous":
                lo, hi = -2 * math.pi, 2 * math.pi
            else:
                if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                    raise ValueError(f"joint {jname!r} needs <limit lower upper>")
                lo, hi = float(lim.get("lower")), float(lim.get("upper"))
                if not lo < hi:
                    raise ValueError(f"joint {jname!r}: lower limit {lo} is not below upper {hi}")
            limits = (lo, hi)
            names.append(jname)
            lower.append(lo)
            upper.append(hi)
        child = j.find("child").get("link")
        fr = Frame(child, link=Link(child),
                   joint=Joint(jname, offset=_tf(_origin(j.find("origin"))), joint_type=kind, axis=axis,
                               dtype=DTYPE, limits=limits))
        fr.children = []
        cur_frame.children = [fr]
        cur_frame = fr
        chain_links.append(child)
    if not names:
        raise ValueError("the chain to the tool link has no moving joint")
    chain = pk.SerialChain(pk.Chain(frame_root, dtype=DTYPE), tool_link, dtype=DTYPE)
    shapes: list[LinkShape] = []
    for ln in chain_links:
        for c in links[ln].findall("collision"):
            shapes.extend(_collision_shapes(ln, c, path))
    off = [n for n in links if n not in chain_links and links[n].find("collision") is not None]
    if off:
        log.warning("%s: links off the chain to %s are not collision-checked: %s", path, tool_link,
                    ", ".join(off))
    return Robot(name, path, chain, names, lower, upper, tuple(shapes), tool_link, root.get("name", name))


def _collision_shapes(link: str, c, path: Path) -> list[LinkShape]:
    T = _origin(c.find("origin"))
    geom = c.find("geometry")
    if geom is None or len(geom) == 0:
        return []
    el = geom[0]
    tag = el.tag
    what = f"link {link!r}: <{tag}>"
    if tag == "cylinder" or tag == "capsule":
        r = _floats(el.get("radius"), 1, f"{what} radius")[0]
        length = _floats(el.get("length"), 1, f"{what} length")[0]
        return [LinkShape(link, tag, (r, length), T)]
    if tag == "box":
        return [LinkShape(link, "box", tuple(_floats(el.get("size"), 3, f"{what} size")), T)]
    if tag == "sphere":
        return [LinkShape(link, "sphere", (_floats(el.get("radius"), 1, f"{what} radius")[0],), T)]
    if tag == "mesh":
        # a mesh collision element: its axis-aligned box (in the mesh frame) stands in for it
        import trimesh
        fn = (el.get("filename") or "").replace("file://", "")
        mp = Path(fn) if Path(fn).is_absolute() else path.parent / fn
        try:
            mesh = trimesh.load(mp, force="mesh")
        except Exception as e:  # trimesh raises many kinds
            raise ValueError(f"link {link!r}: cannot read collision mesh {fn!r} ({e}); use primitives") from None
        scale = _floats(el.get("scale"), 3, "mesh scale", "1 1 1")
        lo, hi = mesh.bounds[0] * scale, mesh.bounds[1] * scale
        Tb = T @ translation(0.5 * (lo + hi))
        return [LinkShape(link, "box", tuple(float(x) for x in (hi - lo)), Tb)]
    raise ValueError(f"link {link!r}: collision geometry <{tag}> is not supported")


def translation(t) -> np.ndarray:
    """The ``(4, 4)`` transform that moves by ``t`` ``(3,)``."""
    T = np.eye(4)
    T[:3, 3] = t
    return T


def random_configurations(robot: Robot, count: int, seed: int, full: bool = False) -> np.ndarray:
    """``(count, n)`` joint values drawn uniformly within the limits (at most half a turn either
    way unless ``full``), from a seeded generator."""
    gen = torch.Generator().manual_seed(int(seed))
    lo = robot.lower if full else np.maximum(robot.lower, -math.pi)
    hi = robot.upper if full else np.minimum(robot.upper, math.pi)
    u = torch.rand(count, robot.n, generator=gen, dtype=DTYPE).numpy()
    return lo + u * (hi - lo)


# ============================================================================================ units


def model_to_m(T: np.ndarray, scale: float) -> np.ndarray:
    """A copy of the transforms ``T`` ``(..., 4, 4)`` with the translations in metres (``scale``:
    metres per model unit)."""
    T = np.array(T, dtype=np.float64)
    T[..., :3, 3] *= scale
    return T


def pose_matrices(poses: np.ndarray) -> np.ndarray:
    """Poses ``(k, 7)`` as transforms ``(k, 4, 4)``."""
    return np.array([g.pose_matrix(p) for p in np.asarray(poses).reshape(-1, 7)])
