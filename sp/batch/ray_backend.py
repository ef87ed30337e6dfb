"""The Ray backend of a batch: each scene attempt is a Ray task (:func:`sp.batch.pool.attempt` in the
Ray worker), its files shipped with it. Ray is imported only here, when a :class:`RayBackend` is
made. See :mod:`sp.batch`.
"""

from __future__ import annotations

import dataclasses
import logging
import re

from ..errors import SpError
from .jobs import Job, Scene, SceneResult, Status
from .pool import attempt, context
from .scenes import ship_scene

__all__ = ["RayBackend"]


class RayBackend:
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
        files, entry = ship_scene(job.scene)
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
    context(_RAY_PRELOAD)
    return attempt(job)
