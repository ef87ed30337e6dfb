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
  plan was checked by :func:`sp.check.check` before it was first written (``check=True``) and its
  file is written atomically, so it is not re-checked (that costs about as much as planning; run
  ``sp check`` for that). Incomplete plans are results too and are kept (``redo_incomplete``
  re-plans them); failed scenes have no plan and always run again. ``force`` re-plans everything.

The modules: :mod:`sp.batch.jobs` (the job model, one job's work, the resume record),
:mod:`sp.batch.scenes` (scene expansion, names, keys), :mod:`sp.batch.pool` (the child processes
and the local pool), :mod:`sp.batch.ray_backend` (Ray), :mod:`sp.batch.tables` (the summary);
this package re-exports their public names and runs the batch (:func:`run_batch`). The command
line (``sp batch``: its arguments, progress and tables) belongs to the CLI package.

Exit status of ``sp batch``: 0 when every scene's plan is complete, 2 when some are not (incomplete,
timeout, crashed, error), 1 for bad arguments.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path
from typing import Callable, Sequence

from ..errors import SpError
from ..query import DEFAULT_PLAN_TIME_LIMIT
from .jobs import BatchReport, Event, Job, PlanOptions, Scene, SceneResult, Status, plan_scene, resumable
from .pool import LocalPool, attempt, cores, warm_up
from .ray_backend import RayBackend
from .scenes import expand_scenes, scene_files, scene_key
from .tables import write_summary

__all__ = ["Status", "PlanOptions", "Scene", "Job", "SceneResult", "Event", "BatchReport",
           "expand_scenes", "scene_key", "scene_files", "attempt", "plan_scene", "run_batch",
           "write_summary", "warm_up", "default_kill_after"]

log = logging.getLogger("sp")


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
        prev = None if force else resumable(plans / f"{s.name}.plan.json", s, key)
        if prev is not None and not (redo_incomplete and not prev.complete):
            results[i] = prev
            emit(Event("resumed", s, result=prev))
            continue
        jobs.append((i, Job(s.path, s.name, key, options, kill_after or None)))

    if jobs:
        if ray:
            backend = RayBackend(ray_address, workers, retries)
        else:
            backend = LocalPool(workers or cores(), emit)
    else:
        backend = None
    backend_name = "ray" if ray else "local"
    n_workers = backend.workers if backend else (workers or cores())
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
