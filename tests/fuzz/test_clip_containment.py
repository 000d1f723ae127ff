"""Issue #16, containment: bad clips are refused alone, with a typed error naming their file."""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import clip_mutations
import harness
import pytest
from issue_cases import ISSUE_CASES

from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.errors import RoadScene2VecError, SourceFormatError
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest import ExtractionFailedError, ExtractOptions, extract_dataset
from roadscene2vec.ingest.work import process_folder
from roadscene2vec.sources.limits import ReadLimits
from roadscene2vec.sources.original.writer import write_clip
from roadscene2vec.store import SceneGraphStore, read_manifest


@pytest.fixture(scope="module")
def config():
    return load_extraction_config(None)


def _good(root: Path, number: int) -> Path:
    return write_clip(synthetic_scene_clip(number, num_frames=4, num_cars=3), root)


@pytest.mark.parametrize("case", sorted(ISSUE_CASES))
def test_issue_case_is_a_typed_error_naming_the_file(tmp_path, config, case):
    folder = _good(tmp_path, 7)
    ISSUE_CASES[case](folder)
    with pytest.raises(RoadScene2VecError) as info:
        process_folder(str(folder), config, prepare=True)
    assert str(folder) in str(info.value)
    assert "\n" not in str(info.value).strip()[:400] or "Traceback" not in str(info.value)


def test_mixed_folder_stores_every_good_clip(tmp_path, config):
    """Good clips interleaved with every issue case and random mutants, small parts: all good ones stored."""
    data = tmp_path / "data"
    good = [_good(data, n).name for n in range(0, 40, 2)]
    for i, case in enumerate(sorted(ISSUE_CASES)):
        ISSUE_CASES[case](_good(data, 1 + 2 * i))
    seeds = clip_mutations.seed_clips(tmp_path / "seeds")
    rng = random.Random(3)
    for i in range(30):
        clip_mutations.mutate_clip(seeds[i % len(seeds)], data / f"{100 + i}_mutant", rng)
    report = extract_dataset(data, tmp_path / "store", config, ExtractOptions(on_error="skip", chunk_clips=3))
    stored = set(SceneGraphStore(tmp_path / "store").clip_ids)
    assert set(good) <= stored
    skipped = {s.clip_id for s in read_manifest(tmp_path / "store").skipped}
    assert len(ISSUE_CASES) <= len(skipped) and not skipped & set(good)
    assert report.written + len(report.skipped) == report.folders
    assert all(":" in s.reason for s in report.skipped)  # "<ExceptionType>: <message>"


def test_mixed_folder_rerun_is_stable(tmp_path, config):
    data = tmp_path / "data"
    for n in range(0, 8, 2):
        _good(data, n)
    ISSUE_CASES["actor id with a lone surrogate"](_good(data, 1))
    ISSUE_CASES["label count beyond int32"](_good(data, 3))
    options = ExtractOptions(on_error="skip", chunk_clips=8)
    extract_dataset(data, tmp_path / "store", config, options)
    again = extract_dataset(data, tmp_path / "store", config, options)
    assert len(SceneGraphStore(tmp_path / "store").clip_ids) == 4
    assert again.already_stored == 4 and len(again.skipped) == 2


def test_raise_stops_with_one_line_naming_the_folder(tmp_path, config):
    data = tmp_path / "data"
    _good(data, 0)
    bad = _good(data, 1)
    ISSUE_CASES["metadata with non-string keys"](bad)
    _good(data, 2)
    with pytest.raises(ExtractionFailedError) as info:
        extract_dataset(data, tmp_path / "store", config, ExtractOptions(on_error="raise"))
    message = str(info.value)
    assert str(bad) in message and "\n" not in message
    assert list(SceneGraphStore(tmp_path / "store").clip_ids) == ["0_lanechange"]


def test_random_clip_mutants_never_leak_a_raw_exception(tmp_path):
    tally, _ = harness.fuzz_clips(tmp_path, 250, seed=11)
    assert tally.raw == 0, "\n".join(tally.raw_examples)
    assert tally.unnamed == 0, "\n".join(tally.raw_examples)
    assert tally.refused > 100


def test_inspect_reports_what_extraction_refuses(tmp_path, config):
    from roadscene2vec.cli.inspect_checks import apply_extraction_checks
    from roadscene2vec.sources import load_dataset

    data = tmp_path / "data"
    _good(data, 0)
    ISSUE_CASES["coordinates of 1e308"](_good(data, 1))
    shutil.copytree(data / "0_lanechange", data / "2_lanechange")
    load = apply_extraction_checks(load_dataset(data, on_error="skip"), config)
    assert [c.clip_id for c in load.clips] == ["0_lanechange", "2_lanechange"]
    assert [s.clip_id for s in load.skipped] == ["1_lanechange"]
    assert load.skipped[0].reason.startswith("extraction: ")


@pytest.mark.parametrize(("limits", "name"), [(ReadLimits(max_actors_per_frame=2), "max_actors_per_frame"),
                                              (ReadLimits(max_frames=3), "max_frames")])
def test_size_limits_end_with_a_clear_error(tmp_path, config, limits, name):
    folder = _good(tmp_path, 0)
    with pytest.raises(SourceFormatError, match=name) as info:
        process_folder(str(folder), config, limits=limits)
    assert str(folder) in str(info.value)
