"""Dataset folder -> store: serial, processes and Dask; resume, ignored clips, error policies.

These tests use the toy extractor of ``fixtures.store_synthetic`` so they check the orchestration, not the
extraction rules (the CLI tests run the real extractor).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from fixtures.store_synthetic import ToyConfig, ToyExtractor, synthetic_scene_clip, toy_extractor
from roadscene2vec.errors import ConfigError
from roadscene2vec.ingest import ExtractionFailedError, ExtractOptions, extract_dataset, list_clip_folders
from roadscene2vec.sources import read_clip, write_clip
from roadscene2vec.store import SceneGraphStore


@pytest.fixture
def dataset(tmp_path):
    root = tmp_path / "data"
    for i in range(7):
        write_clip(synthetic_scene_clip(i, num_frames=4, ignored=(i == 5)), root)
    return root


def _expected_ids():
    return [f"{i}_lanechange" for i in range(7) if i != 5]


def test_serial_extraction_matches_the_extractor(dataset, tmp_path):
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), ExtractOptions(chunk_clips=4), extractor_factory=toy_extractor)
    assert (report.folders, report.written, report.frames) == (7, 6, 24)
    assert [s.reason.split(":")[0] for s in report.skipped] == ["ignored"]
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == _expected_ids()
    assert store.manifest.counts()["parts"] == 2
    assert store.manifest.sources[0]["root"] == str(dataset.resolve())
    assert store.manifest.extraction.sha256 == ToyConfig().sha256
    clip = read_clip(dataset / "2_lanechange")
    expected = ToyExtractor(ToyConfig()).extract_clip(clip)
    for a, b in zip(store.graphs("2_lanechange").to_frame_graphs(), expected.to_frame_graphs(), strict=True):
        assert a.equals(b)
    assert store.record("2_lanechange").labels == clip.labels
    assert np.allclose(store.clip("2_lanechange").timestamps_s, [0, 0.1, 0.2, 0.3])


def test_include_ignored_and_limit(dataset, tmp_path):
    opts = ExtractOptions(include_ignored=True, limit=6)
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), opts, extractor_factory=toy_extractor)
    assert report.folders == 6 and report.skipped == []
    store = SceneGraphStore(tmp_path / "s")
    assert store.select(ignored=True) == ["5_lanechange"]


_calls = {"n": 0}


def _interrupting_reader(folder):
    _calls["n"] += 1
    if _calls["n"] == 5:
        raise KeyboardInterrupt
    return read_clip(folder)


def test_interrupt_then_resume_loses_and_duplicates_nothing(dataset, tmp_path):
    _calls["n"] = 0
    with pytest.raises(KeyboardInterrupt):
        extract_dataset(dataset, tmp_path / "s", ToyConfig(), ExtractOptions(chunk_clips=3),
                        extractor_factory=toy_extractor, reader=_interrupting_reader)  # fmt: skip
    first = SceneGraphStore(tmp_path / "s").clip_ids
    assert first == _expected_ids()[:4]  # 3 in a part, the 4th committed on interrupt
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), ExtractOptions(chunk_clips=3), extractor_factory=toy_extractor)
    assert report.already_stored == 4 and report.written == 2
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == _expected_ids() and store.verify() == []
    again = extract_dataset(dataset, tmp_path / "s", ToyConfig(), extractor_factory=toy_extractor)
    assert again.written == 0 and again.already_stored == 6


def _break(dataset):
    scene = next((dataset / "3_lanechange" / "scene_raw").glob("*.json"))
    scene.write_text("{not json")


def test_on_error_raise_names_the_folder_and_keeps_earlier_clips(dataset, tmp_path):
    _break(dataset)
    with pytest.raises(ExtractionFailedError, match="3_lanechange.*SourceFormatError"):
        extract_dataset(dataset, tmp_path / "s", ToyConfig(), extractor_factory=toy_extractor)
    assert SceneGraphStore(tmp_path / "s").clip_ids == _expected_ids()[:3]


def test_on_error_skip_records_the_reason(dataset, tmp_path):
    _break(dataset)
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), ExtractOptions(on_error="skip"), extractor_factory=toy_extractor)
    assert report.written == 5
    store = SceneGraphStore(tmp_path / "s")
    assert store.manifest.skip_reasons() == {"SourceFormatError": 1, "ignored": 1}
    assert "3_lanechange" not in store


def test_worker_processes(dataset, tmp_path):
    start = time.perf_counter()
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), ExtractOptions(workers=2, chunk_clips=2), extractor_factory=toy_extractor)
    assert report.written == 6
    assert SceneGraphStore(tmp_path / "s").clip_ids == _expected_ids()  # folder order, not completion order
    assert time.perf_counter() - start < 30


def test_dask_local_cluster(dataset, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), client=client, extractor_factory=toy_extractor)
    assert report.written == 6
    assert SceneGraphStore(tmp_path / "s").clip_ids == _expected_ids()


def test_options_are_validated():
    from roadscene2vec.errors import ConfigError

    with pytest.raises(ConfigError, match="on_error"):
        ExtractOptions(on_error="ignore")
    with pytest.raises(ConfigError, match="workers"):
        ExtractOptions(workers=0)


def test_appending_a_second_dataset_records_clashing_ids(dataset, tmp_path):
    extract_dataset(dataset, tmp_path / "s", ToyConfig(), extractor_factory=toy_extractor)
    other = tmp_path / "other"
    write_clip(synthetic_scene_clip(2, num_frames=3), other)  # same id as a stored clip
    write_clip(synthetic_scene_clip(40, num_frames=3), other)
    report = extract_dataset(other, tmp_path / "s", ToyConfig(), extractor_factory=toy_extractor)
    assert report.written == 1 and report.already_stored == 0
    assert [(s.clip_id, s.reason.split(":")[0]) for s in report.skipped] == [("2_lanechange", "duplicate")]
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == [*_expected_ids(), "40_lanechange"]
    assert store.record("2_lanechange").source_path == str((dataset / "2_lanechange").resolve())
    assert [s["name"] for s in store.manifest.sources] == ["data", "other"]


def test_relative_paths_resume(dataset, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    extract_dataset("data", "s", ToyConfig(), ExtractOptions(limit=2), extractor_factory=toy_extractor)
    monkeypatch.chdir(dataset)
    report = extract_dataset(".", tmp_path / "s", ToyConfig(), extractor_factory=toy_extractor)
    assert report.already_stored == 2 and report.written == 4 and len(SceneGraphStore(tmp_path / "s")) == 6


def test_work_kwargs_is_the_older_spelling_of_the_typed_arguments(dataset, tmp_path):
    report = extract_dataset(dataset, tmp_path / "s", ToyConfig(), work_kwargs={"extractor_factory": toy_extractor})
    assert report.written == len(_expected_ids()) == len(list_clip_folders(dataset)) - 1  # one is ignored
    with pytest.raises(ConfigError, match="work_kwargs: expected keys among"):
        extract_dataset(dataset, tmp_path / "t", ToyConfig(), work_kwargs={"read_clips": toy_extractor})


def test_the_store_package_still_gives_the_moved_names_with_a_warning():
    import roadscene2vec.store as store

    with pytest.warns(DeprecationWarning, match="roadscene2vec.ingest.extract_dataset"):
        assert store.extract_dataset is extract_dataset
    with pytest.raises(AttributeError):
        store.no_such_name  # noqa: B018


def test_default_part_size_follows_the_source(tmp_path, monkeypatch):
    """Without chunk_clips, ground-truth scenes are written SCENE_PART_CLIPS clips per part and a
    custom (slow) extractor SLOW_SOURCE_PART_CLIPS; re-extraction uses the scene size."""
    import roadscene2vec.ingest.options as opts
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.reextract import reextract_store

    monkeypatch.setattr(opts, "SCENE_PART_CLIPS", 5)
    monkeypatch.setattr(opts, "SLOW_SOURCE_PART_CLIPS", 2)
    root = tmp_path / "data"
    for i in range(7):
        write_clip(synthetic_scene_clip(i, num_frames=3), root)
    scenes = extract_dataset(root, tmp_path / "scenes", load_extraction_config(), ExtractOptions())
    assert scenes.written == 7 and [len(p.clip_ids) for p in SceneGraphStore(tmp_path / "scenes").manifest.parts] == [5, 2]
    extract_dataset(root, tmp_path / "toy", ToyConfig(), ExtractOptions(), extractor_factory=toy_extractor)
    assert [len(p.clip_ids) for p in SceneGraphStore(tmp_path / "toy").manifest.parts] == [2, 2, 2, 1]
    reextract_store(tmp_path / "scenes", tmp_path / "again", load_extraction_config(preset="metres"), ExtractOptions())
    assert [len(p.clip_ids) for p in SceneGraphStore(tmp_path / "again").manifest.parts] == [5, 2]
    given = extract_dataset(root, tmp_path / "given", load_extraction_config(), ExtractOptions(chunk_clips=3))
    assert given.written == 7 and [len(p.clip_ids) for p in SceneGraphStore(tmp_path / "given").manifest.parts] == [3, 3, 1]
