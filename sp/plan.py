"""Plans: :class:`Plan` and :class:`Step`, reversal, the ``sp-plan`` JSON (``plan-format.md``), the
seed's Appendix C text, and :func:`check`, which re-validates a plan from the scene's geometry alone.

This module is also callable: ``sp.plan(assembly, ...)`` runs the planner (:func:`sp.search.plan`).
"""

from __future__ import annotations

import json
import math
import sys
import types
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import geometry as g
from .errors import PlanError

__all__ = ["Plan", "Step", "Unresolved", "CheckReport", "check", "FORMAT", "VERSION"]

_NUM_LIST = __import__("re").compile(r"\[\s+((?:-?[0-9][0-9eE.+-]*,\s+)*-?[0-9][0-9eE.+-]*)\s+\]")

FORMAT = "sp-plan"
VERSION = 1
OPERATIONS = ("disassembly", "assembly", "repair")
REASONS = ("not-found", "inseparable", "blocked", "unreachable", "timeout")
"""Why a part is unresolved (plan-format.md): ``"not-found"``: no removal was found within the budget
by the planners tried (nothing is proven); ``"inseparable"``: proven: every small motion of every
part of the group collides; ``"blocked"``: a fastening constraint and the geometry deadlock (the
``cycle`` says how); ``"unreachable"``: free to leave, but the robot cannot do it; ``"timeout"``: the
plan's budget ran out (or it was interrupted) before the part's tries were done."""


@dataclass(frozen=True)
class Step:
    """One move: a part (or a group moving as one) removed or inserted along a path."""

    part: str | tuple[str, ...]
    action: str
    """``"remove"`` or ``"insert"``."""
    path: np.ndarray
    """``(k, 7)`` poses ``[tx, ty, tz, qw, qx, qy, qz]`` applied to the assembled geometry."""
    planner: str
    approach: np.ndarray | None = None
    robot: dict | None = None
    alternatives: tuple[tuple[str, np.ndarray], ...] = ()
    """Other removal paths of the same step, ``(planner, path)``, shortest first (``sp plan
    --paths K``): distinct exits, each valid with the same parts present, for a robot that cannot
    reach the first. The robot (when one is asked for) is checked on ``path`` only."""

    @property
    def parts(self) -> tuple[str, ...]:
        return (self.part,) if isinstance(self.part, str) else tuple(self.part)

    def reversed(self) -> "Step":
        """The same move the other way: remove <-> insert, the path reversed."""
        action = "insert" if self.action == "remove" else "remove"
        robot = None
        if self.robot is not None:
            robot = dict(self.robot)
            if robot.get("joints") is not None:
                robot["joints"] = list(reversed(robot["joints"]))
        alternatives = tuple((name, path[::-1].copy()) for name, path in self.alternatives)
        return replace(self, action=action, path=self.path[::-1].copy(), robot=robot,
                       alternatives=alternatives)

    def to_json(self) -> dict:
        d = {
            "part": self.part if isinstance(self.part, str) else list(self.part),
            "action": self.action,
            "planner": self.planner,
            "approach": None if self.approach is None else [_f(x) for x in self.approach],
            "path": [[_f(x) for x in p] for p in self.path],
            "robot": self.robot,
        }
        if self.alternatives:
            d["alternatives"] = [{"planner": name, "path": [[_f(x) for x in p] for p in path]}
                                 for name, path in self.alternatives]
        return d


