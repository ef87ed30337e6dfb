"""The job model of a batch: what a scene becomes (:class:`Status`, :class:`SceneResult`), the plan
options that define a result (:class:`PlanOptions`), one scene to plan (:class:`Job`), progress
(:class:`Event`) and the whole run (:class:`BatchReport`); the work of one job
(:func:`plan_scene`: load the scene, plan it with ``check=True``) and the resume record
(:func:`resumable`: an earlier run's plan of the same scene and key). See :mod:`sp.batch`.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SpError
from ..query import DEFAULT_CHAIN

__all__ = ["Status", "PlanOptions", "Scene", "Job", "SceneResult", "Event", "BatchReport", "plan_scene",
           "resumable"]

log = logging.getLogger("sp")


class Status(enum.Enum):
    """What became of one scene."""

    COMPLETE = "complete"
    """A complete plan was written."""
    INCOMPLETE = "incomplete"
    """A plan was written that does not handle every part (``reason`` lists the unresolved)."""
    ERROR = "error"
    """The scene could not be read or planned (``reason``: the exception's class and message)."""
    TIMEOUT = "timeout"
    """The attempt ran past the hard limit and was killed."""
    CRASHED = "crashed"
    """The worker died (a signal or an exit without a result), on every attempt."""
    PENDING = "pending"
    """Not finished (an interrupted run)."""


# ------------------------------------------------------------------------------------ values


@dataclass(frozen=True)
class PlanOptions:
    """The plan options that define a result: they are part of every scene's key."""

    operation: str = "disassembly"
    """``"disassembly"`` or ``"assembly"`` (a repair needs a target per scene)."""
    planners: tuple[str, ...] = DEFAULT_CHAIN
    """The planner chain (names of the ``sp.planners`` entry points; by default ``sp plan``'s)."""
    time_limit: float | None = None
    """The planner's own time limit per scene (seconds, ``sp plan --plan-time-limit``), or None: sp
    plan's default. Each part query has ``sp plan``'s default budget."""
    tolerance: float | None = None
    """Contact tolerance in model units (None: 1e-4 of the bounding-box diagonal)."""
    seed: int = 0
    units: str | None = None
    """The scenes' length unit where they declare none."""
    robot: str | None = None
    """A robot name or URDF file (robot reach is then required), or None. A URDF path must exist
    where the job runs."""
    robot_base: str | None = None
    tool: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "planners", tuple(self.planners))

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["planners"] = list(self.planners)
        return d


@dataclass(frozen=True)
class Scene:
    """One input scene."""

    path: str
    """As given or found (relative paths stay relative); the plan's ``scene`` field."""
    name: str
    """The result name: ``plans/NAME.plan.json`` (unique within a batch)."""


@dataclass(frozen=True)
class Job:
    """One scene to plan, as sent to a worker (picklable, small unless ``files`` is set)."""

    scene: str
    name: str
    key: str
    options: PlanOptions
    kill_after: float | None = None
    """Hard wall-clock limit of one attempt (seconds), or None."""
    attempt: int = 1
    files: dict[str, bytes] | None = None
    """The scene's files, by path relative to a common root, when they travel with the job (Ray);
    None: read ``scene`` where the job runs."""
    entry: str | None = None
    """With ``files``: the scene's path relative to that root."""


