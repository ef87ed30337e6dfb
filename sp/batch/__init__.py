"""Batch planning: many scenes, one plan each, on this machine's cores or on a Ray cluster.

    sp batch SCENES... -o RESULTS_DIR [--workers N] [--ray [ADDRESS]] [plan options]

A scene is a file (``.sp``, ``.igs``, a manifest, a mesh file), a mesh folder, a folder of scenes
(expanded recursively) or a list file (``@list.txt`` or ``*.txt``: one path per line, relative to
the list's folder, ``#`` comments). Each gets a stable result name (its stem, with as many parent
folders as it takes to tell apart scenes of the same stem) and writes::

    RESULTS_DIR/plans/NAME.plan.json     the plan (plan-format.md), for every scene that has one
    RESULTS_DIR/summary.csv              one row per scene (scene, name, parts, complete, status,
    RESULTS_DIR/summary.json               reason, seconds, cpu_seconds, planners, steps, attempts,
                                           resumed, plan)

The summary is written atomically and rewritten as results come in (at most once a second and at
the end), so an interrupted run leaves a consistent one with the unfinished scenes as ``pending``.

How it runs (the scenes are independent jobs; nothing here schedules them beyond handing them to an
existing engine):

- **One child process per scene attempt** (:func:`attempt`). The child loads the scene, plans with
  ``check=True`` and sends back the plan's JSON; the parent waits for it with a hard wall-clock
  limit (``kill_after``) and kills it when the limit passes. A crash (a segfault in a native
  library, the OOM killer, a ``SIGKILL``) therefore costs one attempt of one scene and is
  attributed to exactly that scene; a hang costs at most ``kill_after``. Children come from a
  ``forkserver`` that has imported the planning modules once (``spawn`` where there is none), so a
  child starts in milliseconds, and no child is forked from a process that runs threads (torch,
  OMPL, Ray). Children ignore ``SIGINT`` (the parent stops them) and die with their parent.
- **Locally**, a :class:`concurrent.futures.ThreadPoolExecutor` of ``workers`` threads runs
  :func:`attempt` for each scene: at most ``workers`` children at a time.
- **With Ray**, :func:`attempt` is a Ray task (``num_cpus=1``, ``max_retries`` for workers that die),
  results are collected with ``ray.wait`` as they finish, and at most ``workers`` (default: twice
  the cluster's CPUs) tasks are in flight. The scene's files travel with the task (no shared file
  system needed); the cluster's nodes need ``sp-planner`` installed. Without an address a local Ray
  is started (and stopped at the end); a Ray already initialised in this process is used as it is.
- **Retries**: a crashed attempt is retried up to ``retries`` times, then reported ``crashed``.
  Timeouts, errors and incomplete plans are results, not retried.
- **Time limits**: ``time_limit`` is the planner's own limit per scene (``sp plan
  --plan-time-limit``; default sp plan's: an incomplete plan with ``timeout`` reasons when it runs
  out); ``kill_after`` is the hard limit per attempt (default: twice that limit plus 60 s), reported
  ``timeout``.
- **Resume**: a scene is skipped when ``plans/NAME.plan.json`` loads as a valid ``sp-plan``, names
  the same scene, and records (in ``stats.batch.key``) the same key: a SHA-256 of the scene's bytes
  (the file; for a mesh folder or manifest, every mesh file it reads) and of the plan options. The
  plan was checked by :func:`sp.plan.check` before it was first written (``check=True``) and its
  file is written atomically, so it is not re-checked (that costs about as much as planning; run
  ``sp check`` for that). Incomplete plans are results too and are kept (``redo_incomplete``
  re-plans them); failed scenes have no plan and always run again. ``force`` re-plans everything.

Exit status of ``sp batch``: 0 when every scene's plan is complete, 2 when some are not (incomplete,
timeout, crashed, error), 1 for bad arguments.
"""

from __future__ import annotations

import csv
import dataclasses
import enum
import hashlib
import io
import json
import logging
import os
import re
import signal
import sys
import threading
import time
from concurrent import futures
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

from ..errors import SpError
from ..query import DEFAULT_CHAIN, DEFAULT_PLAN_TIME_LIMIT

