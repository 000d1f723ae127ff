"""Recorder settings: defaults follow the original, errors name field, expected and found."""

from __future__ import annotations

import json

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.sources.carla.settings import (
    ORIGINAL_WEATHER_PRESETS,
    CameraSettings,
    RecorderSettings,
    TrafficSettings,
)


def test_defaults_follow_the_original_recorder():
    s = RecorderSettings()
    assert (s.town, s.fps_hz, s.max_ticks) == ("Town04", 20.0, 200)
    assert len(ORIGINAL_WEATHER_PRESETS) == 14
    assert s.traffic.speed_difference_pct == (-20.0, 30.0) and s.traffic.following_distance_m == (0.5, 50.0)
    assert (s.camera.width_px, s.camera.height_px, s.camera.gamma) == (1280, 720, 2.2)
    assert s.address == "127.0.0.1:2000"
    json.dumps(s.to_dict(), allow_nan=False)


def test_weather_presets_exist_in_the_carla_library():
    carla = pytest.importorskip("carla")
    for name in ORIGINAL_WEATHER_PRESETS:
        assert hasattr(carla.WeatherParameters, name)


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (
            lambda: RecorderSettings(port=0),
            r"RecorderSettings.port: expected an integer in \[1, 65535\], found 0",
        ),
        (lambda: RecorderSettings(clips=True), r"RecorderSettings.clips: expected an integer"),
        (
            lambda: RecorderSettings(weather_presets=("Sunny",)),
            r"weather_presets: expected names among .* found \['Sunny'\]",
        ),
        (
            lambda: RecorderSettings(lane_change_after_s=12.0),
            r"lane_change_after_s: expected less than max_seconds",
        ),
        (
            lambda: TrafficSettings(speed_difference_pct=(30, -20)),
            r"speed_difference_pct: expected -100.0 <= min <= max",
        ),
        (
            lambda: TrafficSettings(ignore_lights_pct=150),
            r"ignore_lights_pct: expected a number in \[0.0, 100.0\], found 150",
        ),
        (
            lambda: CameraSettings(fov_deg=0),
            r"CameraSettings.fov_deg: expected a number in \[1.0, 179.0\], found 0",
        ),
    ],
)
def test_bad_values_are_named(make, pattern):
    with pytest.raises(ConfigError, match=pattern):
        make()