@dataclass(frozen=True)
class Unresolved:
    """A part (or group) the plan could not handle, and why."""

    parts: tuple[str, ...]
    reason: str
    blocked_by: tuple[str, ...] = ()
    tried: tuple[str, ...] = ()
    planners: tuple[str, ...] = ()
    """The planners that ran on the part (each once, in the order they first ran)."""
    seconds: float | None = None
    """The planners' seconds on the part, in all."""
    checks: int | None = None
    """The collision checks those planners made on the part."""
    cycle: tuple[str, ...] = ()
    """For ``"blocked"``: the deadlock between a fastening and the geometry, one link a string
    (``"lid held by box_c_bolt1"``, ``"box_c_bolt1 blocked by lid"``)."""

    def to_json(self) -> dict:
        d: dict = {}
        if len(self.parts) == 1 and self.reason != "inseparable":
            d["part"] = self.parts[0]
        else:
            d["parts"] = list(self.parts)
        d["reason"] = self.reason
        d["blocked_by"] = list(self.blocked_by)
        d["tried"] = list(self.tried)
        if self.planners:
            d["planners"] = list(self.planners)
        if self.seconds is not None:
            d["seconds"] = round(float(self.seconds), 6)
        if self.checks is not None:
            d["checks"] = int(self.checks)
        if self.cycle:
            d["cycle"] = list(self.cycle)
        return d


def _f(x) -> float:
    """A float for JSON: -0.0 becomes 0.0; tiny round-off stays as it is."""
    return float(x) + 0.0