__all__ = ["Status", "PlanOptions", "Scene", "Job", "SceneResult", "Event", "BatchReport",
           "expand_scenes", "scene_key", "scene_files", "attempt", "plan_scene", "run_batch",
           "write_summary", "warm_up", "default_kill_after", "options_from_args", "add_arguments", "run"]

log = logging.getLogger("sp")

SCENE_SUFFIXES = (".sp", ".igs", ".iges")
"""Files taken as scenes when a folder of scenes is expanded (besides manifests and mesh folders)."""
MANIFEST_NAMES = ("scene.toml", "scene.json")
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
LIST_SUFFIXES = (".txt",)

SUMMARY_FORMAT = "sp-batch-summary"
SUMMARY_VERSION = 1
SUMMARY_COLUMNS = ("scene", "name", "parts", "complete", "status", "reason", "seconds", "cpu_seconds",
                   "planners", "steps", "attempts", "resumed", "plan")

#: Modules the forkserver imports once, so that a child starts with them loaded.
_PRELOAD = ["numpy", "manifold3d", "fcl", "trimesh", "scipy.spatial", "scipy.sparse", "networkx",
            "sp.batch", "sp.search", "sp.plan", "sp.world", "sp.mesh", "sp.heuristics",
            "sp.formats.kr", "sp.formats.iges", "sp.formats.meshdir", "planners.straight"]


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


# ------------------------------------------------------------------------------------ scenes


def _is_mesh_folder(p: Path) -> bool:
    return any((p / n).is_file() for n in MANIFEST_NAMES) or any(
        f.is_file() and f.suffix.lower() in MESH_SUFFIXES for f in p.iterdir())


def _expand_folder(folder: Path) -> list[Path]:
    """The scenes in ``folder``: the folder itself when it is a mesh folder (a manifest, or mesh
    files and no other scene files), else its scene files and, recursively, its subfolders."""
    entries = sorted(e for e in folder.iterdir() if not e.name.startswith("."))
    files = [e for e in entries if e.is_file() and e.suffix.lower() in SCENE_SUFFIXES]
    if any((folder / n).is_file() for n in MANIFEST_NAMES) or (not files and _is_mesh_folder(folder)):
        return [folder]
    out = list(files)
    for e in entries:
        if e.is_dir():
            out.extend(_expand_folder(e))
    return out


def _read_list(path: Path) -> list[Path]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SpError(f"{path}: cannot read the list of scenes: {getattr(e, 'strerror', None) or e}") from None
    out = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        p = Path(line)
        out.append(p if p.is_absolute() else path.parent / p)
    return out


def expand_scenes(args: Iterable[str]) -> list[Scene]:
    """The scenes named by ``args`` (files, folders, list files), in order, each once, with
    unique result names. A path on the command line that does not exist is an error; an entry of a
    list file that does not exist is kept (its job reports the error)."""
    paths: list[Path] = []
    for a in args:
        is_list = a.startswith("@")
        p = Path(a[1:] if is_list else a)
        if not p.exists():
            raise SpError(f"{p}: no such file or folder")
        if is_list or (p.is_file() and p.suffix.lower() in LIST_SUFFIXES):
            for q in _read_list(p):
                paths.extend(_expand_folder(q) if q.is_dir() else [q])
        elif p.is_dir():
            found = _expand_folder(p)
            if not found:
                log.warning("%s: no scene in this folder", p)
            paths.extend(found)
        else:
            paths.append(p)
    seen: set[str] = set()
    unique: list[Path] = []
    for p in paths:
        k = os.path.normcase(os.path.abspath(p))
        if k not in seen:
            seen.add(k)
            unique.append(p)
    return [Scene(str(p), n) for p, n in zip(unique, _names(unique))]


