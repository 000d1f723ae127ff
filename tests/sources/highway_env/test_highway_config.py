"""HighwayEnvConfig validation: errors name the field, what was expected and what was found."""

from __future__ import annotations

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.sources.highway_env import HighwayEnvConfig


def test_defaults_are_valid_and_json_friendly():
    cfg = HighwayEnvConfig()
    assert cfg.to_dict()["lane_change_window_s"] == [2.0, 5.0]


def test_risk_options():
    from roadscene2vec.sources.highway_env.config import forced_risk

    assert forced_risk({}) is None and forced_risk({"risky": False}) is False
    assert forced_risk({"severity": 0}) is False and forced_risk({"severity": 3}) is True
    with pytest.raises(ConfigError, match=r"options.risky: expected true or false, found 'yes'"):
        forced_risk({"risky": "yes"})


def test_options_override_fields_and_lists_become_ranges():
    cfg = HighwayEnvConfig().with_options(
        {"vehicles_count": 5, "safe_ego_speed_mps": [20, 21], "risky": True}
    )
    assert cfg.vehicles_count == 5 and cfg.safe_ego_speed_mps == (20.0, 21.0)


@pytest.mark.parametrize(
    ("options", "pattern"),
    [
        ({"lanes_count": 1}, r"lanes_count: expected an integer in \[2, 8\], found 1"),
        ({"lanes_count": 2.5}, r"lanes_count: expected an integer"),
        ({"truck_share": -0.1}, r"truck_share: expected a number in \[0.0, 1.0\], found -0.1"),
        ({"safe_ego_speed_mps": [30, 20]}, r"safe_ego_speed_mps: expected 0.0 <= min <= max <= 40.0, found"),
        ({"safe_ego_speed_mps": 25}, r"safe_ego_speed_mps: expected a pair"),
        ({"vehicle_count": 3}, r"unknown \['vehicle_count'\]; expected some of"),
    ],
)
def test_bad_values_are_named(options, pattern):
    with pytest.raises(ConfigError, match=pattern):
        HighwayEnvConfig().with_options(options)
