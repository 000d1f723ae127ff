"""Loading the original tool's scenegraph_extraction_config.yaml."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.types import Frame

from .scenes import car, ego, triples

ORIGINAL = Path(__file__).parent / "data" / "scenegraph_extraction_config.yaml"


def variant(tmp_path, **changes):
    data = yaml.safe_load(ORIGINAL.read_text())
    settings = data["relation_extraction_settings"]
    for key, value in changes.items():
        if value is None and key in settings:
            del settings[key]
        else:
            settings[key] = value
    path = tmp_path / "scenegraph_extraction_config.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_original_config_reads_as_the_compat_preset(compat_config):
    cfg = load_extraction_config(ORIGINAL)
    assert cfg.rules == "compat"
    assert cfg == compat_config and cfg.sha256 == compat_config.sha256


def test_settings_section_alone_is_recognised(tmp_path, compat_config):
    path = tmp_path / "settings.yaml"
    path.write_text(yaml.safe_dump(yaml.safe_load(ORIGINAL.read_text())["relation_extraction_settings"]))
    assert load_extraction_config(path) == compat_config


def test_original_config_as_corrected_rules():
    cfg = load_extraction_config(ORIGINAL, rules="default")
    assert cfg.rules == "default" and cfg.node_kinds[0] == "ego_car"
    sectors = {s.relation: s.ranges_deg for s in cfg.directional.sectors}
    assert "isIn" not in sectors  # the [0, 0] artefact is dropped
    assert sectors["inDFrontOf"] == ((315.0, 360.0), (0.0, 45.0))  # "directly in front" = ahead +-45 deg
    assert sectors["atDRearOf"] == ((135.0, 180.0), (180.0, 225.0))
    assert cfg.actor_kinds["truck"] == "car" and cfg.actor_kinds["motorcycle"] == "moto"
    assert cfg.actor_kinds["pedestrian"] == "ped"
    assert [(p.kinds, p.relations) for p in cfg.pairs] == [(("car", "ego_car"), ("proximity", "directional", "lateral"))]
    ex = GraphExtractor(cfg)
    e = triples(ex.extract_frames([Frame(0, 0.0, ego(), (car("1", 3.0, 0.2),))]).frame(0), cfg.relations)
    assert e[("car_1", "inDFrontOf", "ego")] == 1 and e[("car_1", "very_near", "ego")] == 1


def test_frames_limit_and_legacy_framenum(tmp_path):
    assert load_extraction_config(variant(tmp_path, frames_limit=20)).frames_limit == 20
    assert load_extraction_config(variant(tmp_path, frames_limit=None, framenum=1000)).frames_limit == 1000
    with pytest.warns(UserWarning, match="CENTER_LANE_THRESHOLD"):
        load_extraction_config(variant(tmp_path, CENTER_LANE_THRESHOLD=9))


@pytest.mark.parametrize(("changes", "words"), [
    ({"PROXIMITY_THRESHOLDS": [["near_coll", "four"]]}, "field 'relation_extraction_settings.PROXIMITY_THRESHOLDS'"),
    ({"ACTOR_NAMES": ["car", "lane", "road"]}, "containing 'ego_car'"),
    ({"LANE_THRESHOLD": None}, "LANE_THRESHOLD': required"),
    ({"LANE_TRESHOLD": 6}, "LANE_TRESHOLD': unknown key"),
    ({"frames_limit": -2}, "frames_limit"),
    ({"proximity_relation_list": [["ego_car", "lane", 25]]}, "pairs[0].kinds[1]' (from the original's proximity_relation_list"),
    ({"PROXIMITY_THRESHOLDS": [["near", 16], ["near_coll", 4]]}, "(from the original's PROXIMITY_THRESHOLDS)"),
    ({"RELATION_NAMES": ["isIn", "near_coll"]}, "field 'proximity[1].relation' (from the original's PROXIMITY_THRESHOLDS)"),
])
def test_bad_original_values_name_the_key(tmp_path, changes, words):
    path = variant(tmp_path, **changes)
    with pytest.raises(ConfigError) as info:
        load_extraction_config(path)
    assert str(path) in str(info.value) and words in str(info.value), str(info.value)
