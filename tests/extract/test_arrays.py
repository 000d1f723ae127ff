"""FrameBatch arrays and the extractor's entry points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import FrameBatch, GraphExtractor
from roadscene2vec.types import ActorKind, Clip, Frame, TrafficLight

from .scenes import car, ego, layout


def frames():
    first = Frame(10, 0.0, ego(5.0, 5.0, math.pi / 2), (car("1", 5.0, 8.0), car("2", 2.0, 5.0, kind=ActorKind.PEDESTRIAN)),
                  lights=(TrafficLight("7", (5.0, 20.0, 4.0)),), lanes=layout([1.75, -1.75], ego_lane=1))
    second = Frame(11, 0.1, ego(6.0, 5.0, math.pi / 2))
    return [first, second]


def test_padded_packed_slots(default_config):
    batch = FrameBatch.from_frames(frames(), default_config)
    assert batch.valid.tolist() == [[True, True, True, True], [True, False, False, False]]
    assert batch.num_entities.tolist() == [4, 1]
    assert batch.node_id[0].tolist() == ["ego", "car_1", "pedestrian_2", "light_7"]
    assert batch.node_id[1].tolist() == ["ego", "", "", ""]
    assert batch.kind[1].tolist() == [0, -1, -1, -1]
    assert np.allclose(batch.xy_ego_m[0, 1], [3.0, 0.0])  # 3 m ahead of an ego facing north
    assert np.allclose(batch.xy_ego_m[0, 2], [0.0, 3.0])  # 3 m to its left
    assert batch.lane_count.tolist() == [2, 0]
    assert np.allclose(batch.lane_center_y_m[0], [5.0, 5.0])  # layout centres, ego frame
    assert batch.ego_lane.tolist() == [1, -1]
    assert batch.carla is None


def test_compat_batches_keep_carla_coordinates(compat_config):
    batch = FrameBatch.from_frames(frames(), compat_config)
    assert batch.node_id[0].tolist() == ["ego", "car_1"]  # no pedestrians or lights in compat
    assert batch.carla is not None
    assert batch.carla.xyz_m[0, 1].tolist() == [5.0, -8.0, 0.0]  # y mirrored, snapped to integers
    assert batch.carla.yaw_term_deg[0, 0] == -90.0


def test_batch_from_another_config_is_refused(default_extractor, compat_config):
    batch = FrameBatch.from_frames(frames(), compat_config)
    with pytest.raises(ConfigError, match="built with config"):
        default_extractor.extract_batch(batch)


def test_empty_inputs(default_extractor, compat_extractor):
    for extractor in (default_extractor, compat_extractor):
        graphs = extractor.extract_frames([])
        assert graphs.num_frames == 0 and graphs.node_ptr.tolist() == [0] and graphs.edge_index.shape == (2, 0)
    lonely = default_extractor.extract_frames([Frame(0, 0.0, ego())]).frame(0)
    assert lonely.node_ids == ("ego", "lane_0", "road") and lonely.num_edges == 2


def test_extract_clip_and_frames_agree(default_extractor):
    clip = Clip("4_cutin", tuple(frames()))
    by_clip = default_extractor.extract_clip(clip)
    by_frames = default_extractor.extract_frames(clip.frames)
    assert by_clip.frame_index.tolist() == [10, 11]
    assert all(a.equals(b) for a, b in zip(by_clip.to_frame_graphs(), by_frames.to_frame_graphs(), strict=True))


def test_extractor_wants_a_config():
    with pytest.raises(ConfigError, match="ExtractionConfig"):
        GraphExtractor({"rules": "default"})  # type: ignore[arg-type]
