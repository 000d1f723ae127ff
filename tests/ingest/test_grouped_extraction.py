"""Clips extracted together in one pass give each clip's own graphs; a bad folder still fails alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fixtures import original_builders as builders
from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest.work import extract_columnar, extract_columnar_many, process_folders
from roadscene2vec.sources import write_clip
from roadscene2vec.sources.original.columnar import read_clip_columns, read_clips_concatenated
from roadscene2vec.store.chunks import concat_graphs, split_graphs
from roadscene2vec.types.columns import ARRAY_FIELDS, concat_columns
from roadscene2vec.types.graph import NODE_COLUMNS


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("grouped") / "data"
    for i in range(4):
        write_clip(synthetic_scene_clip(i, num_frames=6 + i, num_cars=2 + 2 * i), root)
    builders.write_newer_clip(root, "40_lanechange")  # original records, trucks, bikes, signs
    return root


def _folders(root: Path) -> list[Path]:
    return sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: int(p.name.split("_")[0]))


def _same_graphs(a, b) -> None:
    np.testing.assert_array_equal(a.frame_index, b.frame_index)
    np.testing.assert_array_equal(a.node_ptr, b.node_ptr)
    assert tuple(a.node_ids) == tuple(b.node_ids)
    np.testing.assert_array_equal(a.node_kind, b.node_kind)
    for name in NODE_COLUMNS:
        np.testing.assert_array_equal(a.node_values[name], b.node_values[name])
    np.testing.assert_array_equal(a.edge_ptr, b.edge_ptr)
    np.testing.assert_array_equal(a.edge_index, b.edge_index)
    np.testing.assert_array_equal(a.edge_type, b.edge_type)


@pytest.mark.parametrize("preset, budget", [("default", None), ("compat", None), ("metres", None), ("risk", None),
                                            ("default", 50)])  # fmt: skip
def test_clips_extracted_together_equal_clips_extracted_alone(dataset, preset, budget):
    config = load_extraction_config(preset=preset)
    clips = [read_clip_columns(f) for f in _folders(dataset)]
    paths = [str(f) for f in _folders(dataset)]
    kwargs = {} if budget is None else {"pair_budget": budget}  # tiny budget: many frame chunks across clips
    together = extract_columnar_many(clips, config, source_paths=paths, **kwargs)
    assert together is not None and len(together) == len(clips)
    for clip, path, outcome in zip(clips, paths, together, strict=True):
        alone = extract_columnar(clip, config, source_path=path)
        assert outcome.clip is not None and alone.clip is not None
        _same_graphs(outcome.clip.graphs, alone.clip.graphs)
        np.testing.assert_array_equal(outcome.clip.timestamps_s, alone.clip.timestamps_s)
        assert outcome.clip.record == alone.clip.record


def test_split_graphs_inverts_concat_graphs(dataset):
    config = load_extraction_config()
    clips = [read_clip_columns(f) for f in _folders(dataset)]
    graphs = [extract_columnar(c, config, source_path="x").clip.graphs for c in clips]
    for got, want in zip(split_graphs(concat_graphs(graphs), [g.num_frames for g in graphs]), graphs, strict=True):
        _same_graphs(got, want)


def _broken(tmp_path: Path, dataset: Path, which: int) -> list[str]:
    import shutil

    root = tmp_path / "data"
    shutil.copytree(dataset, root)
    folders = _folders(root)
    scene = next((folders[which] / "scene_raw").glob("*.json"))
    scene.write_text("{not json")
    (folders[which] / "rs2v" / "frames.safetensors").unlink(missing_ok=True)
    return [str(f) for f in folders]


def test_a_bad_folder_in_a_group_is_skipped_alone(tmp_path, dataset):
    folders = _broken(tmp_path, dataset, 2)
    outcomes = process_folders(folders, load_extraction_config(), skip_errors=True)
    assert [o.folder for o in outcomes] == folders
    assert [o.skip is not None for o in outcomes] == [False, False, True, False, False]
    assert outcomes[2].skip.reason.startswith("SourceFormatError")
    assert all(o.error is None for o in outcomes)


def test_a_bad_folder_in_a_group_stops_it_there_without_skip(tmp_path, dataset):
    folders = _broken(tmp_path, dataset, 2)
    outcomes = process_folders(folders, load_extraction_config(), skip_errors=False)
    assert [o.folder for o in outcomes] == folders[:3]  # the folders after it are not read
    assert all(o.clip is not None for o in outcomes[:2])
    assert type(outcomes[2].error).__name__ == "SourceFormatError"


@pytest.mark.parametrize("frames_limit", [None, 7])
def test_the_readers_concatenation_gives_the_same_outcomes(tmp_path, dataset, frames_limit):
    path = tmp_path / "limit.yaml"  # a limit that drops frames of the longer clips: the concatenation is not used
    path.write_text("{}\n" if frames_limit is None else f"frames_limit: {frames_limit}\n")
    config = load_extraction_config(path)
    assert config.frames_limit == frames_limit
    folders = _folders(dataset)
    clips, every = read_clips_concatenated(folders)
    for name in ARRAY_FIELDS:  # the reader's concatenation is concat_columns of the clips
        np.testing.assert_array_equal(getattr(every, name), getattr(concat_columns([c.columns for c in clips]), name))
    paths = [str(f) for f in folders]
    given = extract_columnar_many(clips, config, source_paths=paths, concatenated=every)
    built = extract_columnar_many(clips, config, source_paths=paths)
    assert given is not None and built is not None
    for a, b in zip(given, built, strict=True):
        _same_graphs(a.clip.graphs, b.clip.graphs)
        assert a.clip.record == b.clip.record
