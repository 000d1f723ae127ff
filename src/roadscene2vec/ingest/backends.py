"""Where the per-clip work runs: in this process, in a process pool, or on a Dask cluster."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from roadscene2vec.errors import ConfigError, require_module
from roadscene2vec.ingest.options import ExtractOptions


class _Done:
    """A finished "future" of the in-process backend (computed when its result is asked)."""

    def __init__(self, fn, args, kwargs) -> None:
        self._call = (fn, args, kwargs)

    def result(self):
        fn, args, kwargs = self._call
        return fn(*args, **kwargs)

    def cancel(self) -> bool:
        return True


class Backend:
    """Context manager yielding ``submit(fn, *args, **kwargs) -> future`` with a ``window``.

    In this process (``workers == 1``), a spawn process pool, or Dask (``client`` or
    ``options.scheduler``). ``window`` is how many folders may be in flight at once.
    """

    def __init__(self, options: ExtractOptions, client: Any) -> None:
        self.options, self.client = options, client
        self._close: Callable[[bool], Any] | None = None

    def __enter__(self):
        if self.client is not None or self.options.scheduler:
            return self._dask()
        if self.options.workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn: the parent may run threads (progress bars), which fork would copy mid-state.
            from roadscene2vec.util.heap import keep_memory_in_worker

            pool = ProcessPoolExecutor(self.options.workers, mp_context=multiprocessing.get_context("spawn"),
                                       initializer=keep_memory_in_worker)  # fmt: skip
            self._close = lambda failed: pool.shutdown(wait=not failed, cancel_futures=True)
            return _Submit(pool.submit, 4 * self.options.workers)
        return _Submit(lambda fn, *a, **k: _Done(fn, a, k), 1)

    def _dask(self):
        distributed = require_module("dask.distributed", "dask")
        client = self.client
        if client is None:
            try:
                client = distributed.Client(self.options.scheduler, timeout="10s")
            except OSError as exc:
                raise ConfigError(
                    f"--scheduler {self.options.scheduler}: cannot reach the Dask scheduler ({exc}); "
                    "start one with `dask scheduler` (and `dask worker <address>`) or drop --scheduler"
                ) from exc
            self._close = lambda failed: client.close()
        threads = sum(client.nthreads().values()) or 1
        return _Submit(lambda fn, *a, **k: client.submit(fn, *a, pure=False, **k), 4 * threads)

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self._close is not None:
            self._close(exc_type is not None)


class _Submit:
    def __init__(self, fn, window: int) -> None:
        self._fn, self.window = fn, window

    def __call__(self, fn, *args, **kwargs):
        return self._fn(fn, *args, **kwargs)
