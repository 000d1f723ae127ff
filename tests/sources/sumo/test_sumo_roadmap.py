"""Static network facts read with sumolib: lanes and markings, lights, signs, sidewalks, crossings."""

from __future__ import annotations

import pytest

from roadscene2vec.sources.sumo.network import build_network
from roadscene2vec.sources.sumo.roadmap import load_net_info
from roadscene2vec.sources.sumo.scenarios.highway import highway_network
from roadscene2vec.sources.sumo.scenarios.urban import JUNCTION_TYPES, urban_network
from roadscene2vec.types import LaneMarking, SignKind

pytestmark = pytest.mark.sumo


def test_highway_lanes_markings_and_speed_signs(sumo_cache):
    net = load_net_info(build_network(highway_network(3, 110.0), sumo_cache))
    east = net.edges["east"]
    assert east.drive_lanes == (0, 1, 2) and east.relative_index(2) == 0
    shapes = {shape.lane_id: shape for shape in net.road_map.lanes}
    assert shapes["east_2"].left_marking is LaneMarking.SOLID and shapes["east_0"].right_marking is LaneMarking.SOLID
    assert shapes["east_1"].left_marking is LaneMarking.BROKEN and shapes["east_1"].right_marking is LaneMarking.BROKEN
    speeds = [s for s in net.signs if s.kind is SignKind.SPEED_LIMIT]
    assert speeds and {s.value for s in speeds} == {110.0}
    assert not net.lights
    # the eastbound carriageway lies to the right (south) of the westbound one
    assert shapes["east_0"].centerline_m[:, 1].mean() < shapes["west_0"].centerline_m[:, 1].mean()


def test_urban_lights_signs_sidewalks_crossings(sumo_cache):
    net = load_net_info(build_network(urban_network(), sumo_cache))
    tls = {light.tls_id for light in net.lights}
    expected = {f"J{c}{r}" for (c, r), kind in JUNCTION_TYPES.items() if kind == "traffic_light"}
    assert tls == expected
    assert all(light.link_indices for light in net.lights)
    kinds = {s.kind for s in net.signs}
    assert {SignKind.STOP, SignKind.YIELD, SignKind.SPEED_LIMIT} <= kinds
    stop_edges = {s.sign_id.split(":")[1] for s in net.signs if s.kind is SignKind.STOP}
    assert "c1_0n" in stop_edges  # side street into the priority_stop junction J10
    assert "r0_1e" not in stop_edges  # the main street has priority there
    assert any(shape.is_sidewalk for shape in net.road_map.lanes)
    assert any(shape.is_crossing for shape in net.road_map.lanes)
    assert len(net.road_map.junctions_m) == 9
    main = net.edges["r1_1e"]
    assert main.drive_lanes == (2, 3)  # 0 sidewalk, 1 parking strip
