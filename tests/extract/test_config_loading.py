"""Extraction configs: presets, our YAML schema, and errors that name the field."""

from __future__ import annotations

import pytest
import yaml

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import ExtractionConfig, load_extraction_config


def write(tmp_path, data, name="extract.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_presets_load_and_round_trip(default_config, compat_config):
    assert default_config.rules == "default" and compat_config.rules == "compat"
    for cfg in (default_config, compat_config):
        again = ExtractionConfig.model_validate(cfg.to_json())
        assert again == cfg and again.sha256 == cfg.sha256
    assert default_config.sha256 != compat_config.sha256
    assert len(default_config.sha256) == 64


def test_default_vocabularies(default_config):
    assert default_config.node_kinds == (
        "ego", "car", "truck", "bus", "motorcycle", "bicycle", "pedestrian", "light", "sign", "lane", "road")
    assert default_config.relations[:6] == ("isIn", "Near_Collision", "Super_Near", "Very_Near", "Near", "Visible")
    assert set(default_config.relation_colors) == set(default_config.relations)
    assert default_config.metres(25) == pytest.approx(7.62)


def test_partial_yaml_is_merged_over_the_preset(tmp_path, default_config):
    cfg = load_extraction_config(write(tmp_path, {"frames_limit": 20, "lanes": {"straddle": False}}))
    assert cfg.frames_limit == 20 and cfg.lanes.straddle is False
    assert cfg.lanes.width == default_config.lanes.width and cfg.relations == default_config.relations
    assert load_extraction_config(write(tmp_path, {"frames_limit": 5}), rules="compat").rules == "compat"
    assert load_extraction_config(write(tmp_path, {"rules": "compat"})) == load_extraction_config(rules="compat")


def test_sha_changes_with_any_value(default_config, tmp_path):
    changed = load_extraction_config(write(tmp_path, {"proximity": [
        {"relation": "Near_Collision", "max_distance": 5}, {"relation": "Visible", "max_distance": 25}],
        "directional": {"gate_relation": None}}))
    assert changed.sha256 != default_config.sha256


@pytest.mark.parametrize(("change", "field", "words"), [
    ({"proximity": [{"relation": "Near_Collision", "max_distance": -4}]}, "proximity[0].max_distance", "greater than 0"),
    ({"proximity": [{"relation": "Near", "max_distance": 16}, {"relation": "Visible", "max_distance": 10}]},
     "proximity[1].max_distance", "ascending"),
    ({"proximty": []}, "proximty", "unknown field"),
    ({"units": "inches"}, "units", "'feet' or 'metres'"),
    ({"directional": {"sectors": [{"relation": "Ahead", "ranges_deg": [[0, 90]]}]}},
     "directional.sectors[0].relation", "expected a relation"),
    ({"directional": {"sectors": [{"relation": "Front_Left", "ranges_deg": [[0, 90]]},
                                  {"relation": "Left_Front", "ranges_deg": [[45, 135]]}]}},
     "directional.sectors[1].ranges_deg[0]", "overlaps"),
    ({"directional": {"gate_relation": "Front_Left"}}, "directional.gate_relation", "proximity relation"),
    ({"lanes": {"threshold": 6}}, "lanes.threshold", "compat"),
    ({"lanes": {"width": 0}}, "lanes.width", "greater than 0"),
    ({"pairs": [{"kinds": ["ego", "lorry"], "relations": ["proximity"], "max_distance": 25}]},
     "pairs[0].kinds[1]", "lorry"),
    ({"pairs": [{"kinds": ["ego", "lane"], "relations": ["proximity"], "max_distance": 25}]},
     "pairs[0].kinds[1]", "positioned"),
    ({"pairs": [{"kinds": ["ego", "car"], "relations": ["proximity"], "max_distance": 25},
                {"kinds": ["car", "ego"], "relations": ["proximity"], "max_distance": 9}]}, "pairs[1]", "already"),
    ({"pairs": [{"kinds": ["ego", "car"], "relations": ["sideways"], "max_distance": 25}]},
     "pairs[0].relations[0]", "'proximity', 'directional', 'lateral' or 'timing'"),
    ({"actor_kinds": {"car": "vehicle"}}, "actor_kinds.car", "actor node kind"),
    ({"frames_limit": 0}, "frames_limit", "greater than or equal to 1"),
    ({"ego_kind": "driver"}, "ego_kind", "node_kinds"),
])
def test_bad_value_names_file_and_field(tmp_path, change, field, words):
    path = write(tmp_path, change)
    with pytest.raises(ConfigError) as info:
        load_extraction_config(path)
    message = str(info.value)
    assert str(path) in message and f"field '{field}'" in message and words in message, message


def test_compat_specific_checks(tmp_path):
    lane_pair = {"rules": "compat", "pairs": [{"kinds": ["ego_car", "lane"], "relations": ["proximity"],
                                               "max_distance": 25}]}
    with pytest.raises(ConfigError, match=r"(?s)field .pairs\[0\].kinds\[1\]..*crashes"):
        load_extraction_config(write(tmp_path, lane_pair))
    with pytest.raises(ConfigError, match=r"field 'lanes.straddle'"):
        load_extraction_config(write(tmp_path, {"rules": "compat", "lanes": {"straddle": True}}))
    with pytest.raises(ConfigError, match=r"field 'rules'"):
        load_extraction_config(write(tmp_path, {"rules": "strict"}))


def test_unreadable_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_extraction_config(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_extraction_config(write(tmp_path, "rules: [default"))
    with pytest.raises(ConfigError, match="mapping"):
        load_extraction_config(write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ConfigError, match="rules"):
        load_extraction_config(rules="strict")  # type: ignore[arg-type]


def test_every_emitted_relation_needs_a_colour():
    from roadscene2vec.extract.loader import preset_data, validate_config

    data = preset_data("default")
    del data["relation_colors"]["Near"]
    with pytest.raises(ConfigError, match=r"(?s)mine.yaml: .*field 'relation_colors'.*missing \['Near'\]"):
        validate_config(data, source="mine.yaml")


def test_presets_parse_once_into_the_safe_loaders_tree_and_are_handed_out_as_copies():
    import yaml

    from roadscene2vec.extract.loader import PRESETS, _preset_text, _preset_tree, preset_data

    for name in PRESETS:
        assert _preset_tree(name) == yaml.safe_load(_preset_text(name)), name  # libyaml or not, one tree
    first = preset_data("default")
    first["proximity"].clear()
    assert preset_data("default")["proximity"]  # the cached tree is not shared
