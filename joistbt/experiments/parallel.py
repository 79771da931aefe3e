"""Run one function over many independent tasks: in this process, in worker processes, or on Ray.

Sweeps (random worlds, scene grids) are embarrassingly parallel. ``run_tasks``
keeps results in task order, turns an exception inside a task into a
``TaskError`` value (one bad world must not end a study of hundreds) and
advances a progress bar as results come back. Ray is optional (``joistbt[ray]``): it is
imported only when an address is given, and its absence, an unreachable head or a refused
token is a one-line error, not a crash.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import socket
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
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

    ``fn`` must be a module-level function and tasks picklable when ``workers > 1`` or on
    Ray, whose nodes need joistbt installed. A task that raises yields a ``TaskError`` in
    its place; results are in task order however they were run.
    """
    tasks = list(tasks)
    if ray_address:
        connect_ray(ray_address)  # before the progress bar: a bad address is one line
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


RAY_MISSING = ("--ray-address {address} needs the optional 'ray' package, which is not "
               "installed (pip install 'joistbt[ray]'); without it, use --workers N to run on "
               "this machine")


def _host_port(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a head address (``host:port`` or ``ray://host:port``); None for
    ``auto`` and ``local``, which Ray resolves itself."""
    if address in ("auto", "local"):
        return None
    bare = address.removeprefix("ray://")
    host, sep, port = bare.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise JoistbtError(f"--ray-address {address} is not HOST:PORT, ray://HOST:PORT, auto or "
                           "local (the head prints its address when `ray start --head` starts)")
    return host.strip("[]"), int(port)


def _ray_module(address: str) -> Any:
    """The ``ray`` module, or the one-line error that says how to install it."""
    try:
        import ray
    except ImportError:
        raise JoistbtError(RAY_MISSING.format(address=address)) from None
    return ray


def connect_ray(address: str) -> None:
    """Connect this process to the Ray cluster at ``address`` (once; later calls reuse it).

    A missing ``ray`` package, a head nobody listens on, a missing or wrong token or a Ray
    version the cluster does not run become one-line ``JoistbtError`` messages.
    """
    ray = _ray_module(address)
    if ray.is_initialized():
        return
    hp = _host_port(address)
    if hp is not None:
        try:  # Ray retries an unreachable head for a long time; a refused port is known now
            socket.create_connection(hp, timeout=5.0).close()
        except OSError as exc:
            raise JoistbtError(f"cannot reach a Ray cluster at {address} "
                               f"({exc.strerror or exc}): start one with `ray start --head` "
                               "(docs/experiments.md) or check the address and port") from None
    try:
        with _quiet_ray():
            ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
    except Exception as exc:  # Ray's own errors: authentication, versions, a lost head
        raise JoistbtError(f"could not connect to the Ray cluster at {address}: "
                           f"{_ray_reason(exc)}") from None


def _ray_reason(exc: BaseException) -> str:
    """Ray's own reason for a refused connection, on one line: the innermost cause, and of a
    message that embeds a traceback (Ray's GCS errors do), only its last line."""
    while exc.__cause__ is not None:
        exc = exc.__cause__
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if any("Traceback (most recent call last)" in line for line in lines):
        lines = lines[-1:]
    return " ".join(" ".join(lines).split()) or type(exc).__name__


@contextlib.contextmanager
def _quiet_ray() -> Iterator[None]:
    """Around ``ray.init``: Ray's log lines, its C++ core's included, off (a refusal becomes
    our one line, which carries Ray's message), and this process's SIGTERM handler kept
    (``ray.init`` installs its own, which would turn a SIGTERM into a silent exit instead
    of the orderly stop of ``joistbt.signals``)."""
    main = threading.current_thread() is threading.main_thread()
    sigterm = signal.getsignal(signal.SIGTERM) if main else None
    logging.getLogger("ray").setLevel(logging.ERROR)
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        if main and sigterm is not None:
            signal.signal(signal.SIGTERM, sigterm)


def _ray_task(fn: Callable[[Any], Any], task: Any) -> Any:
    _init_worker()
    return _guarded(fn, task)


def _run_ray(fn: Callable[[Any], Any], tasks: list[Any], results: list[Any], address: str,
             bar: Progress | None) -> None:
    ray = _ray_module(address)  # connected by run_tasks
    remote = ray.remote(_ray_task)
    refs = {remote.remote(fn, t): i for i, t in enumerate(tasks)}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            i = refs[ref]
            try:
                results[i] = ray.get(ref)
            except Exception as exc:  # a node lost, a task killed: still one failed task
                results[i] = TaskError(type(exc).__name__, " ".join(str(exc).split()))
            if bar:
                bar.advance(failed=isinstance(results[i], TaskError))