def _clean(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", s).strip("._") or "scene"


def _components(p: Path) -> list[str]:
    """Name components of a scene path, innermost last (a manifest is named by its folder)."""
    a = Path(os.path.abspath(p))
    if a.name.lower() in MANIFEST_NAMES:
        a = a.parent
    parts = [x for x in a.parts if x not in ("/", "\\", "")]
    if a.suffix and not a.is_dir():
        parts[-1] = a.stem
    return [_clean(x) for x in parts] or ["scene"]


def _names(paths: Sequence[Path]) -> list[str]:
    """Unique names: the stem (``x``); scenes of the same folder and stem add their suffix
    (``x-sp``, ``x-igs``); then as many parent folders as it takes (``a__x``, ``b__x``); then a
    counter. The same inputs always give the same names."""
    comps = [_components(p) for p in paths]
    same: dict[tuple, list[int]] = {}
    for i, c in enumerate(comps):
        same.setdefault(tuple(c), []).append(i)
    for ix in same.values():
        if len(ix) > 1:
            for i in ix:
                suffix = _clean(Path(paths[i]).suffix.lstrip("."))
                if suffix != "scene":
                    comps[i] = comps[i][:-1] + [f"{comps[i][-1]}-{suffix}"]
    depth = [1] * len(paths)
    names = [c[-1] for c in comps]
    for _ in range(64):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n, []).append(i)
        grown = False
        for ix in groups.values():
            if len(ix) < 2:
                continue
            for i in ix:
                if depth[i] < len(comps[i]):
                    depth[i] += 1
                    names[i] = "__".join(comps[i][-depth[i]:])
                    grown = True
        if not grown:
            break
    out: list[str] = []
    taken: set[str] = set()
    for n in names:
        base, k = n, 2
        while n in taken:
            n = f"{base}-{k}"
            k += 1
        taken.add(n)
        out.append(n)
    return out


