"""Bad input -> a typed error naming the file, the frame, the key, what was expected and found."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fixtures import original_builders as builders
from roadscene2vec.errors import SchemaVersionError, SourceFormatError, ValidationError
from roadscene2vec.sources.original import read_clip, write_clip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame

SCENE = "scene_raw/1000-1002.json"


def _edit(folder: Path, change) -> Path:
    """Apply ``change`` to the decoded frames of the newer fixture clip and write them back."""
    path = folder / SCENE
    frames = json.loads(path.read_text())
    change(frames)
    path.write_text(json.dumps(frames))
    return path


def _error(folder: Path) -> SourceFormatError:
    with pytest.raises(SourceFormatError) as info:
        read_clip(folder)
    return info.value


def _assert_names(exc: SourceFormatError, path: Path, frame=None, key=None, *found: str) -> None:
    assert exc.path == path
    assert exc.frame == frame
    assert exc.key == key
    text = str(exc)
    assert str(path) in text
    if frame is not None:
        assert f"frame {frame}" in text
    if key is not None:
        assert repr(key) in text
    for part in found:
        assert part in text, (part, text)


def test_malformed_json_names_file_line_and_column(newer_clip):
    path = newer_clip / SCENE
    path.write_text('{"1000": {"ego": [1, 2,, 3]}}')
    exc = _error(newer_clip)
    _assert_names(exc, path, None, None, "malformed JSON", "line 1", "column")


def test_truncated_json(newer_clip):
    path = newer_clip / SCENE
    path.write_text(path.read_text()[:-40])
    _assert_names(_error(newer_clip), path, None, None, "malformed JSON")


@pytest.mark.parametrize(
    ("change", "frame", "key", "found"),
    [
        (lambda fr: fr["1001"].pop("ego"), 1001, "ego", "missing key"),
        (lambda fr: fr["1000"].pop("signs"), 1000, "signs", "missing key"),
        (lambda fr: fr["1002"]["actors"]["301"].pop("location"), 1002, "actors.301.location", "missing key"),
        (lambda fr: fr["1000"]["ego"].update(location="here"), 1000, "ego.location", "found str 'here'"),
        (lambda fr: fr["1000"]["ego"].update(rotation=[90, 0]), 1000, "ego.rotation", "found 2 items"),
        (lambda fr: fr["1001"]["ego"].update(lane_idx="1"), 1001, "ego.lane_idx", "expected an integer"),
        (lambda fr: fr["1001"]["ego"].update(velocity=[True, 0, 0]), 1001, "ego.velocity[0]", "found bool"),
        (lambda fr: fr["1000"].update(actors=[]), 1000, "actors", "expected a JSON object"),
        (lambda fr: fr["1000"]["lane"].pop("ego_lane_idx"), 1000, "lane.ego_lane_idx", "missing key"),
        (lambda fr: fr["1000"]["lane"].update(ego_lane_idx=7), 1000, "lane.ego_lane_idx", "found 7"),
        (lambda fr: fr["1000"]["lane"]["lanes"][1]["curr"][0].update(lane_width="wide"), 1000,
         "lane.lanes[1].curr[0].lane_width", "expected a number"),
        (lambda fr: fr["1000"].update(lane={"foo": 1}), 1000, "lane", "found keys ['foo']"),
        (lambda fr: fr["1000"]["signs"]["601"].update(name=None), 1000, "signs.601.name", "expected a string"),
    ],
)  # fmt: skip
def test_missing_and_mistyped_keys(newer_clip, change, frame, key, found):
    path = _edit(newer_clip, change)
    _assert_names(_error(newer_clip), path, frame, key, found)


@pytest.mark.parametrize(
    ("text_change", "frame", "key"),
    [
        (lambda t: t.replace('"location": [100, 50, 0]', '"location": [NaN, 50, 0]', 1), 1000, "ego.location[0]"),
        (lambda t: t.replace('"velocity": [0, 10, 0]', '"velocity": [0, Infinity, 0]', 1), 1000, "ego.velocity[1]"),
        (lambda t: t.replace('"lane_width": 3.5', '"lane_width": -Infinity', 1), 1000,
         "lane.lanes[0].curr[0].lane_width"),
    ],
)  # fmt: skip
def test_nan_and_inf_are_rejected(newer_clip, text_change, frame, key):
    path = newer_clip / SCENE
    path.write_text(text_change(path.read_text()))
    _assert_names(_error(newer_clip), path, frame, key, "finite")


def test_duplicate_frame_number_in_one_file(newer_clip):
    path = newer_clip / SCENE
    record = json.dumps(builders.newer_frame(0))
    path.write_text(f'{{"1000": {record}, "1001": {record}, "1000": {record}}}')
    _assert_names(_error(newer_clip), path, 1000, None, "duplicate frame number")


def test_frame_number_written_twice_differently(newer_clip):
    path = newer_clip / SCENE
    record = json.dumps(builders.newer_frame(0))
    path.write_text(f'{{"7": {record}, "07": {record}}}')
    _assert_names(_error(newer_clip), path, 7, None, "appears twice")


def test_duplicate_frame_across_txt_files(oldest_clip):
    extra = oldest_clip / "scene_raw" / "101-102.txt"
    extra.write_text(json.dumps({"101": builders.oldest_frame(1)}))
    exc = _error(oldest_clip)
    _assert_names(exc, extra, 101, None, "duplicate frame number", "100-101.txt")


def test_duplicate_actor_id(newer_clip):
    path = newer_clip / SCENE
    text = path.read_text().replace('"302": {', '"301": {', 1)
    path.write_text(text)
    _assert_names(_error(newer_clip), path, 1000, "actors.301", "duplicate actor id")


def test_non_integer_frame_key(newer_clip):
    path = _edit(newer_clip, lambda fr: fr.update(first=fr.pop("1000")))
    _assert_names(_error(newer_clip), path, None, "first", "expected frame numbers")


@pytest.mark.parametrize("content", ["{}", "[]"])
def test_empty_or_non_object_clip(newer_clip, content):
    path = newer_clip / SCENE
    path.write_text(content)
    exc = _error(newer_clip)
    assert exc.path == path and ("empty clip" in str(exc) or "expected a JSON object" in str(exc))


def test_no_frame_files_and_no_scene_raw(newer_clip):
    (newer_clip / SCENE).unlink()
    _assert_names(_error(newer_clip), newer_clip / "scene_raw", None, None, "found none")
    (newer_clip / "scene_raw").rmdir()
    _assert_names(_error(newer_clip), newer_clip / "scene_raw", None, None, "missing scene_raw")


def test_ambiguous_scene_raw(newer_clip):
    other = newer_clip / "scene_raw" / "2000-2001.json"
    other.write_text("{}")
    _assert_names(_error(newer_clip), newer_clip / "scene_raw", None, None, "found 2")
    other.rename(newer_clip / "scene_raw" / "1-2.txt")
    _assert_names(_error(newer_clip), newer_clip / "scene_raw", None, None, "found both")


@pytest.mark.parametrize(
    ("name", "found"),
    [("Traffic Light", "scene object"), ("", "display name"), ("1234", "display name"), (5, "found 5")],
)
def test_untypable_actor_names(newer_clip, name, found):
    path = _edit(newer_clip, lambda fr: fr["1001"]["actors"]["302"].update(name=name))
    _assert_names(_error(newer_clip), path, 1001, "actors.302.name", found)


@pytest.mark.parametrize(
    ("filename", "content", "found"),
    [
        ("00001000.jpg", builders.JPEG_BYTES[:-30], "truncated JPEG"),
        ("00001001.jpg", b"", "empty file"),
        ("00001002.jpg", b"GIF89a not an image at all", "47 49 46 38"),
        ("00001001.png", builders.PNG_BYTES[:-5], "truncated PNG"),
    ],
)
def test_unreadable_images(newer_clip, filename, content, found):
    path = newer_clip / "raw_images" / filename
    for old in (newer_clip / "raw_images").glob(f"{path.stem}.*"):
        old.unlink()
    path.write_bytes(content)
    _assert_names(_error(newer_clip), path, None, None, found)


@pytest.mark.parametrize(
    ("filename", "frame", "found"),
    [("cover.jpg", None, "integer frame number"), ("00001000.gif", 1000, "extension '.gif'"),
     ("1000.png", 1000, "two images for frame 1000")],
)  # fmt: skip
def test_bad_image_names(newer_clip, filename, frame, found):
    path = newer_clip / "raw_images" / filename
    path.write_bytes(builders.PNG_BYTES)
    _assert_names(_error(newer_clip), path, frame, None, found)


@pytest.mark.parametrize(
    ("text", "key", "found"),
    [("", "avg", "empty file"), ("risky, 2", "avg", "'risky, 2'"), ("nan, 1", "avg", "finite"),
     ("2.5, 1", "avg", "-2..2"), ("0.5, 0", "count", "'0'"), ("0.5, two", "count", "'two'")],
)  # fmt: skip
def test_bad_label_file(newer_clip, text, key, found):
    path = newer_clip / "label.txt"
    path.write_text(text)
    _assert_names(_error(newer_clip), path, None, key, found)


@pytest.mark.parametrize("text", ["yes", "", "0.5"])
def test_bad_ignore_file(newer_clip, text):
    path = newer_clip / "ignore.txt"
    path.write_text(text)
    _assert_names(_error(newer_clip), path, None, None, "expected an integer")


@pytest.mark.parametrize(
    ("text", "key", "found"),
    [("not a dict", None, "neither"), ("[1, 2]", None, "expected a dict, found list"),
     ('{"wetness": NaN}', "wetness", "finite"), ('{"a": {"b": 1, "b": 2}}', "a.b", "repeated")],
)  # fmt: skip
def test_bad_metadata(newer_clip, text, key, found):
    path = newer_clip / "metadata.txt"
    path.write_text(text)
    _assert_names(_error(newer_clip), path, None, key, found)


def test_python_literal_metadata_is_accepted_safely(newer_clip):
    (newer_clip / "metadata.txt").write_text("{'lane_change_direction': 'right', 'ok': True}")
    assert read_clip(newer_clip).metadata == {"lane_change_direction": "right", "ok": True}
    (newer_clip / "metadata.txt").write_text("__import__('os').getcwd()")
    with pytest.raises(SourceFormatError):
        read_clip(newer_clip)


def test_bad_folder_name(tmp_path):
    folder = builders.write_newer_clip(tmp_path, "lanechange_22")
    _assert_names(_error(folder), folder, None, None, "'<integer>_<suffix>'")


def _ours(tmp_path: Path) -> Path:
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    return write_clip(Clip("1_x", (Frame(0, 0.0, ego), Frame(1, 0.1, ego))), tmp_path)


def test_newer_schema_version_is_refused(tmp_path):
    folder = _ours(tmp_path)
    path = folder / "rs2v" / "clip.json"
    record = json.loads(path.read_text())
    record["schema_version"] = 99
    path.write_text(json.dumps(record))
    with pytest.raises(SchemaVersionError, match="upgrade"):
        read_clip(folder)


def test_mistyped_rs2v_record(tmp_path):
    folder = _ours(tmp_path)
    path = folder / "scene_raw" / "0-1.json"
    frames = json.loads(path.read_text())
    frames["1"]["ego"]["rs2v"]["kind"] = "hovercraft"
    path.write_text(json.dumps(frames))
    exc = _error(folder)
    _assert_names(exc, path, 1, "ego", "hovercraft", "expected one of")


def test_collision_frame_outside_the_clip(tmp_path):
    folder = _ours(tmp_path)
    path = folder / "rs2v" / "clip.json"
    record = json.loads(path.read_text())
    record["labels"].update(collision=True, collision_frame=5)
    path.write_text(json.dumps(record))
    assert "collision_frame" in str(_error(folder))


def test_failed_write_leaves_nothing_behind(tmp_path):
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    clip = Clip("4_x", (Frame(0, 0.0, ego), Frame(1, 0.1, ego)))
    good = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(ValidationError, match=r"images\[1\].*dtype float64"):
        write_clip(clip, tmp_path, images={0: good, 1: np.zeros((4, 4, 3))})
    with pytest.raises(ValidationError, match="no frame 9"):
        write_clip(clip, tmp_path, images={9: good})
    assert list(tmp_path.iterdir()) == []
    folder = write_clip(clip, tmp_path)
    before = sorted(p.name for p in folder.rglob("*"))
    with pytest.raises(FileExistsError):
        write_clip(clip, tmp_path)
    with pytest.raises(ValidationError, match="JSON"):
        write_clip(Clip("4_x", clip.frames, metadata={"bad": float("nan")}), tmp_path, replace=True)
    assert sorted(p.name for p in folder.rglob("*")) == before
    assert [p.name for p in tmp_path.iterdir()] == ["4_x"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"image_format": "bmp"}, "image_format"), ({"jpeg_quality": 101}, "jpeg_quality"),
     ({"sidecars": {"clip": {}}}, "written by write_clip"), ({"sidecars": {"../x": 1}}, "sidecar name"),
     ({"extra_images": {"raw_images": {}}}, "reserved"), ({"sidecars": {"s": {1, 2}}}, "JSON")],
)  # fmt: skip
def test_writer_option_errors(tmp_path, kwargs, match):
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(ValidationError, match=match):
        write_clip(Clip("4_x", (Frame(0, 0.0, ego),)), tmp_path, **kwargs)
    assert list(tmp_path.iterdir()) == []