@dataclass(frozen=True)
class Plan:
    """A disassembly, assembly or repair plan (see ``plan-format.md``)."""

    operation: str
    steps: tuple[Step, ...]
    tolerance: float
    boundary: g.Box
    complete: bool
    unresolved: tuple[Unresolved, ...] = ()
    scene: str | None = None
    target: str | tuple[str, ...] | None = None
    stats: dict = field(default_factory=dict)
    units: str | None = None
    allowances: tuple[tuple[str, str, float], ...] = ()
    """Pairs that overlap as assembled, and the overlap depth each keeps (plan-format.md): motions
    that keep that overlap are valid, motions that deepen it are not."""

    # ---------------------------------------------------------------- derived plans

    def assembly(self) -> "Plan":
        """The assembly plan: this disassembly reversed step by step, each path reversed."""
        if self.operation != "disassembly":
            raise PlanError(f"only a disassembly reverses into an assembly (this is a {self.operation})")
        steps = tuple(s.reversed() for s in reversed(self.steps))
        return replace(self, operation="assembly", steps=steps)

    # ---------------------------------------------------------------- JSON

    def to_json(self) -> dict:
        target = self.target
        if isinstance(target, tuple):
            target = list(target)
        d = {
            "format": FORMAT,
            "version": VERSION,
            "scene": self.scene,
            "operation": self.operation,
            "target": target,
            "tolerance": _f(self.tolerance),
            "boundary": {"min": [_f(x) for x in self.boundary.lo], "max": [_f(x) for x in self.boundary.hi]},
            "complete": bool(self.complete),
            "steps": [s.to_json() for s in self.steps],
            "unresolved": [u.to_json() for u in self.unresolved],
            "stats": self.stats,
        }
        if self.units is not None:
            d["units"] = self.units
        if self.allowances:
            d["allowances"] = [{"parts": [a, b], "overlap": _f(depth)} for a, b, depth in self.allowances]
        return d

    def dumps(self) -> str:
        """The plan's JSON: indented, with each pose and vector on one line."""
        text = json.dumps(self.to_json(), indent=2, sort_keys=False, allow_nan=False)
        return _NUM_LIST.sub(lambda mt: "[" + ", ".join(x.strip() for x in mt.group(1).split(",")) + "]",
                             text) + "\n"

    def save(self, path) -> None:
        """Write the plan's JSON atomically (a temporary file, then a rename)."""
        from .io import atomic_write
        atomic_write(Path(path), self.dumps().encode())

    @staticmethod
    def loads(text: str, path: str = "<string>") -> "Plan":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise PlanError(f"{path}:{e.lineno}:{e.colno}: not JSON: {e.msg}") from None
        except RecursionError:
            raise PlanError(f"{path}: JSON nested too deeply") from None
        return Plan.from_json(d, path)

    @staticmethod
    def load(path) -> "Plan":
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            raise PlanError(f"{path}: cannot read: {e.strerror}") from None
        except UnicodeDecodeError:
            raise PlanError(f"{path}: not UTF-8 text") from None
        return Plan.loads(text, str(path))

    @staticmethod
    def from_json(d, path: str = "<plan>") -> "Plan":
        def bad(msg):
            return PlanError(f"{path}: {msg}")

        if not isinstance(d, dict):
            raise bad("a plan is a JSON object")
        _keys(d, _TOP, _TOP_OPTIONAL, "the plan", bad)
        if d.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}")
        if d.get("version") != VERSION:
            raise bad(f"unsupported version {d.get('version')!r} (this sp reads version {VERSION})")
        op = d.get("operation")
        if op not in OPERATIONS:
            raise bad(f"'operation' must be one of {', '.join(OPERATIONS)}")
        tol = d.get("tolerance")
        if not _is_num(tol) or not tol > 0:
            raise bad("'tolerance' must be a positive number")
        b = d.get("boundary")
        if not isinstance(b, dict) or not _is_vec(b.get("min"), 3) or not _is_vec(b.get("max"), 3):
            raise bad("'boundary' needs 'min' and 'max', each 3 numbers")
        _keys(b, ("min", "max"), (), "'boundary'", bad)
        boundary = g.Box(np.array(b["min"], dtype=float), np.array(b["max"], dtype=float))
        if boundary.empty:
            raise bad("'boundary' min exceeds max")
        if not isinstance(d.get("complete"), bool):
            raise bad("'complete' must be true or false")
        steps_in = d.get("steps")
        if not isinstance(steps_in, list):
            raise bad("'steps' must be a list")
        steps = []
        for k, s in enumerate(steps_in):
            where = f"step {k + 1}"
            if not isinstance(s, dict):
                raise bad(f"{where}: a step is an object")
            _keys(s, _STEP, ("alternatives",), where, bad)
            part = s.get("part")
            if isinstance(part, list) and part and all(isinstance(x, str) for x in part):
                part = tuple(part)
            elif not isinstance(part, str):
                raise bad(f"{where}: 'part' must be a part name or a list of names")
            if s.get("action") not in ("remove", "insert"):
                raise bad(f"{where}: 'action' must be 'remove' or 'insert'")
            path_in = s.get("path")
            if not isinstance(path_in, list) or len(path_in) < 2 or not all(_is_vec(p, 7) for p in path_in):
                raise bad(f"{where}: 'path' must be two or more poses of 7 numbers")
            path_arr = np.array(path_in, dtype=float)
            qn = np.linalg.norm(path_arr[:, 3:7], axis=1)
            if np.any(np.abs(qn - 1) > 1e-6):
                raise bad(f"{where}: a pose's quaternion is not of unit length")
            ap = s.get("approach")
            if ap is not None and not _is_vec(ap, 3):
                raise bad(f"{where}: 'approach' must be 3 numbers or null")
            robot = s.get("robot")
            if robot is not None and not isinstance(robot, dict):
                raise bad(f"{where}: 'robot' must be an object or null")
            planner = s.get("planner")
            if not isinstance(planner, str):
                raise bad(f"{where}: 'planner' must be a string")
            alts = []
            alts_in = s.get("alternatives", [])
            if not isinstance(alts_in, list):
                raise bad(f"{where}: 'alternatives' must be a list")
            for j, a in enumerate(alts_in, 1):
                aw = f"{where}, alternative {j}"
                if not isinstance(a, dict):
                    raise bad(f"{aw}: an alternative is an object")
                _keys(a, ("planner", "path"), (), aw, bad)
                if not isinstance(a["planner"], str):
                    raise bad(f"{aw}: 'planner' must be a string")
                ap_in = a["path"]
                if not isinstance(ap_in, list) or len(ap_in) < 2 or not all(_is_vec(p, 7) for p in ap_in):
                    raise bad(f"{aw}: 'path' must be two or more poses of 7 numbers")
                arr = np.array(ap_in, dtype=float)
                if np.any(np.abs(np.linalg.norm(arr[:, 3:7], axis=1) - 1) > 1e-6):
                    raise bad(f"{aw}: a pose's quaternion is not of unit length")
                alts.append((a["planner"], arr))
            steps.append(Step(part, s["action"], path_arr, planner,
                              None if ap is None else np.array(ap, dtype=float), robot, tuple(alts)))
        unres = []
        if not isinstance(d["unresolved"], list):
            raise bad("'unresolved' must be a list")
        for k, u in enumerate(d["unresolved"]):
            if not isinstance(u, dict) or u.get("reason") not in REASONS:
                raise bad(f"unresolved entry {k + 1}: needs a 'reason' among {', '.join(REASONS)}")
            if ("part" in u) == ("parts" in u):
                raise bad(f"unresolved entry {k + 1}: needs 'part' or 'parts' (one of them)")
            _keys(u, ("reason",), ("part", "parts", "blocked_by", "tried", "planners", "seconds", "checks",
                                   "cycle"), f"unresolved entry {k + 1}", bad)
            parts = u.get("parts") if "parts" in u else [u.get("part")]
            if not _is_names(parts, empty=False):
                raise bad(f"unresolved entry {k + 1}: 'part' or 'parts' must name parts")
            lists = {}
            for key in ("blocked_by", "tried"):
                v = u.get(key)
                if v is not None and not _is_names(v):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a list of "
                              f"{'part names' if key == 'blocked_by' else 'strings'}")
                lists[key] = tuple(v or ())
            for key in ("planners", "cycle"):
                v = u.get(key)
                if v is not None and not _is_names(v):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a list of strings")
                lists[key] = tuple(v or ())
            for key in ("seconds", "checks"):
                v = u.get(key)
                if v is not None and not (_is_num(v) and v >= 0):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a number, 0 or more")
            unres.append(Unresolved(tuple(parts), u["reason"], lists["blocked_by"], lists["tried"],
                                    lists["planners"], u.get("seconds"),
                                    None if u.get("checks") is None else int(u["checks"]), lists["cycle"]))
        target = d.get("target")
        if isinstance(target, list):
            if not _is_names(target, empty=False):
                raise bad("'target' must be a part name, a list of names, or null")
            target = tuple(target)
        stats = d["stats"]
        if not isinstance(stats, dict) or not all(_is_num(stats.get(k)) for k in ("seconds", "collision_checks")):
            raise bad("'stats' must be an object with at least 'seconds' and 'collision_checks'")
        if target is not None and not isinstance(target, (str, tuple)):
            raise bad("'target' must be a part name, a list of names, or null")
        if d["scene"] is not None and not isinstance(d["scene"], str):
            raise bad("'scene' must be a string or null")
        if d.get("units") is not None and not isinstance(d["units"], str):
            raise bad("'units' must be a string or null")
        allowances = []
        al = d.get("allowances", [])
        if not isinstance(al, list):
            raise bad("'allowances' must be a list")
        for k, a in enumerate(al):
            if not isinstance(a, dict):
                raise bad(f"allowance {k + 1}: an allowance is an object")
            _keys(a, ("parts", "overlap"), (), f"allowance {k + 1}", bad)
            if not _is_names(a["parts"]) or len(a["parts"]) != 2:
                raise bad(f"allowance {k + 1}: 'parts' must name two parts")
            if not _is_num(a["overlap"]) or a["overlap"] < 0:
                raise bad(f"allowance {k + 1}: 'overlap' must be a number, 0 or more")
            allowances.append((a["parts"][0], a["parts"][1], float(a["overlap"])))
        return Plan(op, tuple(steps), float(tol), boundary, d["complete"], tuple(unres),
                    d.get("scene"), target, stats, d.get("units"), tuple(allowances))

    # ---------------------------------------------------------------- the seed's text

    def to_text(self, assembly) -> str:
        """The seed's Appendix C layout: for each step the motion vector, then the part's description
        (as ``.sp`` facts) at its initial position.

        For an insertion the initial position is outside the assembly and the vector moves it into
        place; for a removal it is the assembled position and the vector moves it out. Curved or
        multi-segment paths list every segment's vector in order.
        """
        from .formats import kr
        from .model import Assembly
        out = [f"% sp plan: {self.operation}" + (f" of {self.scene}" if self.scene else "") +
               ("" if self.complete else " (incomplete)")]
        for s in self.steps:
            for name in s.parts:
                part = assembly.part(name)
                start = s.path[0]
                vecs = []
                for a, b in zip(s.path[:-1], s.path[1:]):
                    vecs.append(np.asarray(b[:3]) - np.asarray(a[:3]))
                for v in vecs:
                    out.append("(" + ", ".join(_seed_num(x) for x in v) + ")")
                rot = g.quat_angle(s.path[-1][3:7]) > 1e-12 or g.quat_angle(s.path[0][3:7]) > 1e-12
                if rot:
                    out.append("% this path also rotates the part: " + "; ".join(
                        "pose(" + ", ".join(f"{x:.6g}" for x in p) + ")" for p in s.path))
                if part.solid is not None:
                    moved = g.transformed(part.solid, g.pose_matrix(start)) if \
                        not np.allclose(start, g.IDENTITY) else part.solid
                    text = kr.dumps(Assembly((replace(part, solid=moved, attributes=()),)))
                    body = text.split("\n", 1)[1]
                    out.append(body.rstrip("\n"))
                else:
                    out.append(f"% {name}: a mesh part ({part.mesh.source or 'no file'})")
                out.append("")
        for u in self.unresolved:
            out.append(f"% unresolved: {', '.join(u.parts)} ({u.reason}"
                       + (f"; blocked by {', '.join(u.blocked_by)}" if u.blocked_by else "") + ")")
        return "\n".join(out).rstrip("\n") + "\n"


