"""Non-destructive trim (metadata.txt "rs2v_trim"): both readers, extraction and preprocessing honour it."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original import read_clip, write_clip
from roadscene2vec.sources.original.columnar import read_clip_columns
from roadscene2vec.sources.original.trim import TRIM_KEY, keep_frames, trim_range, with_trim
from roadscene2vec.types import Labels


def _write(tmp_path, trim, *, collision_frame=None, images=False):
    clip = synthetic_scene_clip(3, num_frames=10)
    if collision_frame is not None:
        clip = replace(clip, labels=Labels(risk_mean=4.0, risk_count=1, collision=True,
                                           collision_frame=collision_frame))
    clip = replace(clip, metadata=with_trim(clip.metadata, trim))
    pictures = {f.frame_index: np.full((18, 32, 3), 40 * (f.frame_index % 5), np.uint8) for f in clip.frames}
    return write_clip(clip, tmp_path / "data", images=pictures if images else None)


def test_both_readers_keep_only_the_trimmed_frames(tmp_path):
    folder = _write(tmp_path, (2, 6), images=True)
    clip = read_clip(folder)
    assert [f.frame_index for f in clip.frames] == [2, 3, 4, 5, 6]
    assert sorted(clip.image_paths) == [2, 3, 4, 5, 6]
    assert clip.metadata[TRIM_KEY] == {"first_frame": 2, "last_frame": 6}
    columns = read_clip_columns(folder)
    assert columns.columns.frame_index.tolist() == [2, 3, 4, 5, 6]
    assert len(list((folder / "raw_images").iterdir())) == 10  # nothing deleted


def test_untrimmed_clip_is_unchanged(tmp_path):
    folder = _write(tmp_path, None)
    assert read_clip(folder).num_frames == 10 and read_clip_columns(folder).num_frames == 10


def test_collision_frame_cut_off_moves_to_a_kept_frame(tmp_path):
    assert read_clip(_write(tmp_path / "a", (0, 5), collision_frame=8)).labels.collision_frame == 5
    assert read_clip(_write(tmp_path / "b", (4, 9), collision_frame=1)).labels.collision_frame == 4
    assert read_clip(_write(tmp_path / "c", (2, 9), collision_frame=6)).labels.collision_frame == 6


@pytest.mark.parametrize("value, key", [
    ({"first_frame": 5, "last_frame": 2}, "rs2v_trim"),
    ({"first_frame": "a", "last_frame": 2}, "rs2v_trim.first_frame"),
    ({"first_frame": 1, "last_frame": True}, "rs2v_trim.last_frame"),
    ({"first_frame": 1}, "rs2v_trim"),
    ([1, 2], "rs2v_trim"),
])
def test_malformed_trim_names_file_and_key(tmp_path, value, key):
    folder = _write(tmp_path, None)
    meta = json.loads((folder / "metadata.txt").read_text())
    meta[TRIM_KEY] = value
    (folder / "metadata.txt").write_text(json.dumps(meta))
    for reader in (read_clip, read_clip_columns):
        with pytest.raises(SourceFormatError) as info:
            reader(folder)
        assert "metadata.txt" in str(info.value) and key in str(info.value)


def test_range_outside_the_clip_is_an_error(tmp_path):
    with pytest.raises(SourceFormatError, match="overlapping"):
        read_clip(_write(tmp_path, (50, 60)))


def test_helpers():
    assert trim_range({}) is None and trim_range({TRIM_KEY: None}) is None
    assert keep_frames({1: "a", 2: "b", 3: "c"}, (2, 3)) == {2: "b", 3: "c"}
    assert with_trim({"x": 1, TRIM_KEY: {"first_frame": 0, "last_frame": 1}}, None) == {"x": 1}


def test_extraction_and_preprocessing_honour_the_trim(tmp_path):
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.images.preprocess import PreprocessConfig, preprocess_clip
    from roadscene2vec.ingest import ExtractOptions, extract_dataset
    from roadscene2vec.store import SceneGraphStore

    folder = _write(tmp_path, (3, 7), images=True)
    extract_dataset(folder.parent, tmp_path / "store", load_extraction_config(), ExtractOptions())
    graphs = SceneGraphStore(tmp_path / "store").graphs(folder.name)
    assert graphs.frame_index.tolist() == [3, 4, 5, 6, 7]
    tensors, _ = preprocess_clip(folder, PreprocessConfig(width_px=16, height_px=8))
    assert tensors["frame_index"].tolist() == [3, 4, 5, 6, 7]
