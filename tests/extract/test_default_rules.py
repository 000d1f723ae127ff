"""Default rules on hand-built scenes with known answers (docs/extraction-rules.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roadscene2vec.extract import GraphExtractor
from roadscene2vec.extract.loader import merge, preset_data, validate_config
from roadscene2vec.types import Actor, ActorKind, Frame, Sign, TrafficLight

from .scenes import car, ego, layout, triples

FT = 0.3048


def edges(extractor, frame):
    graph = extractor.extract_frames([frame]).frame(0)
    return graph, triples(graph, extractor.config.relations)


def test_car_3m_ahead_in_the_same_lane(default_extractor):
    graph, e = edges(default_extractor, Frame(0, 0.0, ego(), (car("1", 3.0, 0.3),)))
    assert graph.node_ids == ("ego", "car_1", "lane_0", "road")
    assert e == {
        ("car_1", "Very_Near", "ego"): 1, ("ego", "Very_Near", "car_1"): 1,  # 3.0 m is in [7, 10) ft
        ("car_1", "Front_Left", "ego"): 1,  # ahead, slightly left of the ego
        ("ego", "Rear_Right", "car_1"): 1,  # behind, slightly right of the car
        ("ego", "isIn", "lane_0"): 1, ("car_1", "isIn", "lane_0"): 1, ("lane_0", "isIn", "road"): 1,
    }


def test_car_in_the_left_lane_behind(default_extractor):
    _, e = edges(default_extractor, Frame(0, 0.0, ego(), (car("2", -3.0, 3.5),)))
    assert e[("car_2", "Near", "ego")] == 1  # 4.61 m is in [10, 16) ft
    assert e[("car_2", "Left_Rear", "ego")] == 1
    assert e[("ego", "Right_Front", "car_2")] == 1
    assert e[("car_2", "isIn", "lane_0")] == 1 and e[("ego", "isIn", "lane_1")] == 1  # lane 0 = leftmost
    assert e[("car_2", "toLeftOf", "ego")] == 1 and e[("ego", "toRightOf", "car_2")] == 1


def test_directional_edges_stop_at_the_near_gate(default_extractor):
    _, e = edges(default_extractor, Frame(0, 0.0, ego(), (car("3", 6.0, 0.5),)))  # 6.02 m: Visible
    assert e[("car_3", "Visible", "ego")] == 1
    assert not [k for k in e if k[1] in ("Front_Left", "Front_Right", "Rear_Left", "Rear_Right")]
    _, e = edges(default_extractor, Frame(0, 0.0, ego(), (car("3", 8.0, 0.0),)))  # beyond 25 ft
    assert set(e) == {("ego", "isIn", "lane_0"), ("car_3", "isIn", "lane_0"), ("lane_0", "isIn", "road")}


def test_pedestrian_near_the_ego(default_extractor):
    walker = Actor("7", ActorKind.PEDESTRIAN, (1.0, -1.5, 0.0), math.pi / 2, size_m=(0.5, 0.5, 1.8))
    graph, e = edges(default_extractor, Frame(0, 0.0, ego(), (walker,)))
    assert graph.node_ids[1] == "pedestrian_7"
    assert graph.node_kind[1] == default_extractor.config.kind_index("pedestrian")
    assert e[("pedestrian_7", "Super_Near", "ego")] == 1 and e[("ego", "Super_Near", "pedestrian_7")] == 1
    assert e[("pedestrian_7", "Right_Front", "ego")] == 1
    assert e[("ego", "Front_Left", "pedestrian_7")] == 1  # seen from the walker, who faces north
    assert not [k for k in e if k[0] == "pedestrian_7" and k[1] == "isIn"]  # walkers are not in lanes


def test_lane_change_straddles_two_lanes():
    frame = Frame(0, 0.0, ego(lane_index=1), (car("4", 4.0, -1.9, lane_index=1),),
                  lanes=layout([3.5, 0.0, -3.5], ego_lane=1), ego_invading_lane=0)
    ex = GraphExtractor(validate_config(preset_data("default"), source="t"))
    graph, e = edges(ex, frame)
    assert graph.node_ids == ("ego", "car_4", "lane_0", "lane_1", "lane_2", "road")
    # The car's body crosses the border to lane 2 (|offset| 1.9 m > 1.75 - 0.9 m); the ego is
    # changing into lane 0 and so is in both lanes too.
    assert e[("car_4", "isIn", "lane_1")] == 1 and e[("car_4", "isIn", "lane_2")] == 1
    assert e[("ego", "isIn", "lane_1")] == 1 and e[("ego", "isIn", "lane_0")] == 1
    off = validate_config(merge(preset_data("default"), {"lanes": {"straddle": False}}), source="t")
    _, e = edges(GraphExtractor(off), frame)
    assert ("car_4", "isIn", "lane_2") not in e and ("ego", "isIn", "lane_0") not in e


def test_source_lane_indices_win_over_geometry(default_extractor):
    frame = Frame(0, 0.0, ego(lane_index=1), (car("5", 3.0, -0.2, lane_index=2),),
                  lanes=layout([3.5, 0.0, -3.5], ego_lane=1))
    _, e = edges(default_extractor, frame)
    assert e[("car_5", "isIn", "lane_2")] == 1  # the source says lane 2
    assert e[("car_5", "toRightOf", "ego")] == 1 and e[("ego", "toLeftOf", "car_5")] == 1


def test_actor_outside_every_layout_lane_is_in_none(default_extractor):
    frame = Frame(0, 0.0, ego(lane_index=0), (car("6", 2.0, -6.0),), lanes=layout([0.0, -3.5], ego_lane=0))
    _, e = edges(default_extractor, frame)
    assert not [k for k in e if k[0] == "car_6" and k[1] == "isIn"]


def test_actors_without_a_source_lane_are_in_the_layout_lane_they_are_inside(default_extractor):
    # Two cars with no lane index among one with: each of the first two is measured against every
    # lane (nearest centre among the lanes containing it), the third has its source's lane.
    frame = Frame(0, 0.0, ego(lane_index=1), (car("7", 4.0, -3.4), car("8", -5.0, 3.6), car("9", 6.0, 3.5, lane_index=0)),
                  lanes=layout([3.5, 0.0, -3.5], ego_lane=1))  # fmt: skip
    _, e = edges(default_extractor, frame)
    lanes: dict[str, set[str]] = {}
    for source, relation, target in e:
        if relation == "isIn" and source.startswith("car_"):
            lanes.setdefault(source, set()).add(target)
    assert lanes == {"car_7": {"lane_2"}, "car_8": {"lane_0"}, "car_9": {"lane_0"}}


def test_sector_boundaries_give_exactly_one_edge(default_extractor):
    # Exactly on each boundary: half-open [from, to) sectors put it in the sector starting there.
    cases = {(2, 0): "Front_Left", (2, 2): "Left_Front", (0, 2): "Left_Rear", (-2, 2): "Rear_Left",
             (-2, 0): "Rear_Right", (-2, -2): "Right_Rear", (0, -2): "Right_Front", (2, -2): "Front_Right"}
    for (x, y), name in cases.items():
        _, e = edges(default_extractor, Frame(0, 0.0, ego(), (car("9", float(x), float(y), heading=1.0),)))
        found = [k[1] for k in e if (k[0], k[2]) == ("car_9", "ego") and k[1] in cases.values()]
        assert found == [name], ((x, y), found)


def test_vehicle_pairs_relate_both_ways_unordered(default_extractor):
    frame = Frame(0, 0.0, ego(), (car("1", 20.0, 0.0), car("2", 22.0, 0.2, kind=ActorKind.TRUCK)))
    _, e = edges(default_extractor, frame)
    assert e[("car_1", "Super_Near", "truck_2")] == 1 and e[("truck_2", "Super_Near", "car_1")] == 1
    assert e[("truck_2", "Front_Left", "car_1")] == 1 and e[("car_1", "Rear_Right", "truck_2")] == 1
    reversed_pairs = merge(preset_data("default"), {"pairs": [
        {"kinds": ["vehicle", "vehicle"], "relations": ["proximity"], "max_distance": 25}]})
    _, e2 = edges(GraphExtractor(validate_config(reversed_pairs, source="t")), frame)
    assert e2[("car_1", "Super_Near", "truck_2")] == 1 and ("truck_2", "Front_Left", "car_1") not in e2


def test_lights_and_signs_are_nodes_related_to_the_ego(default_extractor):
    frame = Frame(0, 0.0, ego(), lights=(TrafficLight("3", (5.0, 3.0, 3.0)),),
                  signs=(Sign("9", (2.0, -1.5, 1.0), heading_rad=math.pi),))
    graph, e = edges(default_extractor, frame)
    assert graph.node_ids == ("ego", "light_3", "sign_9", "lane_0", "road")
    assert e[("light_3", "Visible", "ego")] == 1 and e[("ego", "Visible", "light_3")] == 1
    assert e[("sign_9", "Very_Near", "ego")] == 1 and e[("sign_9", "Front_Right", "ego")] == 1
    assert e[("ego", "Front_Right", "sign_9")] == 1  # the sign faces the ego
    assert not [k for k in e if k[0] in ("light_3", "sign_9") and k[1] == "isIn"]


def test_name_synonyms_override_the_source_kind(default_extractor):
    bike = car("8", 2.0, 2.0, name="Bh Crossbike")  # CARLA files it as a vehicle
    graph, _ = edges(default_extractor, Frame(0, 0.0, ego(), (bike,)))
    assert graph.node_ids[1] == "bicycle_8"


def test_metres_config_uses_numbers_as_metres():
    metres = validate_config(merge(preset_data("default"), {"units": "metres"}), source="t")
    _, e = edges(GraphExtractor(metres), Frame(0, 0.0, ego(), (car("1", 3.0, 0.0),)))
    assert e[("car_1", "Near_Collision", "ego")] == 1  # 3 m < 4 m


def test_node_values_are_ego_frame_kinematics(default_extractor):
    e = ego(10.0, 5.0, math.pi / 2, velocity_mps=(0.0, 10.0, 0.0))
    other = car("1", 8.0, 9.0, heading=math.pi, velocity_mps=(-5.0, 0.0, 0.0))
    graph = default_extractor.extract_frames([Frame(0, 0.0, e, (other,))]).frame(0)
    v = {k: float(graph.node_values[k][1]) for k in graph.node_values}
    assert v["x_ego_m"] == pytest.approx(4.0) and v["y_ego_m"] == pytest.approx(2.0)  # ahead 4, left 2
    assert v["vx_ego_mps"] == pytest.approx(-10.0) and v["vy_ego_mps"] == pytest.approx(5.0)
    assert v["heading_ego_rad"] == pytest.approx(math.pi / 2)
    assert v["distance_m"] == pytest.approx(math.hypot(4, 2), rel=1e-6)
    assert np.isnan(graph.node_values["x_ego_m"][-1])  # the road has no position
    assert graph.node_values["distance_m"][0] == 0.0


def test_thresholds_are_converted_from_feet(default_config):
    from roadscene2vec.extract.tables import RuleTables

    tables = RuleTables.build(default_config)
    assert np.allclose(tables.proximity_max_m, np.asarray([4, 7, 10, 16, 25]) * FT)
    assert tables.octants


def test_lanes_inferred_without_a_layout(default_extractor):
    # Lanes 12 ft (3.66 m) wide centred on the ego: the car at y = -1.2 m leans over the border to
    # the lane on the ego's right (1.2 > 1.83 - 0.9); the car 20 m to the left is beyond 3 lanes.
    frame = Frame(0, 0.0, ego(), (car("1", 3.0, -1.2), car("2", 1.0, 20.0), car("3", -2.0, 3.7)))
    graph, e = edges(default_extractor, frame)
    assert graph.node_ids[-4:] == ("lane_0", "lane_1", "lane_2", "road")
    assert e[("car_3", "isIn", "lane_0")] == 1 and e[("ego", "isIn", "lane_1")] == 1
    assert e[("car_1", "isIn", "lane_1")] == 1 and e[("car_1", "isIn", "lane_2")] == 1
    assert not [k for k in e if k[0] == "car_2" and k[1] == "isIn"]
