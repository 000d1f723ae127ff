"""Connect to a CARLA server, failing fast and saying what to start when there is none.

The CARLA client library does not notice a missing server until its first call times out
(``RuntimeError: time-out of 5000ms while waiting for the simulator``), so :func:`connect` first
probes the port with a plain TCP connection (refused at once when nothing listens), then asks
the server for its world within the timeout.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass
from typing import Any

from roadscene2vec.errors import SimulationError, require_module

#: The client version this package is written against (the ``carla`` wheel of the extra).
CARLA_VERSION = "0.9.16"


def start_hint(host: str, port: int) -> str:
    """What to start, for error messages."""
    return (
        f"start CarlaUE4.sh ({CARLA_VERSION}) on {host}, e.g. `./CarlaUE4.sh -RenderOffScreen "
        f"-carla-rpc-port={port}`, or pass --host/--port of a running server"
    )


def no_server_error(host: str, port: int, detail: str) -> SimulationError:
    """The error raised whenever no CARLA server answers at ``host:port``."""
    return SimulationError(f"no CARLA server at {host}:{port} ({detail}) — {start_hint(host, port)}")


def probe(host: str, port: int, timeout_s: float) -> None:
    """Raise :class:`SimulationError` unless something accepts TCP connections at ``host:port``."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:  # refused, unreachable, unknown host, timed out
        raise no_server_error(host, port, f"{type(exc).__name__}: {exc}") from exc


@dataclass(frozen=True, slots=True, eq=False)
class Connection:
    """A connected client and its world.

    Attributes:
        client: ``carla.Client``.
        world: ``carla.World`` at the time of connecting.
        server_version: Version reported by the server.
        client_version: Version of the installed client library.
    """

    client: Any
    world: Any
    server_version: str
    client_version: str


def open_world(client: Any, host: str, port: int) -> Any:
    """``client.get_world()``, turning CARLA's time-out into a :class:`SimulationError`."""
    try:
        return client.get_world()
    except RuntimeError as exc:  # carla raises RuntimeError("time-out of ...ms while waiting ...")
        raise no_server_error(host, port, str(exc).strip() or "no answer") from exc


def connect(host: str, port: int, *, timeout_s: float = 5.0, tcp_probe: bool = True) -> Connection:
    """Connect to the CARLA server at ``host:port``.

    Args:
        host: Server host.
        port: Server RPC port (2000 by default for ``CarlaUE4.sh``).
        timeout_s: Timeout of the probe and of the client's calls [s].
        tcp_probe: Probe the port with a plain TCP connection first (fails in milliseconds when
            nothing listens); without it the client library waits for its whole timeout.

    Returns:
        The connection.

    Raises:
        MissingExtraError: The ``carla`` package is not installed (extra ``carla``).
        SimulationError: No server answered, naming ``host:port`` and what to start.
    """
    carla = require_module("carla", "carla")
    if tcp_probe:
        probe(host, port, timeout_s)
    try:
        client = carla.Client(host, int(port))
        client.set_timeout(float(timeout_s))
    except RuntimeError as exc:
        raise no_server_error(host, port, str(exc)) from exc
    world = open_world(client, host, port)
    client_version = str(client.get_client_version())
    try:
        server_version = str(client.get_server_version())
    except RuntimeError as exc:
        raise no_server_error(host, port, str(exc)) from exc
    return Connection(
        client=client, world=world, server_version=server_version, client_version=client_version
    )


def version_warning(connection: Connection) -> str | None:
    """A warning when client and server versions differ (CARLA requires them to match)."""
    server, client = connection.server_version, connection.client_version
    if server.split("-")[0] != client.split("-")[0]:
        return (
            f"CARLA server {server} and client {client} differ; use a {client} server "
            f"(or install the carla=={server} client)"
        )
    return None
