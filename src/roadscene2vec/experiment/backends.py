"""Where runs execute: this process, local worker processes (spawn), or a Dask cluster.

The parallelism is across runs, never inside one: each run is one training (or one transfer
evaluation) in one process. Local workers get ``max(1, cores // workers)`` torch threads each;
on Dask, each worker process gets its host's cores divided by the number of worker processes
there, and runs one run at a time (seeds and thread counts are process-wide). The scheduler
option works like ``rs2v extract --scheduler``: the output folder must be reachable at the same
path on every Dask worker.
"""

from __future__ import annotations

import os
import threading
import time
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from roadscene2vec.errors import ConfigError, require_module
from roadscene2vec.experiment.execute import execute, init_worker


def available_cores() -> int:
    """CPU cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class Backend:
    """``submit(spec) -> future`` and ``wait_any(futures) -> done futures``, with a window of runs in flight.

    Attributes:
        window: How many runs to keep submitted at once.
        threads: Torch threads per run (``None``: the training config's, or per Dask host).
        procs_by_host: Dask worker processes per host address (for the threads of each).
        description: For messages (``"this process"``, ``"2 local workers"``, ``"Dask at ..."``).
    """

    def __init__(self, submit: Callable[[dict[str, Any]], Any], wait_any: Callable[[list], list], *, window: int,
                 threads: int | None, description: str, close: Callable[[bool], None] = lambda failed: None,
                 procs_by_host: dict[str, int] | None = None) -> None:
        self.submit, self.wait_any, self.window = submit, wait_any, window
        self.threads, self.description, self.close = threads, description, close
        self.procs_by_host = procs_by_host or {}


def _inline(spec: dict[str, Any]) -> Future:
    future: Future = Future()
    future.set_result(execute(spec))
    return future


#: Set (by the runner's SIGTERM handler) to stop waiting for local runs.
STOP = threading.Event()


def _wait_local(futures: list) -> list:
    # Poll rather than block, and stop here, between pool calls: an exception raised by a signal
    # handler inside ProcessPoolExecutor.submit would leave its lock held and hang the shutdown.
    while True:
        done, _ = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
        if STOP.is_set():
            raise KeyboardInterrupt("SIGTERM")
        if done:
            return list(done)


def open_backend(workers: int = 1, scheduler: str | None = None) -> Backend:
    """The backend for ``--workers`` / ``--scheduler``; call ``close(failed)`` when done.

    Raises:
        ConfigError: ``workers`` < 1, or the Dask scheduler cannot be reached.
        MissingExtraError: ``scheduler`` without the ``dask`` extra installed.
    """
    if workers < 1:
        raise ConfigError(f"--workers: expected >= 1, found {workers}")
    if scheduler:
        return _dask(scheduler)
    if workers == 1:
        return Backend(_inline, _wait_local, window=1, threads=None, description="this process")
    import multiprocessing

    threads = max(1, available_cores() // workers)
    # spawn: the parent runs threads (progress bar), which fork would copy mid-state.
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=init_worker, initargs=(threads,))
    return Backend(lambda spec: pool.submit(execute, spec), _wait_local, window=workers, threads=threads,
                   description=f"{workers} local worker processes, {threads} torch thread(s) each",
                   close=lambda failed: _close_pool(pool, failed))


#: After a failure or an interrupt, how long workers get to end on SIGTERM before they are killed [s].
TERMINATE_GRACE_S = 3.0


def _close_pool(pool: ProcessPoolExecutor, failed: bool) -> None:
    """Shut the pool down; after a failure or an interrupt, end the runs in progress too.

    ``shutdown(cancel_futures=True)`` drops only the runs not started yet, and the interpreter's
    exit would then wait for the running ones (minutes of training each). Their partial output
    is never used: a run's result is written last and atomically, so a rerun repeats it.

    SIGTERM first, then SIGKILL for a worker still alive after :data:`TERMINATE_GRACE_S`: while
    Lightning trains, its own SIGTERM handler only asks the run to stop after the current batch,
    and the worker then goes on to the runs already handed to it (seen in CI: the experiment
    process waited more than a minute for its workers after `kill`).
    """
    if failed:
        # ProcessPoolExecutor has no public way to stop running workers before Python 3.14.
        running = [p for p in list(getattr(pool, "_processes", {}).values()) if p.is_alive()]
        for process in running:
            process.terminate()
        deadline = time.monotonic() + TERMINATE_GRACE_S
        for process in running:
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
    pool.shutdown(wait=not failed, cancel_futures=True)


def _dask(scheduler: str) -> Backend:
    distributed = require_module("dask.distributed", "dask")
    try:
        client = distributed.Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ConfigError(
            f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc}); start one with `dask scheduler` "
            "(and `dask worker <address> --nthreads 1`) or drop --scheduler"
        ) from exc
    workers = client.scheduler_info().get("workers", {})
    procs: dict[str, int] = {}
    for info in workers.values():
        host = str(info.get("host", ""))
        procs[host] = procs.get(host, 0) + 1
    slots = max(1, len(workers))

    def wait_any(futures: list) -> list:
        done, _ = distributed.wait(futures, return_when="FIRST_COMPLETED")
        return list(done)

    def submit(spec: dict[str, Any]):
        return client.submit(execute, {**spec, "procs_by_host": procs}, pure=False, key=f"rs2v-{spec['run_id']}-{uuid.uuid4().hex[:8]}")

    return Backend(submit, wait_any, window=2 * slots, threads=None, procs_by_host=procs,
                   description=f"Dask at {scheduler} ({len(workers)} worker processes)",
                   close=lambda failed: client.close())