@dataclass(frozen=True)
class SceneResult:
    """The outcome of one scene."""

    scene: str
    name: str
    status: Status
    reason: str = ""
    """Why it is not complete: the unresolved parts, the exception, the limit, the signal."""
    parts: int | None = None
    seconds: float = 0.0
    """Wall-clock seconds of the attempt that gave this result (load, plan, check)."""
    cpu_seconds: float | None = None
    """CPU seconds of that attempt's process (None where it died)."""
    planners: tuple[str, ...] = ()
    """The planners that produced the plan's steps, in order of first use."""
    steps: int = 0
    attempts: int = 1
    resumed: bool = False
    """Taken from an earlier run's plan (nothing was planned)."""
    warnings: tuple[str, ...] = ()
    """What the planner logged at WARNING or above (each message once, at most 20), kept for the
    summary instead of printed (``-v`` prints them as they come)."""
    key: str = ""
    plan_json: str | None = field(default=None, repr=False)
    """The plan's JSON text, carried from the worker to the driver (not in the summary)."""

    @property
    def complete(self) -> bool:
        return self.status is Status.COMPLETE

    @property
    def has_plan(self) -> bool:
        return self.status in (Status.COMPLETE, Status.INCOMPLETE)

    def row(self) -> dict:
        """The summary row (JSON types)."""
        return {
            "scene": self.scene,
            "name": self.name,
            "parts": self.parts,
            "complete": self.complete,
            "status": self.status.value,
            "reason": self.reason,
            "seconds": round(float(self.seconds), 3),
            "cpu_seconds": None if self.cpu_seconds is None else round(float(self.cpu_seconds), 3),
            "planners": list(self.planners),
            "steps": self.steps,
            "attempts": self.attempts,
            "resumed": self.resumed,
            "plan": f"plans/{self.name}.plan.json" if self.has_plan else None,
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class Event:
    """Progress of a batch, for front ends. ``kind``: ``"resumed"`` (a scene skipped, with its
    ``result``), ``"start"`` (an attempt's child process started: ``pid``; local runs only, called
    from a worker thread), ``"retry"`` (a crashed attempt is run again) or ``"result"``."""

    kind: str
    scene: Scene
    attempt: int = 1
    pid: int | None = None
    result: SceneResult | None = None


@dataclass(frozen=True)
class BatchReport:
    """What :func:`run_batch` did."""

    results: tuple[SceneResult, ...]
    """One per scene, in input order."""
    seconds: float
    backend: str
    """``"local"`` or ``"ray"``."""
    workers: int

    @property
    def complete(self) -> bool:
        return all(r.complete for r in self.results)

    def counts(self) -> dict[str, int]:
        out = {"scenes": len(self.results), "resumed": sum(r.resumed for r in self.results)}
        for s in Status:
            out[s.value] = sum(r.status is s for r in self.results)
        return out


# ------------------------------------------------------------------------------------ one job


@contextmanager
def _scene_on_disk(job: Job):
    """The path to load: the job's scene, or its shipped files laid out in a temporary folder."""
    if job.files is None:
        yield job.scene
        return
    import tempfile
    with tempfile.TemporaryDirectory(prefix="sp-batch-") as d:
        for rel, data in job.files.items():
            q = Path(d, rel)
            q.parent.mkdir(parents=True, exist_ok=True)
            q.write_bytes(data)
        yield str(Path(d, job.entry or "."))


def _unresolved_reason(plan) -> str:
    out = []
    for u in plan.unresolved:
        s = f"{u.reason}: {', '.join(u.parts)}"
        if u.blocked_by:
            s += f" (blocked by {', '.join(u.blocked_by)})"
        out.append(s)
    return "; ".join(out) or "incomplete"


def _step_planners(plan) -> tuple[str, ...]:
    seen: list[str] = []
    for s in plan.steps:
        if s.planner not in seen:
            seen.append(s.planner)
    return tuple(seen)


def _result_from_plan(plan, scene: str, name: str, key: str, **kw) -> SceneResult:
    b = plan.stats.get("batch") if isinstance(plan.stats.get("batch"), dict) else {}
    kw.setdefault("parts", b.get("parts"))
    kw.setdefault("seconds", float(b.get("seconds", plan.stats.get("seconds", 0.0)) or 0.0))
    kw.setdefault("cpu_seconds", b.get("cpu_seconds"))
    kw.setdefault("warnings", tuple(str(w) for w in b.get("warnings") or ()))
    kw.setdefault("attempts", int(b.get("attempts", 1) or 1))
    return SceneResult(scene, name, Status.COMPLETE if plan.complete else Status.INCOMPLETE,
                       "" if plan.complete else _unresolved_reason(plan),
                       planners=_step_planners(plan), steps=len(plan.steps), key=key, **kw)


def plan_scene(job: Job) -> SceneResult:
    """Load and plan one scene here, in this process (``check=True``): never raises for a scene
    that cannot be read or planned, it reports it."""
    from dataclasses import replace
    from ..formats import load
    from ..search import plan as make_plan
    t0 = time.monotonic()
    c0 = time.process_time()
    o = job.options
    where = job.scene
    collect = _Collect()
    sp_log = logging.getLogger("sp")
    sp_log.addHandler(collect)
    level = sp_log.level
    if sp_log.getEffectiveLevel() > logging.WARNING:
        sp_log.setLevel(logging.WARNING)
    try:
        with _scene_on_disk(job) as path:
            where = path
            asm = load(path, units=o.units)
            robot = None
            if o.robot:
                from ..robot import ReachOptions, reach_checker
                robot = reach_checker(asm, ReachOptions(o.robot, base=o.robot_base, tool=o.tool, seed=o.seed))
            limit = {} if o.time_limit is None else {"time_limit": o.time_limit}
            p = make_plan(asm, operation=o.operation, planners=o.planners, **limit,
                          tolerance=o.tolerance, seed=o.seed, robot=robot, scene=job.scene, check=True)
    except Exception as e:  # a scene that cannot be read or planned is a result, not a crash
        msg = str(e).strip()
        if where != job.scene:
            msg = msg.replace(where, job.scene)
        if not isinstance(e, SpError):
            log.debug("%s: internal error", job.scene, exc_info=True)
        return SceneResult(job.scene, job.name, Status.ERROR, f"{type(e).__name__}: {msg}",
                           seconds=time.monotonic() - t0, cpu_seconds=time.process_time() - c0,
                           attempts=job.attempt, key=job.key, warnings=tuple(collect.messages))
    finally:
        sp_log.removeHandler(collect)
        sp_log.setLevel(level)
    seconds, cpu = time.monotonic() - t0, time.process_time() - c0
    warnings = tuple(m.replace(where, job.scene) for m in collect.messages)
    p = replace(p, stats={**p.stats, "batch": {"key": job.key, "parts": len(asm.parts),
                                               "seconds": round(seconds, 6), "cpu_seconds": round(cpu, 6),
                                               "attempts": job.attempt, "warnings": list(warnings)}})
    return _result_from_plan(p, job.scene, job.name, job.key, parts=len(asm.parts), seconds=seconds,
                             cpu_seconds=cpu, attempts=job.attempt, plan_json=p.dumps())


class _Collect(logging.Handler):
    """The distinct messages logged at WARNING or above (at most 20)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        msg = f"{record.levelname.lower()}: {record.getMessage()}"
        if msg not in self.messages and len(self.messages) < 20:
            self.messages.append(msg)


# ------------------------------------------------------------------------------------ resume


def resumable(path: Path, scene: Scene, key: str) -> SceneResult | None:
    """The earlier result in ``path`` if it is a valid plan of this scene with this key."""
    from ..errors import PlanError
    from ..plan import Plan
    if not path.is_file():
        return None
    try:
        p = Plan.load(path)
    except PlanError as e:
        log.info("%s: not a valid plan (%s); planning again", path, e)
        return None
    b = p.stats.get("batch")
    if not isinstance(b, dict) or b.get("key") != key or p.scene != scene.path:
        log.info("%s: made from another scene or other options; planning again", path)
        return None
    return _result_from_plan(p, scene.path, scene.name, key, resumed=True)