def _seed_num(x: float) -> str:
    """The seed's number form: ``0.525E+01``, ``-(0.525E+01)``."""
    x = float(x) + 0.0
    if x == 0:
        return "0.00E+00"
    e = int(math.floor(math.log10(abs(x)))) + 1
    mant = abs(x) / 10 ** e
    if mant >= 1.0:
        mant /= 10
        e += 1
    digits = f"{mant:.6f}".rstrip("0")
    if len(digits.split(".")[1]) < 2:
        digits = f"{mant:.2f}"
    s = f"{digits}E{'+' if e >= 0 else '-'}{abs(e):02d}"
    return f"-({s})" if x < 0 else s


_TOP = ("format", "version", "scene", "operation", "target", "tolerance", "boundary", "complete", "steps",
        "unresolved", "stats")
_TOP_OPTIONAL = ("units", "allowances")  # the scene's length unit, when it has one (robot plans need
# it); the pairs that overlap as assembled and what each keeps
_STEP = ("part", "action", "planner", "approach", "path", "robot")


def _keys(d: dict, required, optional, where: str, bad) -> None:
    """Every required key present and no other key than the optional ones."""
    missing = [k for k in required if k not in d]
    if missing:
        raise bad(f"{where}: missing {', '.join(repr(k) for k in missing)}")
    extra = sorted(k for k in d if k not in required and k not in optional)
    if extra:
        raise bad(f"{where}: unknown field{'s' if len(extra) > 1 else ''} "
                  f"{', '.join(repr(k) for k in extra)}")


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _is_vec(v, n) -> bool:
    return isinstance(v, list) and len(v) == n and all(_is_num(x) for x in v)


