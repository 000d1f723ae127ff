"""The recorder's loop end to end against a fake ``carla`` module (see carla_fake_module).

This exercises the recorder's plumbing (spawning, sensors, ticks, stopping, writing, cleanup),
not CARLA itself: the live-server path stays untested.
"""

from __future__ import annotations

import json
import socket
import sys

import pytest
from carla_fake_module import Server, make_module

from roadscene2vec.sources.carla.recorder import CarlaRecorder
from roadscene2vec.sources.carla.settings import CameraSettings, RecorderSettings
from roadscene2vec.sources.original import read_clip


@pytest.fixture
def listener():
    """Something listening on a local port, so the recorder's TCP probe succeeds."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        yield s.getsockname()[1]


def record(monkeypatch, tmp_path, port, server, **overrides):
    monkeypatch.setitem(sys.modules, "carla", make_module(server))
    base = {
        "port": port,
        "timeout_s": 1.0,
        "npcs": 5,
        "pedestrians": 2,
        "seed": 3,
        "warmup_s": 0.2,
        "camera": CameraSettings(width_px=32, height_px=18),
    }
    settings = RecorderSettings(**{**base, **overrides})
    messages = []
    paths = CarlaRecorder(settings, tmp_path, notify=messages.append).run()
    return paths, messages


def test_records_a_lane_change_and_cleans_up(monkeypatch, tmp_path, listener):
    server = Server()
    (path,), messages = record(monkeypatch, tmp_path, listener, server)
    clip = read_clip(path)
    assert path.name == "0_lanechange"
    scenario = json.loads((path / "rs2v" / "scenario.json").read_text())
    lc = scenario["lane_change"]
    assert scenario["stop_reason"] == "lane_change_done" and lc["completed_frame"] is not None
    assert (
        clip.frames[-1].ego.lane_index
        == lc["to_lane"]
        == lc["from_lane"] + (-1 if lc["direction"] == "left" else 1)
    )
    assert clip.labels.collision is False and clip.metadata["lane_change_direction"] == lc["direction"]
    assert clip.metadata["cloudiness"] == 1.0 and clip.frame_period_s == pytest.approx(0.05)
    assert len(clip.image_paths) == clip.num_frames
    # The TM was asked for the change the recorder recorded (True = right), exactly once.
    forced = [args for name, args in server.tm.calls if name == "force_lane_change"]
    assert len(forced) == 1 and forced[0][1] == (lc["direction"] == "right")
    # Blinkers of the ego show the lane change while it is under way.
    during = [
        f for f in clip.frames if f.ego_invading_lane is not None and f.ego.lane_index == lc["from_lane"]
    ]
    assert during and all(getattr(f.ego.signals, f"{lc['direction']}_blinker") for f in during[1:])
    # Everything spawned is gone and synchronous mode is switched off again.
    assert not [a for a in server.actors.values() if not getattr(a, "destroyed", False)]
    assert server.applied_settings[0] == (True, 0.05) and server.applied_settings[-1] == (False, None)
    assert any("clip 1/1" in m for m in messages)


def test_collision_stops_the_clip_and_is_labelled(monkeypatch, tmp_path, listener):
    server = Server(abreast=True)
    (path,), _ = record(monkeypatch, tmp_path, listener, server, camera=CameraSettings(enabled=False))
    clip = read_clip(path)
    scenario = json.loads((path / "rs2v" / "scenario.json").read_text())
    assert scenario["stop_reason"] == "collision"
    assert clip.labels.collision is True and clip.labels.collision_frame == clip.frames[-1].frame_index
    assert clip.labels.risk_mean == 5.0
    other = scenario["collisions"][0]["other_actor_id"]
    assert other in {a.actor_id for a in clip.frames[-1].actors}
    assert clip.image_paths == {}


def test_clip_numbers_continue_after_existing_folders(monkeypatch, tmp_path, listener):
    (tmp_path / "41_lanechange").mkdir()
    (path,), _ = record(monkeypatch, tmp_path, listener, Server(), camera=CameraSettings(enabled=False))
    assert path.name == "42_lanechange"
