"""GenerateConfig validation, image sizes, resumable fields and the simulator registry."""

from __future__ import annotations

from pathlib import Path

import pytest

from roadscene2vec.errors import ConfigError, MissingExtraError
from roadscene2vec.generate import GenerateConfig, parse_image_size
from roadscene2vec.generate.registry import (
    create_simulator,
    register_simulator,
    simulator_class,
    simulator_names,
)


def test_parse_image_size():
    assert parse_image_size("640x360") == (640, 360)
    assert parse_image_size(" 32X18 ") == (32, 18)
    for bad in ("640", "0x10", "ax3", "640x360x3"):
        with pytest.raises(ConfigError, match="image_size"):
            parse_image_size(bad)


@pytest.mark.parametrize(
    ("field", "value"),
    [("clips", -1), ("workers", 0), ("seed", -3), ("fps_hz", 0.0), ("duration_s", float("inf")),
     ("risky_share", 1.5), ("severity_weights", (0, 0, 0)), ("image_format", "gif"), ("jpeg_quality", 101),
     ("scenarios", ()), ("images", "yes"), ("image_size", (640, 0))],
)
def test_invalid_fields_are_named(tmp_path: Path, field: str, value):
    with pytest.raises(ConfigError, match=field.split("_")[0]):
        GenerateConfig(out_dir=tmp_path, **{field: value})


def test_from_mapping_rejects_unknown_keys(tmp_path: Path):
    with pytest.raises(ConfigError, match="keys among"):
        GenerateConfig.from_mapping({"out_dir": tmp_path, "clipz": 3})
    config = GenerateConfig.from_mapping({"out_dir": str(tmp_path), "scenarios": ["urban"], "image_size": "64x36"})
    assert config.scenarios == ("urban",) and config.image_size == (64, 36) and config.out_dir == tmp_path


def test_round_trip_and_differences(tmp_path: Path):
    config = GenerateConfig(out_dir=tmp_path, clips=4, seed=7)
    again = GenerateConfig(**config.to_json())
    assert again == config
    assert config.differences(config.to_json()) == []
    assert GenerateConfig(out_dir=tmp_path, clips=9, workers=2).differences(config.to_json()) == ["seed"]


def test_registry_errors():
    assert {"sumo", "highway-env"} <= set(simulator_names())
    with pytest.raises(ConfigError, match="expected one of"):
        simulator_class("no-such-simulator")
    register_simulator("missing-for-test", "roadscene2vec.no_such_module:Nothing", replace=True)
    with pytest.raises(MissingExtraError, match="no_such_module"):
        simulator_class("missing-for-test")
    with pytest.raises(ConfigError, match="package.module:ClassName"):
        register_simulator("bad", "no-colon")


def test_create_simulator_passes_only_accepted_settings():
    register_simulator("fake-config-test", "fixtures.generate_fakes:FakeSimulator", replace=True)
    simulator = create_simulator("fake-config-test", {"cache_dir": "/nowhere", "unused": 1})
    assert simulator.name == "fake"
