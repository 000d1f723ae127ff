"""Property tests: for random scenes the boxes are well formed whatever the geometry."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from render_scenes import ego, straight_road

from roadscene2vec.render import CameraModel, render_camera
from roadscene2vec.render.example_scenes import SIZES
from roadscene2vec.types import Actor, ActorKind, Frame

ROAD = straight_road()
CAMERA = CameraModel(width_px=320, height_px=180, pitch_rad=0.05)

actors = st.lists(
    st.tuples(
        st.sampled_from(list(ActorKind)),
        st.floats(-20.0, 80.0), st.floats(-15.0, 15.0), st.floats(-math.pi, math.pi),
    ),
    max_size=8,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(actors, st.floats(-math.pi, math.pi))
def test_boxes_lie_in_the_image_with_fractions_in_range(specs, heading):
    me = ego(0.0, 0.0, heading)
    c, s = math.cos(heading), math.sin(heading)
    cast = tuple(
        # Positions are given in the ego frame, so the scene turns with the ego.
        Actor(f"a{i}", kind, (c * x - s * y, s * x + c * y, 0.0), heading + yaw, size_m=SIZES[kind])
        for i, (kind, x, y, yaw) in enumerate(specs)
    )
    render = render_camera(Frame(0, 0.0, me, cast), ROAD, CAMERA)
    assert render.image.shape == (180, 320, 3)
    distances = [b.distance_m for b in render.boxes]
    assert distances == sorted(distances)
    for box in render.boxes:
        x0, y0, x1, y1 = box.xyxy_px
        assert 0.0 <= x0 <= x1 <= 319.0 and 0.0 <= y0 <= y1 <= 179.0
        assert 0.0 <= box.occlusion <= 1.0 and 0.0 <= box.truncation <= 1.0
        assert np.isfinite(box.distance_m) and box.distance_m > 0