def _is_names(v, *, empty: bool = True) -> bool:
    """A JSON list of strings (part names, or the planners' labels of what they tried)."""
    return isinstance(v, list) and (empty or bool(v)) and all(isinstance(x, str) for x in v)


# ------------------------------------------------------------------------------------ checking


@dataclass(frozen=True)
class CheckReport:
    """What :func:`check` found: ``ok`` when every step holds; one line per problem."""

    ok: bool
    problems: tuple[str, ...]
    checks: int
    resolution: float
    tolerance: float

    def __bool__(self) -> bool:
        return self.ok


MAX_SEGMENT_SAMPLES = 10 ** 7
"""The most poses :func:`check` samples along one path segment. A segment that needs more (some
thousand diagonals of the model at the check's resolution; a plan of sp's own needs a few
thousand) is reported as a problem and not sampled: checking it would take hours or forever."""

FAR = 1e6
"""How far, in units of the scene's size (its diagonal or its distance from the origin, whichever is
larger), a pose's translation may reach. A removal ends just outside the boundary (about one
diagonal away); a translation a million times farther is no motion of this scene, and nearer the
float64 range it overflows (squared lengths of 1e155 and more are infinite)."""


def _positive(x, what: str) -> float:
    """``x`` as a float when it is a positive finite number; else PlanningError."""
    from .errors import PlanningError
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = math.nan
    if isinstance(x, bool) or not (math.isfinite(v) and v > 0):
        raise PlanningError(f"check: the {what} must be a positive number, not {x!r}")
    return v


