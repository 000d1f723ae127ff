"""write_clip -> read_clip returns the same clip (hypothesis), and the written files keep the
original schema so the original tool could read them."""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures.original_strategies import clips
from roadscene2vec.sources.original import read_clip, read_sidecar, write_clip
from roadscene2vec.sources.original.coords import (
    angular_velocity_to_carla,
    angular_velocity_to_world,
    carla_to_world,
    heading_rad_to_yaw_deg,
    world_to_carla,
    yaw_deg_to_heading_rad,
)
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(clip=clips())
def test_write_read_roundtrip_is_exact(clip: Clip):
    with tempfile.TemporaryDirectory() as root:
        folder = write_clip(clip, Path(root))
        back = read_clip(folder)
    assert back == clip


@settings(max_examples=20, deadline=None)
@given(clip=clips())
def test_rewriting_a_read_clip_gives_identical_files(clip: Clip):
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        first = write_clip(clip, Path(a))
        second = write_clip(read_clip(first), Path(b))
        names = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
        assert names == sorted(p.relative_to(second) for p in second.rglob("*") if p.is_file())
        for name in names:
            assert (first / name).read_bytes() == (second / name).read_bytes(), name


@given(vector=st.tuples(*[st.floats(-1e6, 1e6)] * 3))
def test_coordinate_maps_invert_each_other(vector):
    assert world_to_carla(carla_to_world(vector)) == vector
    assert carla_to_world(vector)[1] == -vector[1]
    back = angular_velocity_to_world(angular_velocity_to_carla(vector))
    assert back == pytest.approx(vector, rel=1e-12, abs=1e-9)


def test_yaw_heading_closed_form():
    # CARLA yaw grows clockwise seen from above; our heading counter-clockwise.
    assert yaw_deg_to_heading_rad(90.0) == -math.pi / 2
    assert yaw_deg_to_heading_rad(-90.0) == math.pi / 2
    assert heading_rad_to_yaw_deg(math.pi / 2) == -90.0
    assert heading_rad_to_yaw_deg(3 * math.pi / 2) == 90.0  # wrapped to [-180, 180]


def _clip(**labels) -> Clip:
    ego = Actor("ego", ActorKind.CAR, (10.7, -20.2, 0.4), math.radians(30), (3.9, -4.6, 0.0), lane_index=1)
    van = Actor("12", ActorKind.BUS, (-5.5, 3.3, 0.0), math.pi, angular_velocity_radps=(0.0, 0.0, 0.5))
    walker = Actor("13", ActorKind.PEDESTRIAN, (1.0, 2.0, 0.0), 0.0)
    frames = tuple(Frame(50 + i, 0.1 * i, ego, (walker, van)) for i in range(3))
    return Clip("3_cutin", frames, 0.1, Labels(**labels) if labels else Labels(), {"town": "Town04"})


def test_written_frame_json_keeps_the_original_schema(tmp_path):
    folder = write_clip(_clip(risk_mean=4.0, risk_count=2), tmp_path)
    files = list((folder / "scene_raw").iterdir())
    assert [p.name for p in files] == ["50-52.json"]
    frames = json.loads(files[0].read_text())
    assert list(frames) == ["50", "51", "52"]
    frame = frames["50"]
    assert set(frame) == {"ego", "actors", "pedestrians", "trafficlights", "signs", "lane"}
    ego = frame["ego"]
    # Integers truncated toward zero, CARLA left-handed frame, yaw first, km/h speed.
    assert ego["location"] == [10, 20, 0]
    assert ego["rotation"] == [-30, 0, 0]
    assert ego["velocity"] == [3, 4, 0]
    assert ego["velocity_abs"] == int(3.6 * math.hypot(3.9, 4.6))
    assert ego["lane_idx"] == 1 and ego["name"]
    assert list(frame["actors"]) == ["12"] and list(frame["pedestrians"]) == ["13"]
    assert frame["actors"]["12"]["ang_velocity"] == [0, 0, int(-math.degrees(0.5))]
    assert frame["lane"] is None
    assert (folder / "label.txt").read_text().strip() == "1.0, 2"
    assert (folder / "ignore.txt").read_text().strip() == "0"
    assert json.loads((folder / "metadata.txt").read_text()) == {"town": "Town04"}


