"""Velocities of image tracks, the ego's recorded speed, and the timing relations they give image graphs."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures.images_synthetic import LANE_M, write_generated_clip
from roadscene2vec.detect.detectors import OracleDetector
from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.images.bev_loader import load_bev
from roadscene2vec.images.ego_speed import METADATA_KEY, ego_motion_for, recorded_ego_motion
from roadscene2vec.images.pipeline import ImageSource, read_image_clip, run_image_clip
from roadscene2vec.images.to_frames import ToFramesConfig
from roadscene2vec.images.tracking import track_velocities
from roadscene2vec.types import Actor, ActorKind, Frame, velocity_known

EGO_SPEED_MPS = 25.0
CLOSING_MPS = 8.0
START_M = 26.0  # the car ahead's centre at t = 0, ego frame
REACH_M = (4.6 + 4.5) / 2  # half lengths of the ego and the car: bumpers touch at dx = 4.55 m
DT_S = 0.1


# ------------------------------------------------------------------------ track velocities

def _one_track(xy: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """One detection per frame, all of track 0: positions ``[F, 2]``."""
    return [p.reshape(1, 2) for p in xy], [np.zeros(1, dtype=np.int64) for _ in xy]


def test_constant_velocity_track_gives_its_velocity():
    t = DT_S * np.arange(12)
    xy = np.column_stack([20.0 + 3.0 * t, 1.0 - 0.5 * t])
    positions, ids = _one_track(xy)
    out = track_velocities(positions, ids, t.tolist(), half_window=4)
    assert np.vstack(out) == pytest.approx(np.tile([3.0, -0.5], (12, 1)), abs=1e-9)


def test_two_tracks_in_the_same_frames_keep_their_own_velocities():
    t = DT_S * np.arange(6)
    positions = [np.array([[10.0 + 2.0 * s, 0.0], [40.0 - 5.0 * s, 3.6]]) for s in t]
    ids = [np.array([7, 3], dtype=np.int64) for _ in t]
    out = track_velocities(positions, ids, t.tolist())
    for frame in out:
        assert frame == pytest.approx(np.array([[2.0, 0.0], [-5.0, 0.0]]), abs=1e-9)


def test_short_track_and_sparse_windows_have_unknown_velocity():
    t = (DT_S * np.arange(8)).tolist()
    # Track 0 is seen twice, track 1 in every frame but with most positions dropped (NaN).
    positions, ids = [], []
    for f in range(8):
        xy = [[30.0 + f, 0.0]] if f < 2 else []
        tracks = [0] if f < 2 else []
        xy.append([50.0, 2.0] if f in (0, 7) else [math.nan, math.nan])
        tracks.append(1)
        positions.append(np.array(xy, dtype=np.float64))
        ids.append(np.array(tracks, dtype=np.int64))
    out = track_velocities(positions, ids, t, half_window=4, min_samples=3)
    assert all(np.isnan(frame).all() for frame in out)
    # Two positions are enough when asked for: track 0 moves 1 m per frame.
    two = track_velocities(positions, ids, t, half_window=4, min_samples=2)
    assert two[0][0] == pytest.approx([10.0, 0.0])


def test_track_velocity_arguments_are_checked():
    with pytest.raises(ValueError, match="half_window"):
        track_velocities([], [], [], half_window=0)
    with pytest.raises(ValueError, match="min_samples"):
        track_velocities([], [], [], min_samples=1)


@settings(max_examples=60, deadline=None)
@given(vx=st.floats(-30.0, 30.0), vy=st.floats(-3.0, 3.0), frames=st.integers(3, 20),
       half_window=st.integers(1, 6), noise_m=st.floats(0.0, 0.5), seed=st.integers(0, 2**31 - 1))
def test_velocity_error_under_bounded_noise_is_bounded(vx, vy, frames, half_window, noise_m, seed):
    """Constant motion plus position noise within +-noise_m: the least-squares slope of ``m`` evenly
    spaced samples is off by at most ``noise_m * sum|t - mean| / sum (t - mean)^2``; the fewest
    samples a window holds is ``min(frames, half_window + 1)`` (at the clip's ends)."""
    rng = np.random.default_rng(seed)
    t = DT_S * np.arange(frames)
    xy = np.column_stack([12.0 + vx * t, -2.0 + vy * t]) + rng.uniform(-noise_m, noise_m, (frames, 2))
    positions, ids = _one_track(xy)
    out = np.vstack(track_velocities(positions, ids, t.tolist(), half_window=half_window, min_samples=2))
    m = min(frames, half_window + 1)
    centred = DT_S * np.arange(m) - DT_S * (m - 1) / 2
    bound = noise_m * np.abs(centred).sum() / (centred**2).sum()
    assert np.abs(out - [vx, vy]).max() <= bound + 1e-7


def test_to_frames_config_checks_the_velocity_fields():
    with pytest.raises(ConfigError, match="velocity_frames"):
        ToFramesConfig(velocity_frames=-1)
    with pytest.raises(ConfigError, match="velocity_min_samples"):
        ToFramesConfig(velocity_min_samples=1)
    with pytest.raises(ConfigError, match="ego_speed"):
        ImageSource("oracle", ego_speed="gps")  # type: ignore[arg-type]


# ------------------------------------------------------------------------ a car closing in the ego lane

def _closing_scene(num_frames: int) -> list[Frame]:
    """Ego at 25 m/s in the middle lane; a car ahead in its lane at 17 m/s (closing at 8 m/s), and
    one in the left lane at the ego's speed."""
    frames = []
    for f in range(num_frames):
        t = DT_S * f
        ego = Actor("ego", ActorKind.CAR, (EGO_SPEED_MPS * t, 0.0, 0.0), 0.0, velocity_mps=(EGO_SPEED_MPS, 0.0, 0.0),
                    size_m=(4.6, 1.9, 1.5), lane_index=1)
        lead_speed = EGO_SPEED_MPS - CLOSING_MPS
        lead = Actor("v0", ActorKind.CAR, (START_M + lead_speed * t, 0.0, 0.0), 0.0,
                     velocity_mps=(lead_speed, 0.0, 0.0), size_m=(4.5, 1.8, 1.5), lane_index=1)
        beside = Actor("v1", ActorKind.CAR, (40.0 + EGO_SPEED_MPS * t, LANE_M, 0.0), 0.0,
                       velocity_mps=(EGO_SPEED_MPS, 0.0, 0.0), size_m=(4.5, 1.8, 1.5), lane_index=0)
        frames.append(Frame(f, t, ego, (lead, beside)))
    return frames


def _ego_edges(graphs, relations, node: str) -> dict[int, set[str]]:
    """Frame number -> the relations from the ego to ``node``."""
    out: dict[int, set[str]] = {}
    for k in range(graphs.num_frames):
        g = graphs.frame(k)
        rels = set()
        for e in range(g.edge_type.shape[0]):
            src, dst = (g.node_ids[i] for i in g.edge_index[:, e])
            if src == "ego" and dst == node:
                rels.add(relations[int(g.edge_type[e])])
        out[int(g.frame_index)] = rels
    return out


def _expected_ttc(frame: int) -> str:
    ttc = (START_M - CLOSING_MPS * DT_S * frame - REACH_M) / CLOSING_MPS
    return "TTC_Critical" if ttc < 1.5 else "TTC_Short" if ttc < 3.0 else "TTC_Long"


@pytest.fixture(scope="module")
def closing_clip(tmp_path_factory):
    return write_generated_clip(tmp_path_factory.mktemp("closing"), 3, _closing_scene(15))


@pytest.mark.parametrize("preset", ["risk", "risk-path"])
def test_car_closing_in_the_ego_lane_gets_the_right_ttc_bin(closing_clip, preset):
    config = load_extraction_config(preset=preset)
    result = run_image_clip(closing_clip, OracleDetector(), load_bev(closing_clip), GraphExtractor(config))
    assert result.ego_speed == "recorded"
    frame = result.scene_frames[7]
    assert frame.ego.velocity_mps == pytest.approx((EGO_SPEED_MPS, 0.0, 0.0))
    lead = frame.actor("v0")
    assert lead.velocity_mps[:2] == pytest.approx((EGO_SPEED_MPS - CLOSING_MPS, 0.0), abs=0.3)
    edges = _ego_edges(result.graphs, list(config.relations), "car_v0")
    for f in (0, 7, 14):  # TTC 2.68 s, 1.98 s, 1.28 s: away from the 1.5 / 3 s bounds
        ttc = {r for r in edges[f] if r.startswith("TTC")}
        assert ttc == {_expected_ttc(f)}, (f, edges[f])
    # Headway 21.45 m / 25 m/s = 0.86 s at frame 0 (bins 0.5 / 1 / 2 / 3 s).
    assert {r for r in edges[0] if r.startswith("Headway")} == {"Headway_Short"}
    beside = _ego_edges(result.graphs, list(config.relations), "car_v1")
    assert not any(r.startswith(("TTC", "Headway")) for rels in beside.values() for r in rels)


def test_without_the_ego_speed_ttc_stays_and_headway_goes(closing_clip):
    config = load_extraction_config(preset="risk")
    result = run_image_clip(closing_clip, OracleDetector(), load_bev(closing_clip), GraphExtractor(config),
                            ego_speed="none")
    assert result.ego_speed == "none"
    frame = result.scene_frames[7]
    assert not velocity_known(frame.ego)
    assert frame.actor("v0").velocity_mps[:2] == pytest.approx((-CLOSING_MPS, 0.0), abs=0.3)  # relative
    edges = _ego_edges(result.graphs, list(config.relations), "car_v0")
    for f in (0, 7, 14):
        assert {r for r in edges[f] if r.startswith("TTC")} == {_expected_ttc(f)}
        assert not any(r.startswith("Headway") for r in edges[f])


def test_track_too_short_for_a_velocity_gets_no_timing_edge(tmp_path):
    folder = write_generated_clip(tmp_path, 4, _closing_scene(2))  # 2 frames: fewer than 3 positions
    config = load_extraction_config(preset="risk")
    result = run_image_clip(folder, OracleDetector(), load_bev(folder), GraphExtractor(config))
    assert all(not velocity_known(f.actor("v0")) for f in result.scene_frames)
    assert all(velocity_known(f.ego) for f in result.scene_frames)  # the recorded speed
    edges = _ego_edges(result.graphs, list(config.relations), "car_v0")
    assert len(edges) == 2 and all("car_v0" in result.graphs.frame(k).node_ids for k in range(2))  # still a node
    assert not any(r.startswith(("TTC", "Headway")) for rels in edges.values() for r in rels)


# ------------------------------------------------------------------------ the recorded ego state

def test_recorded_ego_motion_reads_speed_and_yaw_rate(closing_clip):
    motion = recorded_ego_motion(closing_clip)
    assert sorted(motion) == list(range(15))
    assert all(v == pytest.approx(EGO_SPEED_MPS) and w == pytest.approx(0.0) for v, w in motion.values())
    picked = ego_motion_for(closing_clip, [3, 99], "auto")
    assert picked.source == "recorded" and picked.speeds_mps is not None
    assert picked.speeds_mps[0] == pytest.approx(EGO_SPEED_MPS) and math.isnan(picked.speeds_mps[1])


def test_clip_without_a_recorded_state(tmp_path):
    folder = write_generated_clip(tmp_path, 5, _closing_scene(4))
    shutil.rmtree(folder / "scene_raw")
    assert ego_motion_for(folder, [0, 1], "auto").source == "none"
    with pytest.raises(SourceFormatError, match="scene_raw"):
        ego_motion_for(folder, [0, 1], "recorded")
    clip = read_image_clip(folder, ImageSource("oracle"))
    assert clip.metadata[METADATA_KEY] == "none"
    assert all(not velocity_known(f.ego) for f in clip.frames)


def test_store_reader_records_which_ego_speed_a_clip_got(closing_clip):
    clip = read_image_clip(closing_clip, ImageSource("oracle"))
    assert clip.metadata[METADATA_KEY] == "recorded"
    assert ImageSource("oracle").provenance()["ego_speed"] == "auto"
    assert read_image_clip(closing_clip, ImageSource("oracle", ego_speed="none")).metadata[METADATA_KEY] == "none"
