"""CARLA actors -> Actor/TrafficLight/Sign with stand-in objects: known answers, real light bits."""

from __future__ import annotations

import math

import pytest
from carla_fakes import Actor, BoundingBox, Location, Named, TrafficLight, Vector3D, Walker
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.sources.carla.convert import (
    LIGHT_BRAKE,
    LIGHT_LEFT_BLINKER,
    LIGHT_RIGHT_BLINKER,
    actor_kind,
    convert_actor,
    convert_light,
    convert_sign,
    display_name,
    ground_centre,
    light_state,
    signals_from_light_state,
)
from roadscene2vec.types import ActorKind, LightState, SignKind


def test_vehicle_state_in_world_frame():
    car = Actor(
        7,
        "vehicle.tesla.model3",
        x=10.0,
        y=5.0,
        z=0.0,
        yaw=90.0,
        velocity=(3.0, 4.0, 0.5),
        acceleration=(1.0, -2.0, 0.0),
        angular_velocity=(0.0, 0.0, 30.0),
        attributes={"base_type": "car"},
        bounding_box=BoundingBox(Location(1.0, 0.0, 0.75), Vector3D(2.4, 1.0, 0.75)),
    )
    actor = convert_actor(car, ActorKind.CAR)
    # Yaw 90 deg in CARLA (clockwise from above, towards +y = right/south) is heading -pi/2.
    assert actor.heading_rad == pytest.approx(-math.pi / 2)
    # The box centre 1 m ahead along yaw 90 is at CARLA (10, 6); ground z = 0.75 - 0.75.
    assert actor.position_m == pytest.approx((10.0, -6.0, 0.0))
    assert actor.velocity_mps == (3.0, -4.0, 0.5)
    assert actor.acceleration_mps2 == (1.0, 2.0, 0.0)
    assert actor.angular_velocity_radps == pytest.approx((0.0, 0.0, -math.radians(30.0)))
    assert actor.size_m == (4.8, 2.0, 1.5)
    assert actor.actor_id == "7" and actor.name == "Tesla Model3"


@given(yaw=st.floats(-180, 180), ox=st.floats(-3, 3), oy=st.floats(-3, 3))
def test_ground_centre_rotates_the_box_offset_by_the_yaw(yaw, ox, oy):
    transform = Actor(1, "vehicle.x.y", x=2.0, y=-3.0, z=1.0, yaw=yaw).get_transform()
    x, y, z = ground_centre(transform, BoundingBox(Location(ox, oy, 0.5), Vector3D(1.0, 1.0, 0.5)))
    # In the world frame the offset turns by the heading (-yaw) and its y flips with the mirror.
    h = -math.radians(yaw)
    assert x == pytest.approx(2.0 + math.cos(h) * ox + math.sin(h) * oy, abs=1e-9)
    assert y == pytest.approx(3.0 + math.sin(h) * ox - math.cos(h) * oy, abs=1e-9)
    assert z == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("bits", "expected"),
    [
        (0, (False, False, False)),
        (LIGHT_LEFT_BLINKER | LIGHT_BRAKE, (True, False, True)),
        (LIGHT_RIGHT_BLINKER, (False, True, False)),
        (0x1 | 0x2 | 0x4, (False, False, False)),  # position, low and high beams only
        (0xFFFFFFFF, (True, True, True)),
    ],
)
def test_signals_test_each_flag_against_the_vehicle_state(bits, expected):
    s = signals_from_light_state(bits)
    assert (s.left_blinker, s.right_blinker, s.brake) == expected


@given(st.integers(0, 2**11 - 1))
def test_signals_follow_the_bits(bits):
    s = signals_from_light_state(bits)
    assert s.left_blinker == bool(bits & 0x20) and s.right_blinker == bool(bits & 0x10)
    assert s.brake == bool(bits & 0x08)


