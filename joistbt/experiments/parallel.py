"""Run one function over many independent tasks: in this process, in worker processes, or on Ray.

Sweeps (random worlds, scene grids) are embarrassingly parallel. ``run_tasks``
keeps results in task order, turns an exception inside a task into a
``TaskError`` value (one bad world must not end a study of hundreds) and
advances a progress bar as results come back. Ray is optional: it is imported
only when an address is given, and its absence is a clear error, not a crash.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from joistbt.errors import JoistbtError
from joistbt.experiments.progress import Progress


@dataclass(frozen=True)
class TaskError:
    """What a task raised instead of returning: the exception's type, message and last frame."""

    kind: str
    message: str
    where: str = ""

    def __str__(self) -> str:
        return f"{self.kind}: {self.message}" + (f" ({self.where})" if self.where else "")


def _guarded(fn: Callable[[Any], Any], task: Any) -> Any:
    try:
        return fn(task)
    except Exception as exc:  # a task's failure is data for the study, not the end of it
        tb = traceback.extract_tb(exc.__traceback__)
        where = f"{tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno}" if tb else ""
        return TaskError(type(exc).__name__, str(exc), where)


def _init_worker() -> None:
    # Each worker gets one core's worth of work; OpenCV's own threads would oversubscribe.
    import cv2

    cv2.setNumThreads(1)


def run_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int = 1,
              label: str = "tasks", ray_address: str | None = None,
              progress: bool = True) -> list[Any]:
    """``[fn(t) for t in tasks]`` with ``workers`` processes (or Ray at ``ray_address``).

    ``fn`` must be a module-level function and tasks picklable when ``workers > 1``.
    A task that raises yields a ``TaskError`` in its place.
    """
    tasks = list(tasks)
    results: list[Any] = [None] * len(tasks)
    bar = Progress(label, len(tasks)) if progress else None
    try:
        if ray_address:
            _run_ray(fn, tasks, results, ray_address, bar)
        elif workers <= 1 or len(tasks) <= 1:
            for i, task in enumerate(tasks):
                results[i] = _guarded(fn, task)
                if bar:
                    bar.advance(failed=isinstance(results[i], TaskError))
        else:
            _run_pool(fn, tasks, results, workers, bar)
    finally:
        if bar:
            bar.close()
    return results


def _run_pool(fn: Callable[[Any], Any], tasks: list[Any], results: list[Any], workers: int,
              bar: Progress | None) -> None:
    # spawn: a fresh interpreter per worker, so no OpenCV thread pool or physics client is
    # inherited half-initialised from the parent (fork is unsafe with both).
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx,
                                initializer=_init_worker) as pool:
        futures = {pool.submit(_guarded, fn, t): i for i, t in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except cf.process.BrokenProcessPool as exc:
                results[i] = TaskError("WorkerDied", str(exc) or "a worker process died")
            if bar:
                bar.advance(failed=isinstance(results[i], TaskError))


def ray_available() -> bool:
    """True when the optional ``ray`` package can be imported."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _run_ray(fn: Callable[[Any], Any], tasks: list[Any], results: list[Any], address: str,
             bar: Progress | None) -> None:
    try:
        import ray
    except ImportError:
        raise JoistbtError(f"--ray-address {address} needs the optional 'ray' package, which is "
                           "not installed (pip install 'ray[default]'); without it, use "
                           "--workers N to run on this machine") from None
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(_guarded)
    refs = {remote.remote(fn, t): i for i, t in enumerate(tasks)}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            i = refs[ref]
            try:
                results[i] = ray.get(ref)
            except Exception as exc:  # a node lost, a task killed: still one failed task
                results[i] = TaskError(type(exc).__name__, str(exc))
            if bar:
                bar.advance(failed=isinstance(results[i], TaskError))