def _manifest_meshes(manifest: Path) -> list[Path]:
    """The mesh files a manifest names (for the key and for shipping); [] when it cannot be parsed
    (loading it will then report why)."""
    try:
        text = manifest.read_bytes()
        if manifest.suffix.lower() == ".json":
            doc = json.loads(text)
        else:
            import tomllib
            doc = tomllib.loads(text.decode("utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return []
    out = []
    for e in (doc.get("parts") or []) if isinstance(doc, dict) else []:
        if isinstance(e, dict) and isinstance(e.get("mesh"), str):
            q = Path(e["mesh"])
            q = q if q.is_absolute() else manifest.parent / q
            if q.is_file():
                out.append(q)
    return out


def scene_files(path) -> list[Path]:
    """The files that reading the scene at ``path`` reads, in a fixed order ([] if it is missing):
    the file itself; a manifest and the meshes it names; a mesh folder's mesh files."""
    p = Path(path)
    if p.is_dir():
        for n in MANIFEST_NAMES:
            if (p / n).is_file():
                return [p / n] + _manifest_meshes(p / n)
        return sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in MESH_SUFFIXES)
    if p.is_file():
        if p.suffix.lower() in (".toml", ".json"):
            return [p] + _manifest_meshes(p)
        return [p]
    return []


def _file_digest(path: Path) -> bytes:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.digest()


def scene_key(path, options: PlanOptions) -> str:
    """SHA-256 (hex) of the scene's files (names relative to the scene, and bytes) and of the
    options: a plan made with the same key is a plan of the same input."""
    p = Path(path)
    base = p if p.is_dir() else p.parent
    h = hashlib.sha256()
    files = scene_files(p)
    if not files:
        h.update(b"missing\0" + str(p).encode())
    for f in files:
        h.update(os.path.relpath(f, base).replace(os.sep, "/").encode() + b"\0")
        h.update(_file_digest(f))
    h.update(json.dumps(options.to_json(), sort_keys=True).encode())
    return h.hexdigest()


def _ship(path: str) -> tuple[dict[str, bytes], str]:
    """The scene's files by path relative to their common root, and the scene's own relative path."""
    p = Path(os.path.abspath(path))
    files = [Path(os.path.abspath(f)) for f in scene_files(p)]
    here = p if p.is_dir() else p.parent
    root = Path(os.path.commonpath([str(here)] + [str(f.parent) for f in files]))
    return ({f.relative_to(root).as_posix(): f.read_bytes() for f in files},
            p.relative_to(root).as_posix())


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


_ctx_lock = threading.Lock()
_ctx = None


def _context(extra_preload: Sequence[str] = ()):
    """The multiprocessing context for children: forkserver (modules preloaded) or spawn."""
    global _ctx
    with _ctx_lock:
        if _ctx is None:
            import multiprocessing as mp
            try:
                ctx = mp.get_context("forkserver")
                ctx.set_forkserver_preload(_PRELOAD + list(extra_preload))
            except ValueError:
                ctx = mp.get_context("spawn")
            _ctx = ctx
        return _ctx


def warm_up() -> None:
    """Start the forkserver now (it imports the planning modules once), so that a timed run does
    not count that second."""
    ctx = _context()
    p = ctx.Process(target=_noop, daemon=True)
    p.start()
    p.join()


def _noop() -> None:
    pass


def _die_with_parent() -> None:
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def _child(job: Job, conn) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one core per worker: torch, BLAS
    verbose = os.environ.get("SP_VERBOSE", "0")
    if verbose == "0":
        logging.getLogger("sp").propagate = False  # kept in the result, not printed over the progress bar
    else:
        level = logging.INFO if verbose == "1" else logging.DEBUG
        logging.basicConfig(level=level, format=f"sp: %(levelname)s: {job.name}: %(message)s")
    result = plan_scene(job)
    conn.send(result)
    conn.close()


class _Collect(logging.Handler):
    """The distinct messages logged at WARNING or above (at most 20)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        msg = f"{record.levelname.lower()}: {record.getMessage()}"
        if msg not in self.messages and len(self.messages) < 20:
            self.messages.append(msg)


def _signal_name(code: int | None) -> str:
    if code is None:
        return "no exit status"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code} without a result"


def attempt(job: Job, *, on_start: Callable[[int], None] | None = None,
            cancel: threading.Event | None = None) -> SceneResult:
    """Plan ``job`` in a child process, wait at most ``job.kill_after`` seconds, and report
    ``timeout`` (the child killed) or ``crashed`` (it died without a result) where it gave none.
    ``on_start(pid)`` is called once the child runs; ``cancel`` set stops it (reported pending)."""
    ctx = _context()
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(job, send), daemon=True, name=f"sp-batch:{job.name}")
    t0 = time.monotonic()
    proc.start()
    send.close()
    deadline = None if not job.kill_after else t0 + job.kill_after
    result: SceneResult | None = None
    status, reason = Status.CRASHED, ""
    try:
        if on_start is not None:
            on_start(proc.pid)
        while True:
            step = 0.25 if deadline is None else max(0.0, min(0.25, deadline - time.monotonic()))
            if recv.poll(step):
                try:
                    result = recv.recv()
                except (EOFError, OSError):
                    pass
                break
            if cancel is not None and cancel.is_set():
                status, reason = Status.PENDING, "cancelled"
                break
            if deadline is not None and time.monotonic() >= deadline:
                status, reason = Status.TIMEOUT, f"killed after {job.kill_after:g} s (the hard limit)"
                break
    finally:
        if result is None and proc.is_alive():
            proc.kill()
        proc.join(timeout=10)
        recv.close()
    if result is not None:
        return result
    if status is Status.CRASHED:
        reason = f"worker died ({_signal_name(proc.exitcode)})"
    return SceneResult(job.scene, job.name, status, reason, seconds=time.monotonic() - t0,
                       attempts=job.attempt, key=job.key)


# ------------------------------------------------------------------------------------ backends


class _Local:
    """Jobs on this machine: a thread pool whose threads each supervise one child at a time."""

    name = "local"

    def __init__(self, workers: int, on_event):
        self.workers = workers
        self.pool = futures.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="sp-batch")
        self.cancel = threading.Event()
        self.on_event = on_event

    def submit(self, job: Job, scene: Scene):
        def start(pid):
            self.on_event(Event("start", scene, job.attempt, pid=pid))
        return self.pool.submit(attempt, job, on_start=start, cancel=self.cancel)

    def wait(self, handles, timeout):
        done, _ = futures.wait(handles, timeout=timeout, return_when=futures.FIRST_COMPLETED)
        return list(done)

    def result(self, handle, job: Job) -> SceneResult:
        return handle.result()

    def capacity(self) -> int | None:
        return None  # the pool's own queue holds every job

    def close(self, interrupted: bool, running=()) -> None:
        if interrupted:
            self.cancel.set()  # each thread kills its child
        self.pool.shutdown(wait=True, cancel_futures=interrupted)


class _Ray:
    """Jobs as Ray tasks: ``ray.wait`` streams them back as they finish."""

    name = "ray"

    def __init__(self, address: str | None, workers: int | None, retries: int):
        try:
            import ray
        except ImportError:
            raise SpError("--ray needs Ray, an optional extra of sp: pip install 'sp-planner[ray]' "
                          "(or pip install 'ray>=2.9')") from None
        self.ray = ray
        self.started = False
        if not ray.is_initialized():
            kw = {"include_dashboard": False, "log_to_driver": False, "logging_level": logging.WARNING}
            if address:
                _reachable(address)
            try:
                if address:
                    ray.init(address=address, **kw)
                else:
                    ray.init(num_cpus=workers, **kw)
            except (ConnectionError, RuntimeError, ValueError) as e:
                raise SpError(f"cannot start or reach Ray{' at ' + address if address else ''}: {e}") from None
            self.started = True
        cpus = int(ray.cluster_resources().get("CPU", 1)) or 1
        self.workers = workers or cpus
        self.limit = workers or 2 * cpus
        self.task = ray.remote(num_cpus=1, max_retries=retries)(_ray_attempt)

    def submit(self, job: Job, scene: Scene):
        files, entry = _ship(job.scene)
        return self.task.remote(dataclasses.replace(job, files=files, entry=entry))

    def wait(self, handles, timeout):
        done, _ = self.ray.wait(list(handles), num_returns=1, timeout=timeout)
        return done

    def result(self, handle, job: Job) -> SceneResult:
        ex = self.ray.exceptions
        try:
            return self.ray.get(handle)
        except ex.TaskCancelledError:
            return SceneResult(job.scene, job.name, Status.PENDING, "cancelled", attempts=job.attempt,
                               key=job.key)
        except ex.RayTaskError as e:  # attempt() itself raised: a bug, reported per scene
            return SceneResult(job.scene, job.name, Status.ERROR, f"{type(e.cause).__name__}: {e.cause}",
                               attempts=job.attempt, key=job.key)
        except ex.RayError as e:  # the worker or its node died on every Ray retry
            return SceneResult(job.scene, job.name, Status.CRASHED,
                               f"Ray worker died ({type(e).__name__})", attempts=job.attempt, key=job.key)

    def capacity(self) -> int | None:
        return self.limit

    def close(self, interrupted: bool, running=()) -> None:
        if interrupted:
            for h in running:
                try:
                    self.ray.cancel(h, force=True)
                except Exception:  # already finished or gone
                    pass
        if self.started:
            self.ray.shutdown()


#: A child re-runs its parent's main script (multiprocessing's rule); in a Ray worker that is Ray's
#: worker script, whose imports the forkserver then holds already.
_RAY_PRELOAD = ("ray", "ray._private.workers.default_worker")


def _reachable(address: str) -> None:
    """Fail fast on a ``host:port`` nobody listens on (Ray itself keeps trying for minutes)."""
    import socket
    m = re.match(r"^(?:rays?://)?\[?([^\[\]]+?)\]?:(\d+)$", address)
    if m is None:
        return
    try:
        socket.create_connection((m.group(1), int(m.group(2))), timeout=10).close()
    except OSError as e:
        raise SpError(f"cannot reach a Ray cluster at {address}: {e.strerror or e}") from None


def _ray_attempt(job: Job) -> SceneResult:
    """The Ray task: :func:`attempt` in the Ray worker."""
    _context(_RAY_PRELOAD)
    return attempt(job)


# ------------------------------------------------------------------------------------ the batch


def _resumable(path: Path, scene: Scene, key: str) -> SceneResult | None:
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


def write_summary(out_dir, results: Sequence[SceneResult], *, options: PlanOptions, backend: str,
                  workers: int, seconds: float, finished: bool) -> None:
    """``summary.json`` and ``summary.csv`` in ``out_dir``, each written atomically."""
    from .. import __version__
    from ..io import atomic_write
    out = Path(out_dir)
    rows = [r.row() for r in results]
    counts = {"scenes": len(results), "resumed": sum(r.resumed for r in results)}
    for s in Status:
        counts[s.value] = sum(r.status is s for r in results)
    doc = {"format": SUMMARY_FORMAT, "version": SUMMARY_VERSION, "sp": __version__,
           "options": options.to_json(), "backend": backend, "workers": workers,
           "seconds": round(seconds, 3), "finished": finished, "counts": counts, "scenes": rows}
    atomic_write(out / "summary.json", (json.dumps(doc, indent=1) + "\n").encode())
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({**r, "planners": " ".join(r["planners"]), "parts": "" if r["parts"] is None else r["parts"],
                    "cpu_seconds": "" if r["cpu_seconds"] is None else r["cpu_seconds"],
                    "plan": r["plan"] or "", "complete": str(r["complete"]).lower(),
                    "resumed": str(r["resumed"]).lower()})
    atomic_write(out / "summary.csv", buf.getvalue().encode())


def default_kill_after(time_limit: float | None) -> float:
    """The hard limit per attempt: twice the planner's limit plus 60 s (loading, meshing and the
    plan's own check come on top of the search); without one, sp plan's default plan limit."""
    return 2.0 * (DEFAULT_PLAN_TIME_LIMIT if time_limit is None else time_limit) + 60.0


def run_batch(scenes: Sequence[Scene], out_dir, options: PlanOptions = PlanOptions(), *,
              workers: int | None = None, ray: bool = False, ray_address: str | None = None,
              retries: int = 1, kill_after: float | None = -1.0, force: bool = False,
              redo_incomplete: bool = False, on_event: Callable[[Event], None] | None = None
              ) -> BatchReport:
    """Plan every scene into ``out_dir`` (see the module's docstring); return what became of each.

    ``workers``: parallel jobs (default: this machine's cores; with Ray, at most this many tasks in
    flight). ``retries``: further attempts of a crashed scene. ``kill_after``: the hard limit per
    attempt in seconds (negative: :func:`default_kill_after`; None or 0: none). ``on_event`` is
    called with an :class:`Event` for each scene resumed, started, retried and finished.

    As with any use of :mod:`multiprocessing`, a script that calls this must guard its top level
    with ``if __name__ == "__main__":`` (the children import the main module).
    """
    t0 = time.monotonic()
    emit = on_event or (lambda e: None)
    out = Path(out_dir)
    plans = out / "plans"
    plans.mkdir(parents=True, exist_ok=True)
    if kill_after is not None and kill_after < 0:
        kill_after = default_kill_after(options.time_limit)
    if retries < 0:
        raise SpError("retries must be 0 or more")
    names = [s.name for s in scenes]
    if len(set(names)) != len(names):
        raise SpError("two scenes have the same result name")
    results: list[SceneResult] = [SceneResult(s.path, s.name, Status.PENDING) for s in scenes]
    jobs: list[tuple[int, Job]] = []
    for i, s in enumerate(scenes):
        key = scene_key(s.path, options)
        prev = None if force else _resumable(plans / f"{s.name}.plan.json", s, key)
        if prev is not None and not (redo_incomplete and not prev.complete):
            results[i] = prev
            emit(Event("resumed", s, result=prev))
            continue
        jobs.append((i, Job(s.path, s.name, key, options, kill_after or None)))

    if jobs:
        if ray:
            backend = _Ray(ray_address, workers, retries)
        else:
            backend = _Local(workers or _cores(), emit)
    else:
        backend = None
    backend_name = "ray" if ray else "local"
    n_workers = backend.workers if backend else (workers or _cores())
    last_write = [0.0]

    def save_summary(finished: bool, force_write: bool = False) -> None:
        now = time.monotonic()
        if force_write or now - last_write[0] >= 1.0:
            write_summary(out, results, options=options, backend=backend_name, workers=n_workers,
                          seconds=now - t0, finished=finished)
            last_write[0] = now

    save_summary(False, True)
    if backend is None:
        save_summary(True, True)
        return BatchReport(tuple(results), time.monotonic() - t0, backend_name, n_workers)

    queue = list(reversed(jobs))  # popped from the end: input order
    running: dict = {}
    interrupted = False
    try:
        while queue or running:
            cap = backend.capacity()
            while queue and (cap is None or len(running) < cap):
                i, job = queue.pop()
                running[backend.submit(job, scenes[i])] = (i, job)
            for h in backend.wait(list(running), timeout=1.0):
                i, job = running.pop(h)
                r = backend.result(h, job)
                if r.status is Status.CRASHED and job.attempt <= retries:
                    log.info("%s: %s; attempt %d of %d", job.scene, r.reason, job.attempt + 1, retries + 1)
                    nxt = dataclasses.replace(job, attempt=job.attempt + 1)
                    emit(Event("retry", scenes[i], nxt.attempt, result=r))
                    running[backend.submit(nxt, scenes[i])] = (i, nxt)
                    continue
                _store(plans, r)
                results[i] = dataclasses.replace(r, plan_json=None)
                emit(Event("result", scenes[i], job.attempt, result=results[i]))
                save_summary(False)
    except BaseException:
        interrupted = True
        raise
    finally:
        backend.close(interrupted, list(running))
        save_summary(not interrupted, True)
    return BatchReport(tuple(results), time.monotonic() - t0, backend_name, n_workers)


def _store(plans: Path, r: SceneResult) -> None:
    """Write the result's plan atomically, or remove a stale plan of a scene that now has none."""
    from ..io import atomic_write
    path = plans / f"{r.name}.plan.json"
    if r.plan_json is not None:
        atomic_write(path, r.plan_json.encode())
    elif r.status is not Status.PENDING:
        try:
            path.unlink()
        except FileNotFoundError:
            pass


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


# ------------------------------------------------------------------------------------ the CLI

EXAMPLES = """examples:
  sp batch scenes/ -o out/batch --workers 2
  sp batch @dataset.txt -o out/batch --time-limit 60 --planner straight,axis-path
  sp batch data/ -o out/batch --ray                  # a local Ray
  sp batch data/ -o out/batch --ray head-node:6379   # a running Ray cluster
"""

_ADDRESS = re.compile(r"^(auto|local|(ray|rays)://\S+|[\w.\-\[\]:]+:\d+)$")


def add_arguments(parser) -> None:
    from ..cli import robot_arguments
    parser.epilog = EXAMPLES

    def error(message: str):  # bad arguments exit 1 (2 means "some plans are not complete")
        parser.print_usage(sys.stderr)
        parser.exit(1, f"{parser.prog}: error: {message}\n")

    parser.error = error
    parser.add_argument("scenes", nargs="*", metavar="SCENE",
                        help="scene files, mesh folders, folders of scenes, or list files (@list.txt)")
    parser.add_argument("-o", "--output", required=True, metavar="RESULTS_DIR",
                        help="results: plans/NAME.plan.json, summary.csv, summary.json")
    parser.add_argument("--workers", type=int, help="scenes planned at once (default: the cores here; "
                        "with --ray: tasks in flight, default twice the cluster's CPUs)")
    parser.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                        help="run the scenes as Ray tasks on the cluster at ADDRESS (host:port, "
                        "ray://host:port or auto), or on a local Ray started for the batch")
    parser.add_argument("--op", default="disassembly", choices=("disassembly", "assembly"))
    parser.add_argument("--planner", default=",".join(DEFAULT_CHAIN),
                        help="planner chain, comma separated (default: sp plan's)")
    parser.add_argument("--time-limit", type=float, help="the planner's seconds per scene (sp plan's "
                        "--plan-time-limit; default: sp plan's)")
    parser.add_argument("--kill-after", type=float, help="hard wall-clock limit per scene attempt in "
                        "seconds (default: twice --time-limit plus 60, or 3600; 0: none)")
    parser.add_argument("--retries", type=int, default=1, help="further attempts of a scene whose "
                        "worker crashed (default 1)")
    parser.add_argument("--tolerance", type=float, help="contact tolerance in model units "
                        "(default 1e-4 of the bounding-box diagonal)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the sampling planners")
    parser.add_argument("--units", help="the scenes' length unit (mm, cm, m, inch) where they have none")
    parser.add_argument("--force", action="store_true", help="plan every scene again, even those "
                        "with a valid plan in RESULTS_DIR")
    parser.add_argument("--redo-incomplete", action="store_true",
                        help="plan again the scenes whose earlier plan is incomplete")
    robot_arguments(parser)


def options_from_args(args) -> PlanOptions:
    """The :class:`PlanOptions` of ``sp batch`` arguments, validated (bad ones raise SpError)."""
    from ..model import UNIT_METRES
    from ..query import available_planners
    chain = tuple(x.strip() for x in args.planner.split(",") if x.strip())
    if not chain:
        raise SpError("--planner names no planner")
    known = available_planners()
    unknown = [c for c in chain if c not in known]
    if unknown:
        raise SpError(f"unknown planner {', '.join(unknown)}; available: {', '.join(sorted(known)) or 'none'}")
    if args.time_limit is not None and not args.time_limit > 0:
        raise SpError("--time-limit must be positive")
    if args.units is not None and args.units not in UNIT_METRES:
        raise SpError(f"unknown unit {args.units!r}; use one of {', '.join(UNIT_METRES)}")
    if (args.robot_base or args.tool) and not args.robot:
        raise SpError("--robot-base and --tool need --robot")
    return PlanOptions(args.op, chain, args.time_limit, args.tolerance, args.seed, args.units,
                       args.robot, args.robot_base, args.tool)


def run(args, ui) -> int:
    scenes_in = list(args.scenes)
    address = args.ray
    if address and not _ADDRESS.match(address):
        # "--ray SCENE ...": argparse took the first scene for the address
        scenes_in.insert(0, address)
        address = ""
    if args.workers is not None and args.workers < 1:
        raise SpError("--workers must be 1 or more")
    if args.retries < 0:
        raise SpError("--retries must be 0 or more")
    if args.kill_after is not None and args.kill_after < 0:
        raise SpError("--kill-after must be 0 (none) or more")
    if not scenes_in:
        raise SpError("sp batch needs at least one scene (a file, a folder or a list file)")
    options = options_from_args(args)
    scenes = expand_scenes(scenes_in)
    if not scenes:
        raise SpError("no scene found in " + ", ".join(scenes_in))
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise SpError(f"{out}: not a folder")
    kill_after = -1.0 if args.kill_after is None else args.kill_after
    bar = ui.progress()
    state: dict = {"task": None, "done": 0}

    def on_event(e: Event) -> None:
        if e.kind in ("result", "resumed"):
            state["done"] += 1
            bar.update(state["task"], completed=state["done"], description=f"planned {e.scene.name}")
            r = e.result
            if ui.interactive and r is not None and not r.complete and not r.resumed:
                bar.console.print(f"[bold yellow]{r.status.value}[/] {r.scene}: {r.reason}")
        elif e.kind == "retry":
            log.warning("%s: %s; trying again (attempt %d)", e.scene.path, e.result.reason, e.attempt)

    with bar:
        state["task"] = bar.add_task("planning", total=len(scenes))
        try:
            report = run_batch(scenes, out, options, workers=args.workers, ray=address is not None,
                               ray_address=address or None, retries=args.retries, kill_after=kill_after,
                               force=args.force, redo_incomplete=args.redo_incomplete, on_event=on_event)
        except KeyboardInterrupt:
            ui.info(f"interrupted: the finished scenes are in {out} (run again to resume)")
            return 130
    if not ui.quiet:
        _print_report(report, ui, out)
    return 0 if report.complete else 2


def _print_report(report: BatchReport, ui, out: Path) -> None:
    from rich.table import Table
    c = report.counts()
    bad = [r for r in report.results if not r.complete]
    if bad:
        t = Table(title=f"{len(bad)} of {c['scenes']} scenes without a complete plan")
        for col in ("scene", "status", "reason"):
            t.add_column(col)
        for r in bad[:50]:
            t.add_row(r.scene, r.status.value, r.reason)
        if len(bad) > 50:
            t.add_row("...", "", f"{len(bad) - 50} more in summary.csv")
        ui.err.print(t)
    warned = sum(bool(r.warnings) for r in report.results)
    if warned:
        ui.err.print(f"{warned} scene(s) logged warnings: see 'warnings' in {out / 'summary.json'} "
                     "(sp -v batch prints them)")
    parts = [f"{c['complete']} complete"]
    for s in ("incomplete", "timeout", "crashed", "error", "pending"):
        if c[s]:
            parts.append(f"{c[s]} {s}")
    ui.err.print(f"{c['scenes']} scenes: {', '.join(parts)}"
                 + (f" ({c['resumed']} from an earlier run)" if c["resumed"] else "")
                 + f"; {report.seconds:.1f} s, {report.workers} "
                 + ("Ray tasks in flight" if report.backend == "ray" else "workers")
                 + f"; wrote {out / 'summary.csv'}")
