"""Box fitting (3-D footprint fitted to the box edges) and tracking/smoothing of image detections."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.detect.detections import Detections
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.box_fit import fit_boxes, project_boxes
from roadscene2vec.images.tracking import smooth_tracks, track_detections
from roadscene2vec.render import CameraModel

CAMERA = CameraModel()
BEV = CameraBev.from_camera_model(CAMERA)
SIZE = (CAMERA.width_px, CAMERA.height_px)
CAR = np.array([[4.5, 1.8, 1.5]])


def dets(boxes, labels, scores=None):
    boxes = np.asarray(boxes, dtype=np.float32).reshape(-1, 4)
    scores = np.ones(len(labels)) if scores is None else np.asarray(scores, dtype=np.float64)
    return Detections(boxes, tuple(labels), scores, SIZE)


# ------------------------------------------------------------------------------------ box fit

def test_projected_box_matches_the_camera_model_projection():
    from roadscene2vec.types import Actor, ActorKind

    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    corners = np.array([[30 + sx * 2.25, -3.5 + sy * 0.9, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, 1.5)])
    px, _ = CAMERA.project(ego, corners)
    expected = [*px.min(axis=0), *px.max(axis=0)]
    assert project_boxes(BEV, np.array([[30.0, -3.5]]), CAR, 0.0)[0] == pytest.approx(expected, abs=0.05)


def test_box_behind_the_camera_is_nan():
    assert np.isnan(project_boxes(BEV, np.array([[-10.0, 0.0]]), CAR, 0.0)).all()


@settings(max_examples=40, deadline=None)
@given(x=st.floats(12.0, 70.0), y=st.floats(-7.0, 7.0), dx=st.floats(-3.0, 3.0), dy=st.floats(-0.6, 0.6))
def test_fit_recovers_the_centre_of_an_exact_box(x, y, dx, dy):
    true = np.array([[x, y]])
    box = project_boxes(BEV, true, CAR, 0.0)
    if not ((box[0, 0] > 2) & (box[0, 2] < SIZE[0] - 3) & (box[0, 3] < SIZE[1] - 3)):
        return  # cut by the border: not refined (tested below)
    start = true + [[dx * x / 70.0, dy]]  # start errors grow with distance, as the footprint estimate's do
    fitted = fit_boxes(box, SIZE, BEV, CAR, start)
    assert np.abs(fitted - true).max() <= np.abs(start - true).max() + 1e-6
    assert fitted[0] == pytest.approx(true[0], abs=0.05 + 0.01 * x)


def test_box_cut_by_the_border_keeps_its_start():
    true = np.array([[4.0, 3.6]])
    box = project_boxes(BEV, true, CAR, 0.0)
    box[0, 0] = 0.0  # clipped at the left border
    start = true + [[1.0, 0.3]]
    assert fit_boxes(box, SIZE, BEV, CAR, start) == pytest.approx(start)


def test_fit_that_contradicts_the_bottom_edge_is_rejected():
    # A car crossing the road (heading 90 deg) is 4.5 m wide in the image: fitting an aligned car
    # to its box would pull it much closer, far more than its bottom edge allows (at 20 m one
    # bottom-row pixel is about 0.6 m here; the fit would move it 6 m).
    true = np.array([[20.0, 0.0]])
    box = project_boxes(BEV, true, CAR, np.pi / 2)
    start = true.copy()
    assert fit_boxes(box, SIZE, BEV, CAR, start) == pytest.approx(start)
    loose = fit_boxes(box, SIZE, BEV, CAR, start, max_bottom_px=1e6, slack_m=1e6)
    assert abs(loose[0, 0] - true[0, 0]) > 3.0  # what the check prevents


# ------------------------------------------------------------------------------------ tracking

def test_overlapping_boxes_of_the_same_kind_keep_their_track():
    f0 = dets([[100, 100, 150, 140], [300, 100, 340, 130]], ["car", "truck"])
    f1 = dets([[305, 101, 345, 131], [104, 100, 154, 141]], ["truck", "car"])
    f2 = dets([[108, 100, 158, 141], [500, 100, 520, 120]], ["car", "car"])  # the truck left, a new car came
    ids = track_detections([f0, f1, f2])
    assert ids[1].tolist() == [ids[0][1], ids[0][0]]
    assert ids[2][0] == ids[0][0]
    assert ids[2][1] not in set(ids[0].tolist()) | set(ids[1].tolist())


def test_another_kind_or_no_overlap_starts_a_new_track():
    f0 = dets([[100, 100, 150, 140]], ["car"])
    ids = track_detections([f0, dets([[100, 100, 150, 140]], ["truck"]), dets([[400, 100, 450, 140]], ["truck"])])
    assert len({int(i[0]) for i in ids}) == 3


def test_two_detections_never_share_a_track():
    # Two boxes both overlap the one box of the previous frame: the more confident one continues it.
    f0 = dets([[100, 100, 150, 140]], ["car"])
    f1 = dets([[100, 100, 148, 140], [102, 100, 150, 140]], ["car", "car"], scores=[0.6, 0.9])
    ids = track_detections([f0, f1])
    assert ids[1][1] == ids[0][0] and ids[1][0] != ids[0][0]


# ------------------------------------------------------------------------------------ smoothing

@settings(max_examples=30, deadline=None)
@given(x0=st.floats(5, 80), vx=st.floats(-10, 10), y0=st.floats(-8, 8), vy=st.floats(-2, 2),
       frames=st.integers(3, 12))
def test_constant_velocity_is_left_unchanged(x0, vx, y0, vy, frames):
    t = np.arange(frames) * 0.1
    xy = [np.array([[x0 + vx * tt, y0 + vy * tt]]) for tt in t]
    ids = [np.array([7]) for _ in t]
    out = smooth_tracks(xy, ids, t.tolist())
    for a, b in zip(out, xy, strict=True):
        assert a == pytest.approx(b, abs=1e-6)


def test_noise_is_averaged_out_and_short_tracks_are_kept():
    rng = np.random.default_rng(0)
    t = np.arange(40) * 0.1
    truth = np.stack([50 + 3 * t, -3.5 + 0 * t], axis=1)
    noisy = truth + rng.normal(0, [1.5, 0.2], truth.shape)
    xy = [np.array([noisy[k], [9.0, 9.0] if k < 2 else [np.nan, np.nan]]) for k in range(len(t))]
    ids = [np.array([1, 2]) for _ in t]  # track 2: seen twice, then dropped (NaN)
    out = smooth_tracks(xy, ids, t.tolist())
    smoothed = np.array([o[0] for o in out])
    assert np.abs(smoothed - truth).mean() < 0.7 * np.abs(noisy - truth).mean()
    assert out[0][1] == pytest.approx([9.0, 9.0]) and np.isnan(out[5][1]).all()
    assert smooth_tracks(xy, ids, t.tolist(), half_window=0)[3] == pytest.approx(xy[3], nan_ok=True)
