"""The local process pool of a batch: one child process per scene attempt (:func:`attempt`: a hard
wall-clock limit, a crash costs one attempt of one scene), children from a ``forkserver`` that has
imported the planning modules once (:func:`context`, :func:`warm_up`), and :class:`LocalPool`, a
thread pool whose threads each supervise one child at a time. See :mod:`sp.batch`.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from concurrent import futures
from typing import Callable, Sequence

from .jobs import Event, Job, Scene, SceneResult, Status, plan_scene

__all__ = ["attempt", "context", "warm_up", "LocalPool", "cores"]

#: Modules the forkserver imports once, so that a child starts with them loaded.
_PRELOAD = ["numpy", "manifold3d", "fcl", "trimesh", "scipy.spatial", "scipy.sparse", "networkx",
            "sp.batch", "sp.search", "sp.plan", "sp.world", "sp.mesh", "sp.heuristics",
            "sp.formats.kr", "sp.formats.iges", "sp.formats.meshdir", "planners.straight"]


_ctx_lock = threading.Lock()
_ctx = None


def context(extra_preload: Sequence[str] = ()):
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
    ctx = context()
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
    ctx = context()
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


# ------------------------------------------------------------------------------------ the backend


class LocalPool:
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


def cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)
