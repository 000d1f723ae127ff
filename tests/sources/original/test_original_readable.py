"""Written clips satisfy the ORIGINAL tool's reading rules (names, lane indices, locations).

The matching rule below is restated from the behaviour spec's prose (§3.2, CARLA typing), not
taken from our source: "iterate over ACTOR_NAMES in order; return the first type where the name
equals the type, or its lower-case equals the type, or any synonym of that type is a substring of
the name or of its lower-case. If none match, NameError." The synonym lists are the original's
defaults as transcribed in our compat preset.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.extract.loader import preset_data
from roadscene2vec.sources.original import read_clip, write_clip
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original.names import actor_kind_from_name
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Lane, LaneLayout, Waypoint

_PRESET = preset_data("compat")
ACTOR_NAMES = list(_PRESET["node_kinds"])
SYNONYMS = {kind: list(names) for kind, names in _PRESET["name_synonyms"].items()}
#: What the original should call each of our kinds (it has no truck/bus type; "TRUCK"/"BUS" are car synonyms).
EXPECTED = {"car": "car", "truck": "car", "bus": "car", "motorcycle": "moto", "bicycle": "bicycle"}


def spec_type(name: str) -> str:
    """The spec's rule; raises NameError like the original."""
    for kind in ACTOR_NAMES:
        if name == kind or name.lower() == kind:
            return kind
        for synonym in SYNONYMS.get(kind, []):
            if synonym in name or synonym in name.lower():
                return kind
    raise NameError(name)


def test_the_restated_rule_reproduces_the_reported_failures():
    assert spec_type("Tesla Model3") == "car"
    assert spec_type("Harley-Davidson Low Rider") == "moto"
    for bad in ("Delivery Van", "Truck", "Bus", "Mitsubishi Fusorosa"):
        with pytest.raises(NameError):
            spec_type(bad)


def _scene(tmp_path: Path, clip: Clip) -> dict:
    folder = write_clip(clip, tmp_path, replace=True)
    (scene,) = (folder / "scene_raw").glob("*.json")
    return json.loads(scene.read_text())


def _check_readable(frames: dict, clip: Clip) -> None:
    by_id = {fr.frame_index: fr for fr in clip.frames}
    for key, record in frames.items():
        frame = by_id[int(key)]
        ego = record["ego"]
        assert isinstance(ego["lane_idx"], int)
        for actor_id, item in record["actors"].items():
            actor = frame.actor(actor_id)
            assert spec_type(item["name"]) == EXPECTED[actor.kind.value], item["name"]
            assert actor_kind_from_name(item["name"], Where(), bucket="actors") is actor.kind
            assert isinstance(item["lane_idx"], int)
            same_plane = item["location"][:2] == ego["location"][:2]
            exact_same = actor.position_m[:2] == frame.ego.position_m[:2]
            assert not same_plane or exact_same, (item["location"], ego["location"])
        for actor_id, item in record["pedestrians"].items():
            assert actor_kind_from_name(item["name"], Where(), bucket="pedestrians") is ActorKind.PEDESTRIAN
            assert frame.actor(actor_id).kind is ActorKind.PEDESTRIAN


_NAMES = st.sampled_from(["", "Delivery Van", "Truck", "Bus", "Passenger Car", "Tesla Model3", "Kawasaki Ninja",
                          "Mitsubishi Fusorosa", "Carlamotors Carlacola", "Bh Crossbike", "x"])  # fmt: skip


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clip=strategies.clips(), names=st.lists(_NAMES, min_size=8, max_size=8))
def test_written_clips_follow_the_original_rules_and_read_back_exactly(tmp_path, clip, names):
    frames = []
    for fr in clip.frames:
        actors = tuple(
            Actor(a.actor_id, a.kind, a.position_m, a.heading_rad, name=names[i % len(names)], lane_index=a.lane_index)
            for i, a in enumerate(fr.actors)
        )
        frames.append(Frame(fr.frame_index, fr.timestamp_s, fr.ego, actors, fr.lights, fr.signs, fr.lanes))
    clip = Clip(clip.clip_id, tuple(frames), clip.frame_period_s, clip.labels)
    _check_readable(_scene(tmp_path, clip), clip)
    assert read_clip(tmp_path / clip.clip_id).frames == clip.frames


def _highway_frame(offsets: list[tuple[float, float]], kinds: list[ActorKind]) -> Frame:
    """Ego heading east at (10.4, 0.3) in lane 1 of three 3.5 m lanes; actors at ego + offset."""
    ego = Actor("ego", ActorKind.CAR, (10.4, 0.3, 0.0), 0.0, name="Ego Car")
    lanes = LaneLayout(tuple(Lane(i, Waypoint((10.0, 3.5 - 3.5 * i, 0.0))) for i in range(3)), 1)
    actors = tuple(
        Actor(f"v{i}", kind, (10.4 + dx, 0.3 + dy, 0.0), 0.0, name="Truck")
        for i, ((dx, dy), kind) in enumerate(zip(offsets, kinds, strict=True))
    )
    return Frame(0, 0.0, ego, actors, lanes=lanes)


def test_lane_index_is_derived_where_the_source_has_none(tmp_path):
    kinds = [ActorKind.TRUCK, ActorKind.BUS, ActorKind.CAR, ActorKind.MOTORCYCLE]
    frame = _highway_frame([(20.0, 3.4), (-15.0, -3.7), (30.0, 7.2), (5.0, 14.0)], kinds)
    record = _scene(tmp_path, Clip("3_x", (frame,)))["0"]
    lanes = {key: item["lane_idx"] for key, item in record["actors"].items()}
    assert record["ego"]["lane_idx"] == 1
    assert lanes == {"v0": 0, "v1": 2, "v2": -1, "v3": -3}  # beyond the layout: extended by the lane width
    names = {key: item["name"] for key, item in record["actors"].items()}
    assert names == {"v0": "Carlamotors Carlacola", "v1": "Mitsubishi Fusorosa BUS", "v2": "Tesla Model3",
                     "v3": "Harley-Davidson Low Rider"}  # fmt: skip
    assert [a.name for a in read_clip(tmp_path / "3_x").frames[0].actors] == ["Truck"] * 4


def test_truncation_never_puts_an_actor_on_the_ego(tmp_path):
    # 0.4 m ahead and 0.3 m to the right: truncated to the ego's integers without the fix.
    frame = _highway_frame([(0.4, -0.3), (-0.2, 0.0), (0.0, 0.0)], [ActorKind.CAR] * 3)
    record = _scene(tmp_path, Clip("4_x", (frame,)))["0"]
    ego = record["ego"]["location"]
    assert ego == [10, 0, 0]
    assert record["actors"]["v0"]["location"] == [11, 0, 0]  # moved toward its true side (+x)
    assert record["actors"]["v1"]["location"] == [9, 0, 0]
    assert record["actors"]["v2"]["location"] == ego  # exactly coincident: data, left as is
    back = read_clip(tmp_path / "4_x").frames[0]
    assert back == frame and math.isclose(back.actors[0].position_m[0], 10.8)
