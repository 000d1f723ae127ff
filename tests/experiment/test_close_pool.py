"""After an interrupt the experiment's worker pool ends its workers, even one that outlives SIGTERM
(Lightning's handler only asks a run to stop after its current batch)."""

from __future__ import annotations

import multiprocessing
import signal
import time
from concurrent.futures import ProcessPoolExecutor

from roadscene2vec.experiment import backends


def _ignore_sigterm() -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_a_worker_that_outlives_sigterm_is_killed_after_the_grace_period(monkeypatch):
    monkeypatch.setattr(backends, "TERMINATE_GRACE_S", 0.5)
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_sigterm)
    future = pool.submit(_sleep, 60.0)
    deadline = time.monotonic() + 60
    while not pool._processes and time.monotonic() < deadline:  # the worker starts on the first submit
        time.sleep(0.05)
    (worker,) = list(pool._processes.values())
    time.sleep(1.0)  # the worker runs the task, SIGTERM ignored
    started = time.monotonic()
    backends._close_pool(pool, failed=True)
    # The pool's own thread reaps the worker too, so wait for its exit code rather than join it.
    while worker.exitcode is None and time.monotonic() - started < 10:
        time.sleep(0.05)
    assert worker.exitcode == -signal.SIGKILL  # SIGTERM was ignored: killed after the grace period
    assert time.monotonic() - started < 10
    assert future.done()
