"""Plans: :class:`Plan`, :class:`Step` and :class:`Unresolved`, their enums (:class:`Operation`,
:class:`Action`, :class:`Reason`), reversal, and the ``sp-plan`` JSON (``plan-format.md``).

Nothing here plans or checks: :mod:`sp.search` makes plans, :mod:`sp.check` re-validates them,
:mod:`sp.formats.appendix_c` writes the seed's text. ``sp.plan(assembly, ...)`` (the package's
callable module, see ``sp/__init__.py``) runs the planner.
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import geometry as g
from .errors import PlanError

__all__ = ["Plan", "Step", "Unresolved", "Operation", "Action", "Reason", "FORMAT", "VERSION",
           "OPERATIONS", "REASONS", "is_number", "is_vector", "is_names"]

_NUM_LIST = __import__("re").compile(r"\[\s+((?:-?[0-9][0-9eE.+-]*,\s+)*-?[0-9][0-9eE.+-]*)\s+\]")

FORMAT = "sp-plan"
VERSION = 1


class Operation(enum.StrEnum):
    """What a plan does."""

    DISASSEMBLY = "disassembly"
    ASSEMBLY = "assembly"
    REPAIR = "repair"


class Action(enum.StrEnum):
    """What a step does with its part."""

    REMOVE = "remove"
    INSERT = "insert"


class Reason(enum.StrEnum):
    """Why a part is unresolved (plan-format.md)."""

    NOT_FOUND = "not-found"
    """No removal was found within the budget by the planners tried (nothing is proven)."""
    INSEPARABLE = "inseparable"
    """Proven: every small motion of every part of the group collides."""
    BLOCKED = "blocked"
    """A fastening constraint and the geometry deadlock (the entry's ``cycle`` says how)."""
    UNREACHABLE = "unreachable"
    """Free to leave, but the robot cannot do it."""
    TIMEOUT = "timeout"
    """The plan's budget ran out (or it was interrupted) before the part's tries were done."""


OPERATIONS = tuple(o.value for o in Operation)
REASONS = tuple(r.value for r in Reason)


def _as(enum_type, value, what: str):
    try:
        return enum_type(value)
    except ValueError:
        raise ValueError(f"{what} must be one of {', '.join(e.value for e in enum_type)}, not {value!r}") from None


@dataclass(frozen=True)
class Step:
    """One move: a part (or a group moving as one) removed or inserted along a path."""

    part: str | tuple[str, ...]
    action: Action
    """:attr:`Action.REMOVE` or :attr:`Action.INSERT` (a plain string is converted)."""
    path: np.ndarray
    """``(k, 7)`` poses ``[tx, ty, tz, qw, qx, qy, qz]`` applied to the assembled geometry."""
    planner: str
    approach: np.ndarray | None = None
    robot: dict | None = None
    alternatives: tuple[tuple[str, np.ndarray], ...] = ()
    """Other removal paths of the same step, ``(planner, path)``, shortest first (``sp plan
    --paths K``): distinct exits, each valid with the same parts present, for a robot that cannot
    reach the first. The robot (when one is asked for) is checked on ``path`` only."""

    def __post_init__(self):
        object.__setattr__(self, "action", _as(Action, self.action, "a step's action"))

    @property
    def parts(self) -> tuple[str, ...]:
        return (self.part,) if isinstance(self.part, str) else tuple(self.part)

    def reversed(self) -> "Step":
        """The same move the other way: remove <-> insert, the path reversed."""
        action = Action.INSERT if self.action is Action.REMOVE else Action.REMOVE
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
            "action": self.action.value,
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
    reason: Reason
    """Why (a plain string is converted to the :class:`Reason`)."""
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

    def __post_init__(self):
        object.__setattr__(self, "reason", _as(Reason, self.reason, "an unresolved entry's reason"))

    def to_json(self) -> dict:
        d: dict = {}
        if len(self.parts) == 1 and self.reason is not Reason.INSEPARABLE:
            d["part"] = self.parts[0]
        else:
            d["parts"] = list(self.parts)
        d["reason"] = self.reason.value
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

    operation: Operation
    """What the plan does (a plain string is converted)."""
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

    def __post_init__(self):
        object.__setattr__(self, "operation", _as(Operation, self.operation, "a plan's operation"))

    # ---------------------------------------------------------------- derived plans

    def assembly(self) -> "Plan":
        """The assembly plan: this disassembly reversed step by step, each path reversed."""
        if self.operation != "disassembly":
            raise PlanError(f"only a disassembly reverses into an assembly (this is a {self.operation})")
        steps = tuple(s.reversed() for s in reversed(self.steps))
        return replace(self, operation=Operation.ASSEMBLY, steps=steps)

    # ---------------------------------------------------------------- JSON

    def to_json(self) -> dict:
        target = self.target
        if isinstance(target, tuple):
            target = list(target)
        d = {
            "format": FORMAT,
            "version": VERSION,
            "scene": self.scene,
            "operation": self.operation.value,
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
        _check_keys(d, _TOP, _TOP_OPTIONAL, "the plan", bad)
        if d.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}")
        if d.get("version") != VERSION:
            raise bad(f"unsupported version {d.get('version')!r} (this sp reads version {VERSION})")
        op = d.get("operation")
        if op not in OPERATIONS:
            raise bad(f"'operation' must be one of {', '.join(OPERATIONS)}")
        tol = d.get("tolerance")
        if not is_number(tol) or not tol > 0:
            raise bad("'tolerance' must be a positive number")
        b = d.get("boundary")
        if not isinstance(b, dict) or not is_vector(b.get("min"), 3) or not is_vector(b.get("max"), 3):
            raise bad("'boundary' needs 'min' and 'max', each 3 numbers")
        _check_keys(b, ("min", "max"), (), "'boundary'", bad)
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
            _check_keys(s, _STEP, ("alternatives",), where, bad)
            part = s.get("part")
            if isinstance(part, list) and part and all(isinstance(x, str) for x in part):
                part = tuple(part)
            elif not isinstance(part, str):
                raise bad(f"{where}: 'part' must be a part name or a list of names")
            if s.get("action") not in ("remove", "insert"):
                raise bad(f"{where}: 'action' must be 'remove' or 'insert'")
            path_in = s.get("path")
            if not isinstance(path_in, list) or len(path_in) < 2 or not all(is_vector(p, 7) for p in path_in):
                raise bad(f"{where}: 'path' must be two or more poses of 7 numbers")
            path_arr = np.array(path_in, dtype=float)
            qn = np.linalg.norm(path_arr[:, 3:7], axis=1)
            if np.any(np.abs(qn - 1) > 1e-6):
                raise bad(f"{where}: a pose's quaternion is not of unit length")
            ap = s.get("approach")
            if ap is not None and not is_vector(ap, 3):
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
                _check_keys(a, ("planner", "path"), (), aw, bad)
                if not isinstance(a["planner"], str):
                    raise bad(f"{aw}: 'planner' must be a string")
                ap_in = a["path"]
                if not isinstance(ap_in, list) or len(ap_in) < 2 or not all(is_vector(p, 7) for p in ap_in):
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
            _check_keys(u, ("reason",), ("part", "parts", "blocked_by", "tried", "planners", "seconds", "checks",
                                   "cycle"), f"unresolved entry {k + 1}", bad)
            parts = u.get("parts") if "parts" in u else [u.get("part")]
            if not is_names(parts, empty=False):
                raise bad(f"unresolved entry {k + 1}: 'part' or 'parts' must name parts")
            lists = {}
            for key in ("blocked_by", "tried"):
                v = u.get(key)
                if v is not None and not is_names(v):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a list of "
                              f"{'part names' if key == 'blocked_by' else 'strings'}")
                lists[key] = tuple(v or ())
            for key in ("planners", "cycle"):
                v = u.get(key)
                if v is not None and not is_names(v):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a list of strings")
                lists[key] = tuple(v or ())
            for key in ("seconds", "checks"):
                v = u.get(key)
                if v is not None and not (is_number(v) and v >= 0):
                    raise bad(f"unresolved entry {k + 1}: {key!r} must be a number, 0 or more")
            unres.append(Unresolved(tuple(parts), u["reason"], lists["blocked_by"], lists["tried"],
                                    lists["planners"], u.get("seconds"),
                                    None if u.get("checks") is None else int(u["checks"]), lists["cycle"]))
        target = d.get("target")
        if isinstance(target, list):
            if not is_names(target, empty=False):
                raise bad("'target' must be a part name, a list of names, or null")
            target = tuple(target)
        stats = d["stats"]
        if not isinstance(stats, dict) or not all(is_number(stats.get(k)) for k in ("seconds", "collision_checks")):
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
            _check_keys(a, ("parts", "overlap"), (), f"allowance {k + 1}", bad)
            if not is_names(a["parts"]) or len(a["parts"]) != 2:
                raise bad(f"allowance {k + 1}: 'parts' must name two parts")
            if not is_number(a["overlap"]) or a["overlap"] < 0:
                raise bad(f"allowance {k + 1}: 'overlap' must be a number, 0 or more")
            allowances.append((a["parts"][0], a["parts"][1], float(a["overlap"])))
        return Plan(op, tuple(steps), float(tol), boundary, d["complete"], tuple(unres),
                    d.get("scene"), target, stats, d.get("units"), tuple(allowances))

    # ---------------------------------------------------------------- the seed's text

    def to_text(self, assembly) -> str:
        """The seed's Appendix C layout of this plan (:func:`sp.formats.appendix_c.plan_text`)."""
        from .formats.appendix_c import plan_text
        return plan_text(self, assembly)


_TOP = ("format", "version", "scene", "operation", "target", "tolerance", "boundary", "complete", "steps",
        "unresolved", "stats")
_TOP_OPTIONAL = ("units", "allowances")  # the scene's length unit, when it has one (robot plans need
# it); the pairs that overlap as assembled and what each keeps
_STEP = ("part", "action", "planner", "approach", "path", "robot")


def _check_keys(d: dict, required, optional, where: str, bad) -> None:
    """Every required key present and no other key than the optional ones."""
    missing = [k for k in required if k not in d]
    if missing:
        raise bad(f"{where}: missing {', '.join(repr(k) for k in missing)}")
    extra = sorted(k for k in d if k not in required and k not in optional)
    if extra:
        raise bad(f"{where}: unknown field{'s' if len(extra) > 1 else ''} "
                  f"{', '.join(repr(k) for k in extra)}")


def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def is_vector(v, n) -> bool:
    return isinstance(v, list) and len(v) == n and all(is_number(x) for x in v)


def is_names(v, *, empty: bool = True) -> bool:
    """A JSON list of strings (part names, or the planners' labels of what they tried)."""
    return isinstance(v, list) and (empty or bool(v)) and all(isinstance(x, str) for x in v)
