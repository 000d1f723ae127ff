"""COCO class mapping: every road-user class survives (the original kept only car and bicycle)."""

from __future__ import annotations

import pytest

from roadscene2vec.detect.coco import (
    COCO_CATEGORIES,
    COCO_NAMES,
    TORCHVISION_COCO_NAMES,
    kind_from_name,
    kinds_for_names,
)
from roadscene2vec.detect.detections import DETECTION_KINDS

KEPT = {
    "car": "car", "truck": "truck", "bus": "bus", "motorcycle": "motorcycle", "bicycle": "bicycle",
    "person": "pedestrian", "traffic light": "traffic_light", "stop sign": "sign",
}


@pytest.mark.parametrize("name, kind", sorted(KEPT.items()))
def test_road_user_classes_are_kept(name, kind):
    assert kind_from_name(name) == kind


def test_every_other_coco_class_is_dropped():
    dropped = [n for n in COCO_NAMES if n not in KEPT]
    assert len(dropped) == 72
    assert all(kind_from_name(n) is None for n in dropped)


def test_names_compare_case_and_separator_insensitively():
    assert kind_from_name("Traffic_Light") == "traffic_light"
    assert kind_from_name("STOP-SIGN") == "sign"
    assert kind_from_name("motorbike") == "motorcycle"  # VOC spelling
    assert kind_from_name("TRUCK") == "truck"  # the original's upper-case synonym failed here


def test_our_own_kinds_map_to_themselves():
    assert [kind_from_name(k) for k in DETECTION_KINDS] == list(DETECTION_KINDS)


def test_numberings_agree():
    assert len(COCO_NAMES) == 80 and len(TORCHVISION_COCO_NAMES) == 91
    for cid, name in COCO_CATEGORIES:
        assert TORCHVISION_COCO_NAMES[cid] == name
    tv = kinds_for_names(TORCHVISION_COCO_NAMES)
    assert tv[0] is None and tv[1] == "pedestrian" and tv[3] == "car" and tv[8] == "truck" and tv[13] == "sign"
    contiguous = kinds_for_names(COCO_NAMES)  # Detectron2 / YOLO ids
    assert contiguous[0] == "pedestrian" and contiguous[2] == "car" and contiguous[11] == "sign"


def test_custom_mapping_replaces_the_default():
    assert kind_from_name("van", {"van": "car"}) == "car"
    assert kind_from_name("car", {"van": "car"}) is None
