"""No CARLA server: connecting fails fast with a message naming host:port and what to start."""

from __future__ import annotations

import socket
import sys
import time

import pytest
from typer.testing import CliRunner

from roadscene2vec.errors import MissingExtraError, SimulationError
from roadscene2vec.sources.carla.client import connect, open_world


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_refused_port_fails_at_once_with_the_fix():
    port = free_port()
    start = time.monotonic()
    with pytest.raises(SimulationError) as info:
        connect("127.0.0.1", port, timeout_s=1.0)
    assert time.monotonic() - start < 3.0
    message = str(info.value)
    assert f"no CARLA server at 127.0.0.1:{port}" in message
    assert "CarlaUE4.sh (0.9.16)" in message


def test_carla_client_time_out_becomes_a_simulation_error():
    pytest.importorskip("carla")
    port = free_port()
    start = time.monotonic()
    with pytest.raises(
        SimulationError, match=rf"no CARLA server at 127\.0\.0\.1:{port} .*time-out.*CarlaUE4\.sh"
    ):
        connect("127.0.0.1", port, timeout_s=1.0, tcp_probe=False)  # the client library's own time-out
    assert time.monotonic() - start < 5.0


def test_runtime_error_of_get_world_is_translated():
    class Client:
        def get_world(self):
            raise RuntimeError("time-out of 1000ms while waiting for the simulator")

    with pytest.raises(SimulationError, match=r"no CARLA server at h:1 \(time-out of 1000ms"):
        open_world(Client(), "h", 1)


def test_missing_carla_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "carla", None)  # makes `import carla` raise ImportError
    with pytest.raises(MissingExtraError, match=r"roadscene2vec\[carla\]"):
        connect("127.0.0.1", free_port(), timeout_s=1.0)


def test_cli_reports_the_missing_server(tmp_path):
    from roadscene2vec.cli.main import app

    port = free_port()
    result = CliRunner().invoke(
        app,
        [
            "record-carla",
            "--out",
            str(tmp_path / "out"),
            "--port",
            str(port),
            "--timeout-s",
            "1",
            "--clips",
            "1",
        ],
    )
    assert result.exit_code == 2
    assert f"127.0.0.1:{port}" in result.output and "CarlaUE4.sh" in result.output
    assert not (tmp_path / "out").exists()


def test_cli_rejects_bad_settings(tmp_path):
    from roadscene2vec.cli.main import app

    result = CliRunner().invoke(app, ["record-carla", "--out", str(tmp_path), "--npcs", "0"])
    assert (
        result.exit_code == 2
        and "RecorderSettings.npcs: expected an integer in [1, 500], found 0" in result.output
    )
