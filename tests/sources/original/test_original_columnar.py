"""The columnar decoder gives the object reader's frames, on random clips in both file layouts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures import original_builders as builders
from fixtures import original_strategies as strategies
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original import read_clip, write_clip
from roadscene2vec.sources.original.columnar import _fast, read_clip_columns


def _strip_exact(value):
    """The frames as an original recorder would have written them (no ``rs2v`` objects)."""
    if isinstance(value, dict):
        return {k: _strip_exact(v) for k, v in value.items() if k != "rs2v"}
    return value


def _relayout(folder: Path, parts: int, strip: bool) -> None:
    """Rewrite ``scene_raw/`` as ``parts`` older-style *.txt files (0: keep the one .json)."""
    (scene,) = (folder / "scene_raw").glob("*.json")
    frames = json.loads(scene.read_text())
    if strip:
        frames = _strip_exact(frames)
    if parts == 0:
        scene.write_text(json.dumps(frames))
        return
    scene.unlink()
    keys = sorted(frames, key=int)
    size = max(1, -(-len(keys) // parts))
    for start in range(0, len(keys), size):
        chunk = keys[start : start + size]
        (folder / "scene_raw" / f"{chunk[0]}-{chunk[-1]}.txt").write_text(json.dumps({k: frames[k] for k in chunk}))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clip=strategies.clips(), parts=st.integers(0, 3), strip=st.booleans())
def test_columnar_and_object_readers_agree(tmp_path, clip, parts, strip):
    folder = write_clip(clip, tmp_path, replace=True)
    _relayout(folder, parts, strip)
    expected = read_clip(folder)
    fast = _fast(folder, None)  # the fast path itself, not its fallback
    assert fast.columns.to_frames() == expected.frames
    assert (fast.clip_id, fast.frame_period_s, fast.labels, fast.metadata, fast.ignored) == (
        expected.clip_id, expected.frame_period_s, expected.labels, expected.metadata, expected.ignored)
    assert fast.to_clip().frames == expected.frames


def test_hand_written_original_clips_agree(tmp_path):
    for folder in (builders.write_newer_clip(tmp_path), builders.write_oldest_clip(tmp_path),
                   builders.write_intermediate_clip(tmp_path)):  # fmt: skip
        assert read_clip_columns(folder).columns.to_frames() == read_clip(folder).frames


@pytest.mark.parametrize(
    "change",
    [
        lambda fr: fr["1001"].pop("ego"),
        lambda fr: fr["1002"]["actors"]["301"].update(location="here"),
        lambda fr: fr["1001"]["ego"].update(velocity=[True, 0, 0]),
        lambda fr: fr["1000"]["lane"].update(ego_lane_idx=7),
        lambda fr: fr["1000"]["lane"]["lanes"][1]["curr"][0].update(lane_width=-1.0),
        lambda fr: fr["1001"]["actors"]["302"].update(name="Traffic Light"),
    ],
)
def test_errors_are_the_object_readers(newer_clip, change):
    path = newer_clip / "scene_raw" / "1000-1002.json"
    frames = json.loads(path.read_text())
    change(frames)
    path.write_text(json.dumps(frames))
    with pytest.raises(SourceFormatError) as expected:
        read_clip(newer_clip)
    with pytest.raises(SourceFormatError) as found:
        read_clip_columns(newer_clip)
    assert (str(found.value), found.value.frame, found.value.key) == (
        str(expected.value), expected.value.frame, expected.value.key)


def test_repeated_ids_and_frames_are_not_merged(newer_clip):
    path = newer_clip / "scene_raw" / "1000-1002.json"
    path.write_text(path.read_text().replace('"302": {', '"301": {', 1))
    with pytest.raises(SourceFormatError, match="duplicate actor id"):
        read_clip_columns(newer_clip)
    record = json.dumps(builders.newer_frame(0))
    path.write_text(f'{{"1000": {record}, "1001": {record}, "1000": {record}}}')
    with pytest.raises(SourceFormatError, match="duplicate frame number"):
        read_clip_columns(newer_clip)
