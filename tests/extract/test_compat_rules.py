"""Compat reproduces the documented behaviour of the original (behaviour spec §3)."""

from __future__ import annotations

import math

import pytest

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract import GraphExtractor, subsample
from roadscene2vec.extract.actor_types import compat_type
from roadscene2vec.extract.loader import merge, preset_data, validate_config
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Sign, TrafficLight

from .scenes import ordered_triples, triples


def carla_actor(actor_id, x, y, z=0, yaw=0, name="Tesla Model3", kind=ActorKind.CAR, lane=None):
    """An actor given in the original's CARLA coordinates (left-handed, yaw in degrees)."""
    return Actor(actor_id, kind, (float(x), -float(y), float(z)), -math.radians(yaw), lane_index=lane, name=name)


def graph_of(extractor, *actors, ego=None, **frame):
    ego = ego or carla_actor("ego", 0, 0)
    graph = extractor.extract_frames([Frame(0, 0.0, ego, tuple(actors), **frame)]).frame(0)
    return graph, triples(graph, extractor.config.relations)


def test_node_order_and_names(compat_extractor):
    graph, _ = graph_of(compat_extractor, carla_actor("1234", 30, 0), carla_actor("77", 40, 0, name="Kawasaki Ninja"))
    assert graph.node_ids == ("Root Road", "ego", "lane_left", "lane_right", "lane_middle", "car_1234", "moto_77")
    cfg = compat_extractor.config
    assert [cfg.node_kinds[k] for k in graph.node_kind] == ["road", "ego_car", "lane", "lane", "lane", "car", "moto"]


def test_car_3m_ahead_gets_the_documented_edges(compat_extractor):
    graph, e = graph_of(compat_extractor, carla_actor("1", 3, 0))
    assert ordered_triples(graph, compat_extractor.config.relations) == [
        ("ego", "isIn", "lane_middle"),
        ("ego", "near_coll", "car_1"),
        ("ego", "inSFrontOf", "car_1"),  # dir(car, ego): 180 deg is in [135, 180] and [180, 225]
        ("ego", "atSRearOf", "car_1"),
        ("lane_left", "isIn", "Root Road"),
        ("lane_right", "isIn", "Root Road"),
        ("lane_middle", "isIn", "Root Road"),
        ("car_1", "isIn", "lane_middle"),
        ("car_1", "near_coll", "ego"),
        ("car_1", "isIn", "ego"),  # deg == 0: the spurious [0, 0] "isIn" between two vehicles
        ("car_1", "inSFrontOf", "ego"),  # a car dead ahead is "inSFrontOf" under CARLA's convention
    ]


def test_right_flank_is_in_front_with_a_duplicate_edge(compat_extractor):
    _, e = graph_of(compat_extractor, carla_actor("1", 0, 5))  # CARLA +y = the ego's right
    assert e[("car_1", "inDFrontOf", "ego")] == 2  # 90 deg matches [45, 90] and [90, 135]
    assert e[("car_1", "super_near", "ego")] == 1
    _, e = graph_of(compat_extractor, carla_actor("1", 0, -5))  # the left flank
    assert e[("car_1", "atDRearOf", "ego")] == 2


def test_three_d_distance_and_inclusive_bins(compat_extractor):
    _, e = graph_of(compat_extractor, carla_actor("1", 3, 0, z=4))  # sqrt(9 + 16) = 5
    assert e[("car_1", "super_near", "ego")] == 1
    _, e = graph_of(compat_extractor, carla_actor("1", 4, 0))  # exactly 4: inclusive
    assert e[("car_1", "near_coll", "ego")] == 1
    _, e = graph_of(compat_extractor, carla_actor("1", 25, 0))  # the pair gate is inclusive too
    assert e[("car_1", "visible", "ego")] == 1
    _, e = graph_of(compat_extractor, carla_actor("1", 26, 0))
    assert not [k for k in e if "ego" in (k[0], k[2]) and "car_1" in (k[0], k[2])]


