"""Robot and tool reach: the seed's step 4, with batched inverse kinematics (pytorch-kinematics).

For every candidate extraction the search asks :meth:`ReachChecker.feasible`: can the robot, with a
suitable tool, hold the part and follow its removal path from the assembled pose to outside the
boundary, without the tool or the arm (the sections that enter the boundary: the seed's one more
"part" for interference) running into a present part? :meth:`ReachChecker.attach` then fills the
step's ``robot`` field (docs/plan-format.md) and :func:`check_step_robot` is what ``sp check`` runs
on it.

The robot (:class:`Robot`)
    A serial arm from a URDF (``scenes/robots/``): the chain from the root link (the base frame) to
    ``tool0`` (the flange), as a float64 :class:`pytorch_kinematics.SerialChain`. The URDF is parsed
    here with ``xml.etree`` (pytorch-kinematics' parser rounds joint origins to float32 and drops
    ``<collision>``): joint limits, and one collision shape per ``<collision>`` element of a link on
    the chain (cylinder, capsule, box, sphere; a mesh stands in as its box).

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

The base (:func:`base_pose`)
    In front of the approach face, as the seed has it (the assembly turned so that the approach
    direction faces the robot): the base's x axis points at the assembly (against the step's
    approach direction), its z axis is up (model +z, or +y when approaching along z), its origin
    0.8 of the robot's horizontal reach in front of the centre of the boundary's approach face, at
    the face centre's height (:class:`BasePlacement`). Or a fixed pose given by the user
    (``--robot-base x,y,z[,qw,qx,qy,qz]`` in model units) for every step: a cell where the assembly
    cannot be turned, and the robot reaches only some faces.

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

Choice and smoothing
    A grasp is usable when every pose converges within the joint limits, the tool and the arm hit
    no present part along the path, and the result passes the same check that ``sp check`` runs. Of
    the usable ones the most preferred tool wins (the part's ``tool(...)``, then the socket on a
    fastener, the gripper, the suction cup), then the deepest grip, then the largest joint-limit
    margin (the smallest distance of any joint to its limit along the path). The joint values are
    continuous by construction (one branch, warm-started along the path); joints with more than a
    turn of range are moved by whole turns, the same along the path, to the largest margin. For a
    six-axis arm the IK solutions are isolated, so nothing else is left to smooth. Joint values are
    stored for the plan's path poses only (plan-format.md: one per pose); between them the robot
    follows the path (a straight-line move), which the check re-traces.

Collision (:class:`ArmCollider`)
    The link shapes and the tool (its mesh, the fingers at the grasp's opening with 4 mm of
    clearance each side) as FCL objects in model units, collided with the world's eroded part
    meshes: the tool with the present parts but the moving ones (which it holds), the arm with all
    of them (the moving part at its path pose). Samples along the path at the world's resolution
    (at most 5 mm); shapes whose box misses the boundary are skipped.

The check (:func:`verify_robot_step`)
    From forward kinematics alone: joint values of the robot's shape, within the limits; the TCP
    within 1 mm and 0.5 degree of the grasp on the moving part at every path pose; no jumps
    (following each segment from its first pose's joints in 5 mm steps, as a controller's
    straight-line move does, arrives at the next pose's joints within 1e-3 rad); no overlap of the
    tool or the arm with the present parts along the path.

Units
    The robot, the tools and the IK work in metres and radians; the scene, the world and the plan's
    poses (``base``, ``grasp``: the TCP in the part's frame) in model units; ``Assembly.units``
    converts (``sp.model.UNIT_METRES``). A robot on a unitless scene is refused with a message that
    says how to give units.

torch and pytorch-kinematics are imported by this module only; ``import sp`` does not import it.
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import math
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from .. import geometry as g
from ..errors import RobotError
from ..model import UNIT_METRES, Assembly

try:
    import torch
    import pytorch_kinematics as pk
    from pytorch_kinematics.frame import Frame, Joint, Link
except ImportError as _e:  # pragma: no cover - the dependencies are in pyproject.toml
    raise RobotError(f"robot reach needs torch and pytorch-kinematics ({_e}); "
                     "install them: pip install torch pytorch-kinematics") from None

__all__ = [
    "Robot", "LinkShape", "Tool", "GripperSpec", "SocketSpec", "SuctionSpec", "Grasp", "default_tools",
    "PartGeometry", "part_geometry", "grasp_candidates", "BasePlacement", "base_pose", "parse_pose",
    "IKSettings", "IKResult", "PathIK", "solve_ik", "solve_path_ik", "flange_targets", "random_configurations",
    "ArmCollider", "ReachChecker", "ReachResult", "ReachOptions", "reach_checker", "check_step_robot",
    "verify_robot_step", "POS_TOL", "ROT_TOL", "ROBOT_DIRS", "TOOL_DIRS",
]

log = logging.getLogger("sp")

DTYPE = torch.float64

#: What a plan's joint values must meet: the tool frame is within this distance (metres) and angle
#: (radians) of the grasp on the moving part at every path pose.
POS_TOL = 1e-3
ROT_TOL = math.radians(0.5)

_REPO = Path(__file__).resolve().parents[1]
#: Where robot names (``ur5e``) and tool names (``parallel_gripper``) are looked up, in order.
ROBOT_DIRS = (Path("scenes") / "robots", _REPO / "scenes" / "robots")
TOOL_DIRS = (Path("scenes") / "tools", _REPO / "scenes" / "tools")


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

    _chain_frames = chain_frames  # the name sp.viz uses

    # ------------------------------------------------------------------ loading

    @staticmethod
    def load(name_or_path) -> "Robot":
        """A robot by name (``ur5e``: ``scenes/robots/ur5e.urdf``) or by URDF path (cached)."""
        return _load_robot(str(_find(name_or_path, ROBOT_DIRS, ".urdf", "robot")))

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

    def _limit(self, q: "torch.Tensor") -> "torch.Tensor":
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


def _find(name_or_path, dirs, suffix: str, what: str) -> Path:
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
        Tb = T @ _translation(0.5 * (lo + hi))
        return [LinkShape(link, "box", tuple(float(x) for x in (hi - lo)), Tb)]
    raise ValueError(f"link {link!r}: collision geometry <{tag}> is not supported")


def _translation(t) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = t
    return T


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
        return _load_tool(str(_find(name_or_path, TOOL_DIRS, ".json", "tool")))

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
            T = _translation([sign * (0.5 * opening + 0.5 * s.finger_thickness), 0.0, -0.5 * s.finger_length])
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
                                 f"{tool.name} across {_label(b)}, {c * scale * 1000:.3g} mm deep"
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


def _label(d) -> str:
    d = np.asarray(d, dtype=np.float64)
    for k, ax in enumerate("xyz"):
        if abs(abs(d[k]) - 1.0) < 1e-9:
            return ("+" if d[k] > 0 else "-") + ax
    return "(" + ", ".join(f"{x:.3g}" for x in d) + ")"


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
                                 f"{tool.name} on the {_label(a)} face{' (turned)' if k else ''}"))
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


# ===================================================================================== base placement


@dataclass(frozen=True)
class BasePlacement:
    """Where the robot stands for an approach direction: in front of the approach face (the seed's
    robot "fixed in front", the assembly turned to face it)."""

    distance: float | None = None
    """Metres from the boundary's approach face to the base origin, along the approach direction;
    None: 0.8 of the robot's horizontal reach (the removal moves the tool toward the robot, and the
    tool itself is 0.15-0.2 m long)."""
    height: float = 0.0
    """Metres from the base up to the centre of the approach face (0: the base stands on the
    assembly's table, the face centre level with its mounting face)."""
    up: tuple[float, float, float] | None = None
    """The model-frame direction that is up for the robot; None: +z, or +y when approaching along z,
    then +x."""


def _up_for(a, hint=None) -> np.ndarray:
    cands = [hint] if hint is not None else []
    cands += [(0, 0, 1.0), (0, 1.0, 0), (1.0, 0, 0)]
    for u in cands:
        u = np.asarray(u, dtype=np.float64)
        if np.linalg.norm(u) > 0 and abs(float(np.dot(g.unit(u), a))) < 0.9:
            u = g.unit(u)
            return g.unit(u - np.dot(u, a) * a)
    raise AssertionError("unreachable: one of three axes is never parallel")  # pragma: no cover


def base_pose(boundary: g.Box, approach, robot: Robot, placement: BasePlacement, scale: float) -> np.ndarray:
    """The base pose ``(7,)`` in model units for the approach direction ``approach`` (unit, pointing
    from the assembly to the robot): the base's x axis points at the assembly (``-approach``), its z
    axis is up, and the centre of the boundary's approach face is ``placement.distance`` in front
    of the base and ``placement.height`` above it (metres)."""
    a = g.unit(approach)
    up = _up_for(a, placement.up)
    c = boundary.center
    half = 0.5 * boundary.size
    face = c + a * float(np.dot(np.abs(a), half))
    dist = 0.8 * robot.horizontal_reach if placement.distance is None else placement.distance
    origin = face + a * (dist / scale) - up * (placement.height / scale)
    R = np.eye(3)
    R[:, 0] = -a
    R[:, 2] = up
    R[:, 1] = np.cross(up, -a)
    return g.pose(origin, g.matrix_quat(R))


def parse_pose(text: str, what: str = "--robot-base") -> np.ndarray:
    """``'x,y,z'`` or ``'x,y,z,qw,qx,qy,qz'`` to a pose ``(7,)``."""
    try:
        vals = [float(x) for x in str(text).replace(" ", "").split(",")]
    except ValueError:
        vals = []
    if len(vals) not in (3, 7) or not all(math.isfinite(v) for v in vals):
        raise RobotError(f"{what} must be 'x,y,z' or 'x,y,z,qw,qx,qy,qz' (model units), not {text!r}")
    if len(vals) == 3:
        vals += [1.0, 0.0, 0.0, 0.0]
    try:
        return g.pose(vals[:3], vals[3:])
    except ValueError:
        raise RobotError(f"{what}: the quaternion is zero") from None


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
    q = robot._limit(q)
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
            q[act] = robot._limit(qa + dq)
            n_it[act] += 1
    return IKResult(q.numpy().copy(), done.numpy().copy(), pos_err.numpy().copy(), rot_err.numpy().copy(),
                    n_it.numpy().copy())


def random_configurations(robot: Robot, count: int, seed: int, full: bool = False) -> np.ndarray:
    """``(count, n)`` joint values drawn uniformly within the limits (at most half a turn either
    way unless ``full``), from a seeded generator."""
    gen = torch.Generator().manual_seed(int(seed))
    lo = robot.lower if full else np.maximum(robot.lower, -math.pi)
    hi = robot.upper if full else np.minimum(robot.upper, math.pi)
    u = torch.rand(count, robot.n, generator=gen, dtype=DTYPE).numpy()
    return lo + u * (hi - lo)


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


# ========================================================================================= collision


class ArmCollider:
    """The robot's link shapes and the tools as FCL objects in model units, collided with the present
    parts of a :class:`sp.world.World` (the tool and the arm inside the boundary: the seed's one more
    "part" for interference)."""

    def __init__(self, robot: Robot, scale: float):
        import fcl
        self._fcl = fcl
        self.robot = robot
        self.scale = scale
        self.link_objs = []
        self.link_half = np.zeros((len(robot.shapes), 3))
        self.T_link_shape = np.zeros((len(robot.shapes), 4, 4))
        for k, s in enumerate(robot.shapes):
            self.link_objs.append(fcl.CollisionObject(self._primitive(s.kind, s.size), fcl.Transform()))
            self.link_half[k] = s.half_extents / scale
            T = s.T_link_shape.copy()
            T[:3, 3] /= scale
            self.T_link_shape[k] = T
        self._tools: dict[tuple, list] = {}
        self._req = fcl.CollisionRequest()

    def _primitive(self, kind: str, size):
        fcl = self._fcl
        sz = [float(x) / self.scale for x in size]
        if kind == "cylinder":
            return fcl.Cylinder(sz[0], sz[1])
        if kind == "capsule":
            return fcl.Capsule(sz[0], sz[1])
        if kind == "box":
            return fcl.Box(*sz)
        return fcl.Sphere(sz[0])

    def tool_parts(self, tool: Tool, opening: float = 0.0) -> list["_Piece"]:
        """The tool's FCL objects, placed relative to the TCP frame (model units): its mesh and, for a
        gripper, the two fingers open to ``opening`` metres."""
        key = (id(tool), round(opening, 9))
        hit = self._tools.get(key)
        if hit is not None:
            return hit
        fcl = self._fcl
        s = self.scale
        T_tcp_flange = np.linalg.inv(tool.T_flange_tcp)
        v = (tool.vertices @ T_tcp_flange[:3, :3].T + T_tcp_flange[:3, 3]) / s
        geom = fcl.BVHModel()
        geom.beginModel(len(v), len(tool.faces))
        geom.addSubModel(v, tool.faces)
        geom.endModel()
        lo, hi = v.min(axis=0), v.max(axis=0)
        out = [_Piece(fcl.CollisionObject(geom, fcl.Transform()), np.eye(4), _translation(0.5 * (lo + hi)),
                      0.5 * (hi - lo))]
        for size, T in tool.finger_boxes(opening):
            Tm = T.copy()
            Tm[:3, 3] /= s
            out.append(_Piece(fcl.CollisionObject(fcl.Box(*(size / s)), fcl.Transform()), Tm, Tm, 0.5 * size / s))
        self._tools[key] = out
        return out

    @staticmethod
    def _box(T: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ext = np.abs(T[:3, :3]) @ half
        return T[:3, 3] - ext, T[:3, 3] + ext

    def _collide(self, obj, T: np.ndarray, lo, hi, world, candidates) -> list[int]:
        fcl = self._fcl
        obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        return world.object_hits(obj, lo, hi, candidates)

    def hits(self, world, T_model_frames: np.ndarray, T_model_tcp: np.ndarray, tool: Tool, opening: float,
             moving: tuple[int, ...], moving_pose) -> tuple[set[int], set[int]]:
        """The parts that the arm and the tool overlap, as ``(arm, tool)`` sets of part indices.

        ``T_model_frames`` ``(F, 4, 4)``: every chain frame in the model frame (model units);
        ``T_model_tcp`` ``(4, 4)``: the TCP. The tool is collided with the present parts except the
        ``moving`` ones (which it holds); the arm also with the moving parts, at ``moving_pose``.
        Only shapes whose box meets the boundary are tested (nothing else is there)."""
        fcl = self._fcl
        mask = world.present_mask.copy()
        for i in moving:
            mask[i] = False
        cand = np.nonzero(mask)[0]
        bl, bh = world.boundary.lo - world.tolerance, world.boundary.hi + world.tolerance
        arm: set[int] = set()
        tl: set[int] = set()
        for pc in self.tool_parts(tool, opening):
            lo, hi = self._box(T_model_tcp @ pc.T_box, pc.half)
            if np.any(hi < bl) or np.any(lo > bh):
                continue
            tl.update(self._collide(pc.obj, T_model_tcp @ pc.T_local, lo, hi, world, cand))
        mv = []
        if moving:
            mp = np.asarray(moving_pose, dtype=np.float64)
            tf = fcl.Transform(g.unit(mp[3:7]), mp[:3])
            for i in moving:
                mlo, mhi = world.moving_box(world.names[i], mp)
                mv.append((i, mlo, mhi, tf))
        T_all = T_model_frames[self.robot.shape_frames] @ self.T_link_shape           # (S, 4, 4)
        ext = np.einsum("sij,sj->si", np.abs(T_all[:, :3, :3]), self.link_half)
        los, his = T_all[:, :3, 3] - ext, T_all[:, :3, 3] + ext
        inside = np.all(his >= bl, axis=1) & np.all(los <= bh, axis=1)
        for k in np.nonzero(inside)[0]:
            obj, T, lo, hi = self.link_objs[k], T_all[k], los[k], his[k]
            arm.update(self._collide(obj, T, lo, hi, world, cand))
            for i, mlo, mhi, tf in mv:
                if np.any(hi < mlo) or np.any(lo > mhi):
                    continue
                obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
                if world.object_hits_part(obj, world.names[i], mp):
                    arm.add(int(i))
        return arm, tl


@dataclass(frozen=True, eq=False)
class _Piece:
    obj: object
    T_local: np.ndarray
    """Where the FCL object sits in the TCP frame."""
    T_box: np.ndarray
    """The centre of its box in the TCP frame (for the prefilter), with ``half`` extents."""
    half: np.ndarray


# ====================================================================================== path sampling


def _segment_counts(path: np.ndarray, radius: float, step: float, turn: float | None) -> list[int]:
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


def _densify(path: np.ndarray, counts: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def _model_to_m(T: np.ndarray, scale: float) -> np.ndarray:
    T = np.array(T, dtype=np.float64)
    T[..., :3, 3] *= scale
    return T


def _pose_matrices(poses: np.ndarray) -> np.ndarray:
    return np.array([g.pose_matrix(p) for p in np.asarray(poses).reshape(-1, 7)])


def _tcp_errors(T_actual: np.ndarray, T_expected: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (metres) and angle (radians) differences of two stacks of poses ``(B, 4, 4)``."""
    dp = np.linalg.norm(T_actual[:, :3, 3] - T_expected[:, :3, 3], axis=1)
    Rr = np.einsum("bji,bjk->bik", T_expected[:, :3, :3], T_actual[:, :3, :3])
    c = np.clip((np.trace(Rr, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    return dp, np.arccos(c)


# ====================================================================================== the checker


@dataclass(frozen=True, eq=False)
class ReachResult:
    """The answer of :meth:`ReachChecker.reach` for one extraction."""

    ok: bool
    reason: str
    """Why not (empty when ``ok``)."""
    base: np.ndarray
    """``(7,)`` the robot base pose, model frame and units."""
    grasp: Grasp | None = None
    joints: np.ndarray | None = None
    """``(k, n)`` joint values at the plan's path poses."""
    margin: float = -math.inf
    """Smallest distance of a joint to its limit along the path (radians)."""
    blockers: frozenset[str] = frozenset()
    """Parts that the tool or the arm hit in the grasps that the IK could do."""
    candidates: int = 0
    ik_targets: int = 0
    seconds: float = 0.0


class ReachChecker:
    """Robot reach for every candidate extraction (the ``robot`` of :func:`sp.search.plan`).

    Parameters
    ----------
    assembly:
        the scene (it must have units: the robot works in metres).
    robot:
        a :class:`Robot` (``Robot.load("ur5e")``).
    tools:
        the tools the cell has (default: every tool of ``scenes/tools``); ``tool``: use only this one.
    base:
        a fixed base pose ``(7,)`` in model frame and units for every step; None: the base stands in
        front of each step's approach face (``placement``).
    ik:
        IK settings (``seed`` makes the restarts reproducible).
    ik_step, ik_turn:
        the removal path is cut into IK poses at most ``ik_step`` metres (for any point of the
        boundary) and ``ik_turn`` radians apart: a straight removal has two plan poses, but the
        arm must follow the whole line. Joint values are stored for the plan's poses only.
    """

    def __init__(self, assembly: Assembly, robot: Robot, *, tools=None, tool: Tool | None = None,
                 base=None, placement: BasePlacement = BasePlacement(), ik: IKSettings = IKSettings(),
                 ik_step: float = 0.02, ik_turn: float = math.radians(10.0)):
        self.scale = _require_units(assembly)
        self.assembly = assembly
        self.robot = robot
        self.tools = tuple(tools) if tools is not None else (default_tools() if tool is None else (tool,))
        self.forced = tool
        self.base = None if base is None else np.asarray(base, dtype=np.float64)
        self.placement = placement
        self.ik = ik
        self.ik_step = ik_step
        self.ik_turn = ik_turn
        self.seeds = random_configurations(robot, ik.restarts, ik.seed)
        self.collider = ArmCollider(robot, self.scale)
        self._geoms: dict[tuple[str, ...], PartGeometry] = {}
        self._cache: dict[tuple, ReachResult] = {}
        self.stats = {"calls": 0, "cached": 0, "unreachable": 0, "grasps": 0, "ik_targets": 0,
                      "seconds": 0.0}

    @property
    def name(self) -> str:
        return self.robot.name

    # ------------------------------------------------------------------ the hooks of sp.search

    def feasible(self, part, path, direction, world) -> tuple[bool, str]:
        """Whether the robot can do this extraction; the reason when not."""
        r = self.reach(part, path, direction, world)
        return r.ok, r.reason

    def attach(self, step, world):
        """``step`` with its ``robot`` field filled (plan-format.md): joint values for every path pose."""
        r = self.reach(step.part, step.path, step.approach, world)
        return replace(step, robot=self.robot_json(r))

    # ------------------------------------------------------------------ the work

    def base_for(self, world, direction) -> np.ndarray:
        if self.base is not None:
            return self.base
        return base_pose(world.boundary, direction, self.robot, self.placement, self.scale)

    def reach(self, part, path, direction, world) -> ReachResult:
        """Grasp candidates, batched IK along the path, tool and arm collision; the usable grasp of the
        most preferred tool with the largest joint-limit margin (see the module docstring)."""
        names = (part,) if isinstance(part, str) else tuple(part)
        path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
        d = self._direction(path, direction)
        key = (names, path.tobytes(), tuple(np.round(d, 9)), world.present_mask.tobytes())
        self.stats["calls"] += 1
        hit = self._cache.get(key)
        if hit is not None:
            self.stats["cached"] += 1
            return hit
        t0 = time.perf_counter()
        r = self._reach(names, path, d, world)
        r = replace(r, seconds=time.perf_counter() - t0)
        self.stats["seconds"] = round(self.stats["seconds"] + r.seconds, 6)
        self.stats["grasps"] += r.candidates
        self.stats["ik_targets"] += r.ik_targets
        if not r.ok:
            self.stats["unreachable"] += 1
            log.info("reach: %s along %s: %s", "+".join(names), _label(d), r.reason)
        self._cache[key] = r
        return r

    @staticmethod
    def _direction(path: np.ndarray, direction) -> np.ndarray:
        if direction is not None and np.linalg.norm(direction) > 0:
            return g.unit(direction)
        for a, b in zip(path[:-1], path[1:]):
            v = b[:3] - a[:3]
            if np.linalg.norm(v) > 0:
                return g.unit(v)
        return np.array([0.0, 0.0, 1.0])

    def geometry(self, names: tuple[str, ...]) -> PartGeometry:
        """The (cached) :func:`part_geometry` of the parts ``names``."""
        gm = self._geoms.get(names)
        if gm is None:
            gm = self._geoms[names] = part_geometry(self.assembly, names)
        return gm

    def _reach(self, names, path, d, world) -> ReachResult:
        robot, s = self.robot, self.scale
        base = self.base_for(world, d)
        where = "+".join(names)
        grasps, notes = grasp_candidates(self.geometry(names), d, self.tools, s, forced=self.forced)
        if not grasps:
            return ReachResult(False, f"no grasp for {where}: " + "; ".join(notes), base)
        moving = tuple(world.index[n] for n in names)
        # the IK poses: the plan's path cut into pieces of at most ik_step (metres)
        counts = _segment_counts(path, _radius(world), self.ik_step / s, self.ik_turn)
        dense, plan_idx, _ = _densify(path, counts)
        targets = flange_targets(base, grasps, dense, s)
        # out of reach of any configuration: no IK needed
        far = np.linalg.norm(targets[:, :, :3, 3], axis=2).max(axis=1) > 1.02 * robot.max_reach
        near = [gi for gi in range(len(grasps)) if not far[gi]]
        tools = ", ".join(sorted({gr.tool.name for gr in grasps}))
        if not near:
            return ReachResult(False, f"{where} is out of reach: every grasp ({len(grasps)}, {tools}) needs "
                               f"the flange farther than {robot.max_reach:.3g} m from the base", base,
                               candidates=len(grasps))
        pik = solve_path_ik(robot, targets[near], self.seeds, self.ik)
        rows = [int(i) for i in np.nonzero(pik.ok)[0]]
        rows.sort(key=lambda i: (grasps[near[pik.grasp[i]]].tier, grasps[near[pik.grasp[i]]].rank,
                                 -pik.margin[i], i))
        tool_hits: dict[int, frozenset[str]] = {}
        arm_blockers: set[str] = set()
        problems: list[str] = []
        for i in rows:
            gi = near[pik.grasp[i]]
            gr = grasps[gi]
            # the tool first: it is fixed by the grasp, whatever the arm does
            if gi not in tool_hits:
                tool_hits[gi] = self._sweep(world, base, gr, path, None, moving)[1]
            if tool_hits[gi]:
                continue
            q_dense = pik.joints[i]
            arm, _ = self._sweep(world, base, gr, dense, q_dense, moving)
            if arm:
                arm_blockers |= arm
                continue
            joints = q_dense[plan_idx]
            rec = self._record(base, gr, joints, float(pik.margin[i]))
            problems = verify_robot_step(robot, gr.tool, s, path, rec, world, moving)
            if problems:
                log.debug("reach: %s: a path failed its own check: %s", where, problems[0])
                continue
            return ReachResult(True, "", base, gr, joints, float(pik.margin[i]), frozenset(),
                               len(grasps), pik.targets)
        hit_tool = set().union(*tool_hits.values()) if tool_hits else set()
        blockers = hit_tool | arm_blockers
        n_path = len({int(pik.grasp[i]) for i in rows})
        parts = [f"{len(grasps)} grasps of {where} ({tools})"]
        if len(near) < len(grasps):
            parts.append(f"{len(grasps) - len(near)} out of reach")
        parts.append(f"IK reaches the first pose at {int(pik.first_ok.sum())} of {len(near)} and the "
                     f"whole path at {n_path}")
        if hit_tool:
            parts.append(f"the tool hits {', '.join(sorted(hit_tool))} at "
                         f"{sum(1 for h in tool_hits.values() if h)} of them")
        if arm_blockers:
            parts.append(f"the arm hits {', '.join(sorted(arm_blockers))}")
        if problems:
            parts.append(problems[0])
        return ReachResult(False, "unreachable: " + "; ".join(parts), base, blockers=frozenset(blockers),
                           candidates=len(grasps), ik_targets=pik.targets)

    def ik_problem(self, part, path, direction, world) -> tuple[np.ndarray, list[Grasp], np.ndarray]:
        """The IK targets of an extraction, before any collision check: the base pose, the grasp
        candidates and their flange targets ``(G, K, 4, 4)`` (base frame, metres) at the IK poses of
        the path."""
        names = (part,) if isinstance(part, str) else tuple(part)
        path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
        d = self._direction(path, direction)
        base = self.base_for(world, d)
        grasps, _ = grasp_candidates(self.geometry(names), d, self.tools, self.scale, forced=self.forced)
        dense, _, _ = _densify(path, _segment_counts(path, _radius(world), self.ik_step / self.scale,
                                                      self.ik_turn))
        return base, grasps, flange_targets(base, grasps, dense, self.scale)

    def _sweep(self, world, base, grasp: Grasp, poses, q, moving):
        """Collide the tool (and the arm, at the joint values ``q`` ``(K, n)`` of ``poses`` ``(K, 7)``,
        interpolated linearly) along ``poses``, sampled at the world's resolution."""
        samples, where = _samples(poses, world, self.scale)
        qs = None if q is None else _lerp_joints(np.asarray(q, dtype=np.float64), where)
        return _sweep_hits(self.collider, world, base, self.scale, grasp.tool, grasp.opening,
                           grasp.T_part_tcp, samples, qs, moving)

    def _record(self, base, grasp: Grasp, joints: np.ndarray, margin: float) -> dict:
        rec = {
            "name": self.robot.name,
            "base": [_num(x) for x in base],
            "tool": grasp.tool.name,
            "grasp": [_num(x) for x in g.matrix_pose(grasp.T_part_tcp)],
            "joints": [[_num(round(float(x), 12)) for x in q] for q in joints],
            "reachable": True,
            "joint_names": list(self.robot.joint_names),
            "margin": _num(round(margin, 6)),
            "grasp_label": grasp.label,
        }
        if grasp.opening:
            rec["opening"] = _num(round(grasp.opening, 9))
        if not any(Path(d).resolve() == self.robot.path.parent for d in ROBOT_DIRS if Path(d).is_dir()):
            rec["urdf"] = str(self.robot.path)
        if not any(Path(d).resolve() == grasp.tool.path.parent for d in TOOL_DIRS if Path(d).is_dir()):
            rec["tool_file"] = str(grasp.tool.path)
        return rec

    def robot_json(self, r: ReachResult) -> dict:
        """The plan's ``robot`` field for a result."""
        if r.ok:
            return self._record(r.base, r.grasp, r.joints, r.margin)
        return {"name": self.robot.name, "base": [_num(x) for x in r.base], "tool": None, "grasp": None,
                "joints": None, "reachable": False, "reason": r.reason}


def flange_targets(base, grasps, poses, scale: float) -> np.ndarray:
    """Flange poses ``(G, K, 4, 4)`` in the base frame (metres) that put each grasp's TCP on the part
    at each of ``poses`` ``(K, 7)`` (model units); ``base`` ``(7,)`` model units."""
    T_bm = np.linalg.inv(_model_to_m(g.pose_matrix(base), scale))
    P = _model_to_m(_pose_matrices(poses), scale)
    out = np.zeros((len(grasps), len(P), 4, 4))
    for i, gr in enumerate(grasps):
        out[i] = T_bm @ P @ _model_to_m(gr.T_part_tcp, scale) @ np.linalg.inv(gr.tool.T_flange_tcp)
    return out


def _num(x) -> float:
    return float(x) + 0.0


def _samples(poses: np.ndarray, world, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """``poses`` ``(K, 7)`` cut at the collision resolution (the world's, at most 5 mm): the samples
    ``(S, 7)`` and each one's segment and fraction ``(S, 2)``."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
    res = min(world.resolution, 0.005 / scale)
    radius = _radius(world)
    counts = _segment_counts(poses, radius, res, math.radians(2.0)) if len(poses) > 1 else []
    samples, _, where = _densify(poses, counts)
    return samples, where


def _radius(world) -> float:
    """The farthest a point of the boundary is from the model origin (rotations turn about it)."""
    return float(np.max(np.linalg.norm(np.stack([world.boundary.lo, world.boundary.hi]), axis=1)))


def _lerp_joints(q: np.ndarray, where: np.ndarray) -> np.ndarray:
    """Joint values at samples ``where`` ``(S, 2)`` (segment, fraction), linear between ``q`` ``(K, n)``."""
    seg = where[:, 0].astype(int)
    frac = where[:, 1:2]
    nxt = np.minimum(seg + 1, len(q) - 1)
    return (1 - frac) * q[seg] + frac * q[nxt]


def _sweep_hits(collider: ArmCollider, world, base, scale: float, tool: Tool, opening: float,
                T_part_tcp: np.ndarray, samples: np.ndarray, q, moving) -> tuple[frozenset[str], frozenset[str]]:
    """The parts that the arm and the tool hit with the moving part at ``samples`` ``(S, 7)`` (model
    units): the tool at the grasp, the arm (when ``q`` ``(S, n)`` is given) at those joint values."""
    Tp = _pose_matrices(samples)
    T_tcp = Tp @ T_part_tcp
    frames = None
    if q is not None:
        A = collider.robot.fk(q)                                         # (F, S, 4, 4) base, m
        T_mb = _model_to_m(g.pose_matrix(base), scale)
        frames = np.einsum("ij,fsjk->sfik", T_mb, A)
        frames[..., :3, 3] /= scale
    arm: set[int] = set()
    tl: set[int] = set()
    for k in range(len(samples)):
        if frames is None:
            tl |= _tool_only(collider, world, T_tcp[k], tool, opening, moving)
        else:
            a, t = collider.hits(world, frames[k], T_tcp[k], tool, opening, moving, samples[k])
            arm |= a
            tl |= t
    names = world.names
    return frozenset(names[i] for i in arm), frozenset(names[i] for i in tl)


def _tool_only(collider: ArmCollider, world, T_tcp, tool, opening, moving) -> set[int]:
    mask = world.present_mask.copy()
    for i in moving:
        mask[i] = False
    cand = np.nonzero(mask)[0]
    bl, bh = world.boundary.lo - world.tolerance, world.boundary.hi + world.tolerance
    out: set[int] = set()
    for pc in collider.tool_parts(tool, opening):
        lo, hi = collider._box(T_tcp @ pc.T_box, pc.half)
        if np.any(hi < bl) or np.any(lo > bh):
            continue
        out.update(collider._collide(pc.obj, T_tcp @ pc.T_local, lo, hi, world, cand))
    return out


#: Following the path from one pose's joint values, the joints of the next pose must be reached
#: within this (radians); each 5 mm step of the tool may move a joint at most ``TRACK_STEP``.
TRACK_END = 1e-3
TRACK_STEP = 0.2


def _track(robot: Robot, q0: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, int]:
    """Follow the flange poses ``targets`` ``(m, 4, 4)`` (base frame, metres) from the joint values
    ``q0``, each step warm-started from the last (what a controller's straight-line move does): the
    joint values ``(m, n)`` and the first step that failed (``m`` when none)."""
    st = IKSettings(iterations=30, pos_tol=1e-7, rot_tol=1e-7)
    out = np.zeros((len(targets), robot.n))
    q = np.asarray(q0, dtype=np.float64)
    for k in range(len(targets)):
        r = solve_ik(robot, targets[k:k + 1], q[None], st)
        if not r.converged[0] or np.max(np.abs(r.q[0] - q)) > TRACK_STEP:
            out[k:] = r.q[0]
            return out, k
        q = r.q[0]
        out[k] = q
    return out, len(targets)


def verify_robot_step(robot: Robot, tool: Tool, scale: float, path, rec: dict, world, moving) -> list[str]:
    """Problems of a step's ``robot`` record (plan-format.md), from the robot's forward kinematics:

    - the joint values have the robot's shape and stay within its limits;
    - at every path pose the TCP is within ``POS_TOL`` and ``ROT_TOL`` of the grasp on the moving
      part;
    - no jumps: following each path segment from its first pose's joint values (small steps along
      the path, as a controller's straight-line move does) arrives at the next pose's joint values;
    - the tool (at the grasp) and the arm (at the followed joint values) overlap no present part
      anywhere along the path (``world``: the parts present during the move; ``moving``: the moving
      parts' indices, which the tool holds).
    """
    out: list[str] = []
    path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
    try:
        base = np.asarray(rec["base"], dtype=np.float64).reshape(7)
        grasp = np.asarray(rec["grasp"], dtype=np.float64).reshape(7)
        q = np.asarray(rec["joints"], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        return ["robot: 'base' and 'grasp' must be poses of 7 numbers and 'joints' a list of joint lists"]
    if q.ndim != 2 or q.shape[1] != robot.n:
        return [f"robot: {robot.name} has {robot.n} joints; 'joints' must be one list of {robot.n} per pose"]
    if len(q) != len(path):
        return [f"robot: {len(q)} joint lists for {len(path)} path poses"]
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(base)) and np.all(np.isfinite(grasp))):
        return ["robot: joint values and poses must be finite numbers"]
    if not (abs(np.linalg.norm(base[3:]) - 1) < 1e-6 and abs(np.linalg.norm(grasp[3:]) - 1) < 1e-6):
        return ["robot: a quaternion of 'base' or 'grasp' is not of unit length"]
    bad = np.nonzero(~robot.within_limits(q))[0]
    for k in bad[:3]:
        j = int(np.argmax(np.maximum(robot.lower - q[k], q[k] - robot.upper)))
        out.append(f"robot: pose {k + 1}: joint {robot.joint_names[j]} = {q[k, j]:.6g} is outside "
                   f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]")
    T_mb = _model_to_m(g.pose_matrix(base), scale)
    T_bm = np.linalg.inv(T_mb)
    T_pt = g.pose_matrix(grasp)
    T_ft = tool.T_flange_tcp
    expected = _model_to_m(_pose_matrices(path) @ T_pt, scale)
    actual = T_mb @ robot.flange(q) @ T_ft
    dp, da = _tcp_errors(actual, expected)
    for k in np.nonzero((dp > POS_TOL) | (da > ROT_TOL))[0][:3]:
        out.append(f"robot: pose {k + 1}: the tool is {dp[k] * 1000:.3g} mm and {math.degrees(da[k]):.3g} deg "
                   f"from the grasp (at most {POS_TOL * 1000:g} mm, {math.degrees(ROT_TOL):g} deg)")
    if out:
        return out
    # between poses: follow the path from each pose's joints; it must arrive at the next pose's
    samples, where = _samples(path, world, scale)
    flange_targets = T_bm @ _model_to_m(_pose_matrices(samples) @ T_pt, scale) @ np.linalg.inv(T_ft)
    q_s = np.zeros((len(samples), robot.n))
    q_s[0] = q[0]
    seg = where[:, 0].astype(int)
    for k in range(len(path) - 1):
        idx = np.nonzero((seg == k) & (where[:, 1] > 0))[0]
        got, failed = _track(robot, q[k], flange_targets[idx])
        q_s[idx] = got
        if failed < len(idx):
            out.append(f"robot: between poses {k + 1} and {k + 2} the arm cannot follow the path from the "
                       f"joints of pose {k + 1} (a singularity or a jump, {100 * failed / len(idx):.0f}% of "
                       "the way)")
        elif np.max(np.abs(got[-1] - q[k + 1])) > TRACK_END:
            j = int(np.argmax(np.abs(got[-1] - q[k + 1])))
            out.append(f"robot: the joints jump between poses {k + 1} and {k + 2}: following the path "
                       f"leads to {robot.joint_names[j]} = {got[-1][j]:.6g}, the plan has {q[k + 1][j]:.6g}")
    if out:
        return out
    opening = float(rec.get("opening") or 0.0)
    collider = _collider(robot, scale)
    arm, tl = _sweep_hits(collider, world, base, scale, tool, opening, T_pt, samples, q_s, tuple(moving))
    if tl:
        out.append(f"robot: the tool {tool.name} overlaps {', '.join(sorted(tl))}")
    if arm:
        out.append(f"robot: the arm of {robot.name} overlaps {', '.join(sorted(arm))}")
    return out


@functools.lru_cache(maxsize=8)
def _collider(robot: Robot, scale: float) -> ArmCollider:
    return ArmCollider(robot, scale)


def _require_units(assembly: Assembly) -> float:
    if assembly.units is None:
        where = f"{assembly.source}: " if assembly.source else ""
        raise RobotError(f"{where}the scene has no units, and the robot works in metres: add a fact such "
                         "as `units(mm).` to the scene (or cm, m, inch), or give --units mm")
    return UNIT_METRES[assembly.units]


@dataclass(frozen=True)
class ReachOptions:
    """How to build the robot check of a plan (``sp plan --robot NAME_OR_URDF [--robot-base POSE]
    [--tool NAME]``); the CLI builds one from its arguments, the API takes it as it is."""

    robot: str
    """A built-in robot's name (``ur5e``) or a URDF file."""
    base: str | None = None
    """The robot's base pose in the model frame, ``'x,y,z'`` or ``'x,y,z,qw,qx,qy,qz'`` (model
    units); None: placed beside the assembly."""
    tool: str | None = None
    """A built-in tool's name or a tool file; None: the default gripper."""
    seed: int = 0
    """Seeds the IK restarts."""


def reach_checker(assembly: Assembly, options: ReachOptions) -> ReachChecker:
    """The :class:`ReachChecker` that ``options`` describe, for ``assembly`` (which needs units)."""
    _require_units(assembly)
    robot = Robot.load(options.robot)
    base = parse_pose(options.base) if options.base else None
    tool = Tool.load(options.tool) if options.tool else None
    return ReachChecker(assembly, robot, tool=tool, base=base, ik=IKSettings(seed=int(options.seed or 0)))


def check_step_robot(assembly: Assembly, plan, step, world) -> list[str]:
    """What ``sp check`` verifies for a step whose ``robot`` has joint values (see
    :func:`verify_robot_step`); ``world`` is the checker's world with the step's present parts."""
    rec = step.robot
    units = assembly.units or getattr(plan, "units", None)
    if units is None:
        return ["robot: joint values need the scene's units: add `units(mm).` (or cm, m, inch) to the "
                "scene, or give --units"]
    if assembly.units and getattr(plan, "units", None) and plan.units != assembly.units:
        return [f"robot: the plan was made in {plan.units} but the scene is in {assembly.units}"]
    try:
        robot = Robot.load(rec.get("urdf") or rec.get("name"))
        tool = Tool.load(rec.get("tool_file") or rec.get("tool"))
    except RobotError as e:
        return [f"robot: {e}"]
    moving = tuple(world.index[p] for p in step.parts)
    return verify_robot_step(robot, tool, UNIT_METRES[units], step.path, rec, world, moving)
