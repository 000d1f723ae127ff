"""CARLA display names -> kinds: the fixed table, keywords, fallbacks and errors."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original.names import (
    KNOWN_MODELS,
    actor_kind_from_name,
    normalise_name,
    sign_kind_from_name,
)
from roadscene2vec.types import ActorKind, SignKind

W = Where(key="actors.1.name")


@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("Tesla Model3", ActorKind.CAR), ("Audi Tt", ActorKind.CAR), ("Dodge Charger Police", ActorKind.CAR),
        ("Carlamotors Carlacola", ActorKind.TRUCK), ("Carlamotors Firetruck", ActorKind.TRUCK),
        ("Mitsubishi Fusorosa", ActorKind.BUS),
        ("Harley-davidson Low Rider", ActorKind.MOTORCYCLE), ("Harley-Davidson Low Rider", ActorKind.MOTORCYCLE),
        ("Kawasaki Ninja", ActorKind.MOTORCYCLE), ("Yamaha Yzf", ActorKind.MOTORCYCLE),
        ("Vespa Zx125", ActorKind.MOTORCYCLE),
        ("Diamondback Century", ActorKind.BICYCLE), ("Gazelle Omafiets", ActorKind.BICYCLE),
        ("Bh Crossbike", ActorKind.BICYCLE),
        ("Pedestrian 0001", ActorKind.PEDESTRIAN),
        ("Acme Citybus", ActorKind.CAR),  # unknown make: the documented car fallback
        ("Acme Bus", ActorKind.BUS), ("Acme Truck", ActorKind.TRUCK), ("Acme Motorbike", ActorKind.MOTORCYCLE),
        ("Acme Bike", ActorKind.BICYCLE),
    ],
)  # fmt: skip
def test_vehicle_names(name, kind):
    assert actor_kind_from_name(name, W) is kind


def test_pedestrian_bucket_wins_over_the_name():
    assert actor_kind_from_name("Tesla Model3", W, bucket="pedestrians") is ActorKind.PEDESTRIAN


@pytest.mark.parametrize(
    "name", ["Traffic Light", "Static Prop Cone", "Sensor Camera Rgb", "", "   ", "007", None, 3]
)
def test_names_that_cannot_be_road_users(name):
    with pytest.raises(SourceFormatError) as info:
        actor_kind_from_name(name, W)
    assert info.value.key == "actors.1.name" and repr(name) in str(info.value)


@given(st.sampled_from(sorted(KNOWN_MODELS)), st.sampled_from(["-", "_", ".", " ", "  "]), st.booleans())
def test_table_lookup_ignores_case_and_separators(model, separator, upper):
    display = separator.join(word.title() for word in model.split())
    display = display.upper() if upper else display
    assert normalise_name(display) == model
    assert actor_kind_from_name(display, W) is KNOWN_MODELS[model]


@pytest.mark.parametrize(
    ("name", "expected"),
    [("Stop", (SignKind.STOP, None)), ("Yield", (SignKind.YIELD, None)),
     ("Speed Limit 30", (SignKind.SPEED_LIMIT, 30.0)), ("Speed_Limit.90", (SignKind.SPEED_LIMIT, 90.0)),
     ("Traffic Sign", (SignKind.OTHER, None))],
)  # fmt: skip
def test_sign_names(name, expected):
    assert sign_kind_from_name(name) == expected