def test_lane_threshold_of_6_feet_is_applied_to_metres(compat_extractor):
    _, e = graph_of(compat_extractor, carla_actor("1", 10, 4), carla_actor("2", 10, 7), carla_actor("3", 10, -7))
    assert e[("car_1", "isIn", "lane_middle")] == 1  # the adjacent lane, 4 m away, counts as "middle"
    assert e[("car_2", "isIn", "lane_right")] == 1 and e[("car_3", "isIn", "lane_left")] == 1
    _, e = graph_of(compat_extractor, carla_actor("1", 10, 6))  # exclusive: 6 is still middle
    assert e[("car_1", "isIn", "lane_middle")] == 1


def test_lateral_relations_follow_lane_indices(compat_extractor):
    ego = carla_actor("ego", 0, 0, lane=1)
    _, e = graph_of(compat_extractor, carla_actor("1", 5, -3, lane=0), ego=ego)
    assert e[("car_1", "toLeftOf", "ego")] == 1 and e[("ego", "toRightOf", "car_1")] == 1


def test_only_ego_car_pairs_relate_by_default(compat_extractor):
    _, e = graph_of(compat_extractor, carla_actor("1", 30, 0), carla_actor("2", 32, 0))
    assert not [k for k in e if {k[0], k[2]} == {"car_1", "car_2"}]


def test_ordered_kind_pairs(compat_config):
    reversed_pair = validate_config(merge(preset_data("compat"), {"pairs": [
        {"kinds": ["car", "ego_car"], "relations": ["proximity"], "max_distance": 25}]}), source="t")
    _, e = graph_of(GraphExtractor(reversed_pair), carla_actor("1", 3, 0))
    assert not [k for k in e if k[1] == "near_coll"]  # (car, ego_car) never matches: the ego comes first


def test_pedestrians_lights_and_signs_are_never_nodes(compat_extractor):
    walker = carla_actor("5", 2, 0, kind=ActorKind.PEDESTRIAN, name="Pedestrian 0001")
    graph, _ = graph_of(compat_extractor, walker, lights=(TrafficLight("8", (3.0, 0.0, 3.0)),),
                        signs=(Sign("9", (4.0, 0.0, 1.0)),))
    assert graph.node_ids == ("Root Road", "ego", "lane_left", "lane_right", "lane_middle")


def test_substring_typing():
    cfg = validate_config(preset_data("compat"), source="t")
    assert compat_type("Carlamotors Carlacola", cfg) == "car"
    assert compat_type("Harley-Davidson Low Rider", cfg) == "moto"
    assert compat_type("Bh Crossbike", cfg) == "bicycle"
    assert compat_type("Scar Model", cfg) == "car"  # any name containing "car"
    assert compat_type("truck", cfg) is None  # "TRUCK" is upper case in CAR_NAMES


def test_untypable_name_raises_a_clear_error(compat_extractor):
    with pytest.raises(SceneGraphError, match=r"frame 0: actor '1': display name 'Micro Microlino'.*NameError"):
        graph_of(compat_extractor, carla_actor("1", 3, 0, name="Micro Microlino"))


def test_world_frame_is_mirrored_back_to_carla(compat_extractor):
    # Our y north is CARLA's -y: a car at world y = +5 is on the ego's left in both frames.
    graph, e = graph_of(compat_extractor, Actor("1", ActorKind.CAR, (0.0, 5.0, 0.0), 0.0, name="Audi Tt"),
                        ego=Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0))
    assert e[("car_1", "atDRearOf", "ego")] == 2  # the original's "left flank" label


def test_frames_limit_keeps_the_original_positions(compat_config):
    assert [f for f in subsample(list(range(10)), 3)] == [0, 3, 6]
    assert subsample(list(range(5)), 8) == [0, 1, 2, 3, 4]
    assert subsample(list(range(7)), None) == list(range(7))
    limited = validate_config(merge(preset_data("compat"), {"frames_limit": 3}), source="t")
    frames = tuple(Frame(100 + i, 0.05 * i, carla_actor("ego", 0, 0)) for i in range(10))
    batch = GraphExtractor(limited).extract_clip(Clip("5_lanechange", frames))
    assert batch.frame_index.tolist() == [100, 103, 106]