def test_vehicle_signals_come_from_get_light_state():
    car = Actor(3, "vehicle.audi.tt", light_state=LIGHT_RIGHT_BLINKER)
    sig = convert_actor(car, ActorKind.CAR).signals
    assert (sig.left_blinker, sig.right_blinker, sig.brake) == (False, True, False)
    walker = convert_actor(Walker(4, "walker.pedestrian.0012"), ActorKind.PEDESTRIAN)
    assert walker.signals.left_blinker is None and walker.name == "Pedestrian 0012"


@pytest.mark.parametrize(
    ("state", "expected"),
    [
        (Named("Red"), LightState.RED),
        (Named("Yellow"), LightState.YELLOW),
        (Named("Green"), LightState.GREEN),
        (Named("Off"), LightState.OFF),
        (0, LightState.RED),
        (2, LightState.GREEN),
        (4, LightState.UNKNOWN),
    ],
)
def test_traffic_light_state_is_the_real_one(state, expected):
    light = convert_light(TrafficLight(11, state, x=50.0, y=-2.0, yaw=180.0))
    assert light.state is expected
    assert light.position_m == (50.0, 2.0, 0.0) and light.light_id == "11"
    assert light.heading_rad == pytest.approx(-math.pi)
    assert light_state(object()) is LightState.UNKNOWN


def test_signs_carry_kind_and_value():
    limit = convert_sign(Actor(20, "traffic.speed_limit.60"))
    assert (limit.kind, limit.value, limit.name) == (SignKind.SPEED_LIMIT, 60.0, "Speed Limit 60")
    assert convert_sign(Actor(21, "traffic.stop")).kind is SignKind.STOP
    assert convert_sign(Actor(22, "traffic.yield")).kind is SignKind.YIELD


@pytest.mark.parametrize(
    ("type_id", "attributes", "kind"),
    [
        ("walker.pedestrian.0001", {}, ActorKind.PEDESTRIAN),
        ("vehicle.carlamotors.european_hgv", {"base_type": "truck"}, ActorKind.TRUCK),
        ("vehicle.mitsubishi.fusorosa", {"base_type": "Bus"}, ActorKind.BUS),
        ("vehicle.ford.ambulance", {"base_type": "van"}, ActorKind.CAR),
        ("vehicle.bh.crossbike", {}, ActorKind.BICYCLE),
        ("vehicle.yamaha.yzf", {}, ActorKind.MOTORCYCLE),
        ("vehicle.acme.new_model", {"number_of_wheels": "2"}, ActorKind.MOTORCYCLE),
        ("vehicle.acme.new_model", {}, ActorKind.CAR),
        ("sensor.camera.rgb", {}, None),
        ("controller.ai.walker", {}, None),
        ("spectator", {}, None),
    ],
)
def test_actor_kinds(type_id, attributes, kind):
    assert actor_kind(type_id, attributes) is kind


def test_display_names_follow_the_original():
    assert display_name("vehicle.tesla.model3") == "Tesla Model3"
    assert display_name("traffic.traffic_light") == "Traffic Light"
    assert display_name("vehicle.harley-davidson.low_rider") == "Harley-Davidson Low Rider"


def test_constants_match_the_carla_library():
    carla = pytest.importorskip("carla")
    assert int(carla.VehicleLightState.LeftBlinker) == LIGHT_LEFT_BLINKER
    assert int(carla.VehicleLightState.RightBlinker) == LIGHT_RIGHT_BLINKER
    assert int(carla.VehicleLightState.Brake) == LIGHT_BRAKE
    both = int(carla.VehicleLightState.LeftBlinker) | int(carla.VehicleLightState.Brake)
    assert signals_from_light_state(both).right_blinker is False
    for name, expected in (
        ("Red", LightState.RED),
        ("Yellow", LightState.YELLOW),
        ("Green", LightState.GREEN),
        ("Off", LightState.OFF),
        ("Unknown", LightState.UNKNOWN),
    ):
        value = getattr(carla.TrafficLightState, name)
        assert light_state(value) is expected and light_state(int(value)) is expected