def test_actor_order_survives_the_split_into_actors_and_pedestrians(tmp_path):
    clip = _clip()
    back = read_clip(write_clip(clip, tmp_path))
    assert [a.actor_id for a in back.frames[0].actors] == ["13", "12"]


def test_unrated_clip_has_no_label_file(tmp_path):
    folder = write_clip(_clip(), tmp_path)
    assert not (folder / "label.txt").exists()
    assert read_clip(folder).labels.is_rated is False


def test_images_sidecars_and_extra_views(tmp_path):
    clip = _clip()
    rng = np.random.default_rng(0)
    images = {i: rng.integers(0, 256, (12, 20, 3), dtype=np.uint8) for i in (50, 51, 52)}
    top = {50: np.zeros((5, 5, 3), np.uint8)}
    folder = write_clip(
        clip, tmp_path, images=images, extra_images={"topdown_images": top},
        sidecars={"scenario": {"kind": "cut-in", "ttc_s": [1.5, 2.0]}}, image_format="png",
    )  # fmt: skip
    back = read_clip(folder)
    assert sorted(back.image_paths) == [50, 51, 52]
    for frame, path in back.image_paths.items():
        assert path.name == f"{frame:08d}.png"
        np.testing.assert_array_equal(cv2.imread(str(path)), images[frame])  # PNG is lossless
    assert (folder / "topdown_images" / "00000050.png").is_file()
    assert read_sidecar(folder, "scenario") == {"kind": "cut-in", "ttc_s": [1.5, 2.0]}
    assert read_sidecar(folder, "absent") is None
    assert dataclasses.replace(back, image_paths={}) == clip


def test_jpeg_images_and_copied_files(tmp_path):
    clip = _clip()
    gray = np.full((16, 16, 3), 100, np.uint8)
    first = write_clip(clip, tmp_path / "a", images={50: gray}, jpeg_quality=95)
    decoded = cv2.imread(str(first / "raw_images" / "00000050.jpg"))
    assert np.abs(decoded.astype(int) - 100).max() <= 2
    # images=None copies the files of clip.image_paths.
    second = write_clip(read_clip(first), tmp_path / "b")
    assert (second / "raw_images" / "00000050.jpg").read_bytes() == (
        first / "raw_images" / "00000050.jpg"
    ).read_bytes()


def test_encoded_images_are_written_as_they_are(tmp_path):
    from roadscene2vec.errors import ValidationError
    from roadscene2vec.sources.original import EncodedImage

    clip = _clip()
    rng = np.random.default_rng(1)
    pixels = {i: rng.integers(0, 256, (12, 20, 3), dtype=np.uint8) for i in (50, 51, 52)}
    from_arrays = write_clip(clip, tmp_path / "arrays", images=pixels, extra_images={"topdown_images": pixels},
                             jpeg_quality=85)
    encoded = {i: EncodedImage.encode(image, "jpg", 85) for i, image in pixels.items()}
    from_bytes = write_clip(clip, tmp_path / "bytes", images=encoded, extra_images={"topdown_images": encoded})
    for name in ("raw_images", "topdown_images"):
        files = sorted(p.name for p in (from_bytes / name).iterdir())
        assert files == ["00000050.jpg", "00000051.jpg", "00000052.jpg"]
        for file in files:  # byte for byte what encoding the arrays in write_clip gives
            assert (from_bytes / name / file).read_bytes() == (from_arrays / name / file).read_bytes()
    png = write_clip(clip, tmp_path / "png", images={50: EncodedImage.encode(pixels[50], "png", 0)})
    assert (png / "raw_images" / "00000050.png").is_file()  # an encoded image keeps its own format
    with pytest.raises(ValidationError, match="expected the bytes of a PNG file"):
        EncodedImage(encoded[50].data, "png")
    with pytest.raises(ValidationError, match="image_format"):
        EncodedImage(encoded[50].data, "gif")