def check(assembly, plan: Plan, *, resolution: float | None = None, tolerance: float | None = None,
          robot_checker=None, on_verified=None) -> CheckReport:
    """Re-validate ``plan`` against ``assembly`` from the geometry alone.

    A fresh collision world is built (nothing of the planner's state is reused), at a resolution
    four times finer than the planner's default unless given. Checked: every step names known
    parts; each part is handled as the operation requires (a disassembly removes every part once, an
    assembly inserts every part once, a repair removes parts up to the target and puts them back in
    reverse order); removal paths start at the assembled pose and end with the part's box outside
    the boundary (insertions the reverse); the boundary encloses the model; along every path the
    moving part overlaps no present part by more than the tolerance; robot joint values, where
    present, reproduce the grasp (``robot_checker``, see :mod:`sp.robot`).

    ``tolerance`` and ``resolution``, when given, must be positive (PlanningError otherwise). A pose
    farther from the scene than :data:`FAR` times its size, or a segment that needs more than
    :data:`MAX_SEGMENT_SAMPLES` samples, is a problem of its step (which is then not swept).
    ``on_verified``, when given, is called with ``k`` each time steps ``1..k`` are found to hold
    with no problem so far (a caller interrupted during the check knows how far it got).
    """
    from .world import World

    from .mesh import Tessellation
    problems: list[str] = []
    if resolution is not None:
        resolution = _positive(resolution, "resolution")
    tol = _positive(tolerance, "tolerance") if tolerance is not None else \
        _positive(plan.tolerance, "plan's tolerance")
    diag = _model_diagonal(assembly)
    capped = tolerance is None and tol > 1e-2 * diag
    if capped:
        # a plan may not make its parts vanish by claiming a huge tolerance: check with the cap
        problems.append(f"the plan's tolerance {tol:.4g} is more than 1/100 of the model's size "
                        f"({diag:.4g}); checked with {1e-2 * diag:.4g} (give --tolerance to check "
                        "with another)")
        tol = 1e-2 * diag
    # a fresh world: its own meshes (chords twice as fine as the planner's) and 4x finer motions
    world = World(assembly, tolerance=tol, tessellation=Tessellation(chord_rel=math.inf,
                                                                     chord_abs=tol / 16),
                  resolution=resolution, resolution_scale=0.25)
    res = world.resolution
    names = set(assembly.names)
    far = FAR * max(world.bounds.diagonal, float(np.max(np.abs(np.concatenate(
        [world.bounds.lo, world.bounds.hi])))))

    def prob(msg):
        problems.append(msg)


    # the boundary must enclose the model
    if np.any(plan.boundary.lo > world.bounds.lo + 1e-9 * world.bounds.diagonal) or \
            np.any(plan.boundary.hi < world.bounds.hi - 1e-9 * world.bounds.diagonal):
        prob("boundary does not enclose the assembled model")
    boundary = plan.boundary
    world.boundary = boundary

    # who is where: for a removal the part must be present; for an insertion it must be out
    ops = plan.operation
    if ops == "assembly":
        # an assembly starts from what could not be taken apart (nothing, for a complete plan)
        present = {p for u in plan.unresolved for p in u.parts if p in names}
        world.set_present(present)
    else:
        present = set(names)
    removed_once: dict[str, int] = {}
    inserted_once: dict[str, int] = {}
    removal_order: list[str] = []
    for k, s in enumerate(plan.steps, 1):
        where = f"step {k} ({', '.join(s.parts)} {s.action})"
        unknown = [p for p in s.parts if p not in names]
        if unknown:
            prob(f"{where}: unknown part {', '.join(unknown)}")
            continue
        if ops == "disassembly" and s.action != "remove":
            prob(f"{where}: a disassembly only removes parts")
        if ops == "assembly" and s.action != "insert":
            prob(f"{where}: an assembly only inserts parts")
        path = np.asarray(s.path, dtype=float)
        # poses far outside the scene (1e300 overflows the lengths) are not swept
        reach = float(np.max(np.abs(path[:, :3]))) if np.all(np.isfinite(path)) else math.inf
        sane = reach <= far
        if not sane:
            prob(f"{where}: a pose of its path is {reach:.4g} from the origin, more than {far:.4g} "
                 f"({FAR:.0e} times the scene's size); not checked")
        ident_ok = lambda p: np.allclose(p[:3], 0, atol=1e-9 * world.bounds.diagonal) and \
            g.quat_angle(p[3:7]) < 1e-9
        if s.action == "remove":
            gone = [p for p in s.parts if p not in present]
            if gone:
                prob(f"{where}: {', '.join(gone)} is not in the assembly at this point "
                     f"({'removed twice' if any(p in removed_once for p in gone) else 'not present'})")
                continue
            if not ident_ok(path[0]):
                prob(f"{where}: the path does not start at the assembled pose")
            for p in s.parts:
                removed_once[p] = removed_once.get(p, 0) + 1
                removal_order.append(p)
        else:
            already = [p for p in s.parts if p in present]
            if already:
                prob(f"{where}: {', '.join(already)} is already in the assembly (inserted twice?)")
                continue
            if not ident_ok(path[-1]):
                prob(f"{where}: the path does not end at the assembled pose")
            for p in s.parts:
                inserted_once[p] = inserted_once.get(p, 0) + 1
        # collision along the path against the parts present during the step
        others = present - set(s.parts)
        world.set_present(others)

        def sweep_path(path, where):
            """Problems of one removal (or insertion) path of this step."""
            end = path[-1] if s.action == "remove" else path[0]
            for p in s.parts:
                if not world.outside_boundary(p, end):
                    prob(f"{where}: the path's far end leaves {p} inside the boundary")
            for p in s.parts:
                blockers = set()
                for j, (a, b) in enumerate(zip(path[:-1], path[1:]), 1):
                    if np.allclose(a[3:7], b[3:7], atol=1e-12) and g.quat_angle(a[3:7]) < 1e-12:
                        dvec = b[:3] - a[:3]
                        dist = float(np.linalg.norm(dvec))
                        if dist == 0:
                            continue
                        if np.allclose(a[:3], 0):
                            sw = world.sweep(p, dvec / dist, dist, resolution=resolution)
                            blockers |= sw.blockers
                            continue
                    # the finest resolution check_motion may use: an upper bound of its samples
                    n = world.segment_length(p, a, b) / res
                    if not n <= MAX_SEGMENT_SAMPLES:
                        prob(f"{where}: segment {j} of the path needs {n:.3g} samples at resolution "
                             f"{res:.4g} (more than {MAX_SEGMENT_SAMPLES:.0e}); not checked")
                        continue
                    mc = world.check_motion(p, a, b, collect=True, resolution=resolution)
                    blockers |= mc.blockers
                # the assembled pose itself
                if s.action == "remove":
                    blockers |= world.collisions(p, g.IDENTITY) - set()
                if blockers:
                    prob(f"{where}: {p} passes through {', '.join(sorted(blockers))}")

        if sane:
            sweep_path(path, where)
        for j, (_, alt) in enumerate(s.alternatives, 1):
            aw = f"{where}, alternative {j}"
            alt = np.asarray(alt, dtype=float)
            a_reach = float(np.max(np.abs(alt[:, :3]))) if np.all(np.isfinite(alt)) else math.inf
            if not a_reach <= far:
                prob(f"{aw}: a pose of its path is {a_reach:.4g} from the origin; not checked")
                continue
            if not ident_ok(alt[0] if s.action == "remove" else alt[-1]):
                prob(f"{aw}: the path does not {'start' if s.action == 'remove' else 'end'} at the "
                     "assembled pose")
            sweep_path(alt, aw)
        if s.action == "remove":
            present -= set(s.parts)
        else:
            present |= set(s.parts)
        if sane and s.robot is not None and robot_checker is not None:
            for msg in robot_checker(assembly, plan, s, world):
                prob(f"{where}: {msg}")
        elif sane and s.robot is not None and s.robot.get("joints") is not None:
            from .robot import check_step_robot  # noqa: F401  (imports torch only when needed)
            for msg in check_step_robot(assembly, plan, s, world):
                prob(f"{where}: {msg}")
        if on_verified is not None and not problems:
            on_verified(k)

    twice = [p for p, c in removed_once.items() if c > 1]
    if twice:
        prob(f"removed twice: {', '.join(sorted(twice))}")
    twice = [p for p, c in inserted_once.items() if c > 1]
    if twice:
        prob(f"inserted twice: {', '.join(sorted(twice))}")
    unresolved = {p for u in plan.unresolved for p in u.parts}
    if ops == "disassembly":
        missing = sorted(names - set(removed_once) - unresolved)
        if missing:
            prob(f"not removed and not reported unresolved: {', '.join(missing)}")
        if plan.complete and (unresolved or len(set(removed_once)) < len(names)):
            prob("plan says complete but not every part was removed")
    elif ops == "assembly":
        missing = sorted(names - set(inserted_once) - unresolved)
        if missing:
            prob(f"not inserted and not reported unresolved: {', '.join(missing)}")
        if plan.complete and (unresolved or len(set(inserted_once)) < len(names)):
            prob("plan says complete but not every part was inserted")
    else:
        targets = plan.target if isinstance(plan.target, tuple) else (plan.target,)
        targets = tuple(t for t in targets if t is not None)
        if not targets:
            prob("a repair plan needs a target")
        for t in targets:
            if t not in names:
                prob(f"repair target {t} is not a part")
            elif plan.complete and t not in removed_once:
                prob(f"repair target {t} is never removed")
        if plan.complete:
            out_now = sorted(names - present)
            if out_now:
                prob(f"repair leaves parts out of the assembly: {', '.join(out_now)}")
            ins = [s for s in plan.steps if s.action == "insert"]
            rem = [s for s in plan.steps if s.action == "remove"]
            if [s.parts for s in ins] != [s.parts for s in reversed(rem)]:
                prob("repair does not put the parts back in the reverse order of removal")
            first_insert = next((k for k, s in enumerate(plan.steps) if s.action == "insert"),
                                len(plan.steps))
            if any(s.action == "remove" for s in plan.steps[first_insert:]):
                prob("repair removes a part after it started putting parts back")
    return CheckReport(not problems, tuple(problems), world.counters.checks, res, tol)


def _model_diagonal(assembly) -> float:
    boxes = [g.part_envelope(p) for p in assembly.parts]
    b = boxes[0]
    for o in boxes[1:]:
        b = b.union(o)
    return b.diagonal


# ---------------------------------------------------------------------- sp.plan(...) is callable


class _CallableModule(types.ModuleType):
    def __call__(self, assembly, **options):
        """Plan ``assembly``; see :func:`sp.search.plan`."""
        from .search import plan as _plan
        return _plan(assembly, **options)


sys.modules[__name__].__class__ = _CallableModule
