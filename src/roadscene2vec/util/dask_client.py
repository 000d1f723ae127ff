"""Connecting to a Dask scheduler (``--scheduler ADDR`` of ``rs2v generate``).

``rs2v extract`` (``ingest.pipeline``) and ``rs2v experiment`` (``experiment.backends``) open
their clients the same way, with the same timeout and message.
"""

from __future__ import annotations

from typing import Any

from roadscene2vec.errors import ConfigError, require_module

#: The help text of every ``--scheduler`` option.
SCHEDULER_HELP = ("Dask scheduler address tcp://host:port: the work goes to the cluster's workers "
                  "(paths must be the same on them; docs/cluster.md).")


def connect_scheduler(address: str, *, timeout_s: float = 10.0) -> Any:
    """A ``dask.distributed.Client`` connected to ``address``.

    Raises:
        MissingExtraError: The ``dask`` extra is not installed.
        ConfigError: The scheduler cannot be reached within ``timeout_s``.
    """
    distributed = require_module("dask.distributed", "dask")
    try:
        return distributed.Client(address, timeout=f"{timeout_s:g}s")
    except OSError as exc:
        raise ConfigError(
            f"--scheduler {address}: cannot reach the Dask scheduler ({exc}); start one with `dask scheduler` "
            "(and `dask worker <address> --nthreads 1`) or drop --scheduler"
        ) from exc
