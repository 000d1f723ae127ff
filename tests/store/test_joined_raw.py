"""Raw tables from the reader's joined columns: ``frame_range`` views equal the clips' own columns,
``raw_tables_joined`` equals ``raw_tables`` clip by clip, and a part uses the join only when it
holds exactly the joined groups' clips, in order."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.errors import ValidationError
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest.work import extract_columnar_many
from roadscene2vec.sources.limits import ReadLimits
from roadscene2vec.sources.original import write_clip
from roadscene2vec.sources.original.columnar import read_clips_concatenated
from roadscene2vec.store import prepared
from roadscene2vec.store.prepared import prepare_part
from roadscene2vec.store.raw import raw_tables, raw_tables_joined
from roadscene2vec.types.columns import (
    ARRAY_FIELDS,
    STRING_FIELDS,
    FrameColumns,
    JoinedColumns,
    concat_columns,
    frame_range,
)

#: Limits no generated clip reaches (the strategy draws extreme values on purpose).
_LOOSE = ReadLimits(max_abs_coordinate_m=1e308, max_abs_speed_mps=1e308, max_size_m=1e308, max_abs_angle_rad=1e308,
                    max_abs_lane_index=2**62, max_actors_per_frame=10**9, max_frames=10**9)


def _same_columns(a: FrameColumns, b: FrameColumns) -> None:
    for name in ARRAY_FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape and x.dtype == y.dtype, name
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert x.tolist() == y.tolist(), name


def _same_tables(a: dict, b: dict) -> None:
    assert list(a) == list(b)
    for name, table in a.items():
        assert table.equals(b[name]), name
        for column in table.column_names:  # dictionaries too, in the same order
            x, y = table.column(column).combine_chunks(), b[name].column(column).combine_chunks()
            if hasattr(x, "dictionary"):
                assert x.dictionary.to_pylist() == y.dictionary.to_pylist(), (name, column)


def _joined(columns: list[FrameColumns], ids: list[str]) -> JoinedColumns:
    return JoinedColumns(concat_columns(columns), tuple(ids), tuple(c.num_frames for c in columns))


@settings(max_examples=40, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=4))
def test_frame_ranges_of_a_concatenation_are_the_clips_columns(clips):
    parts = [FrameColumns.from_frames(c.frames) for c in clips]
    every = concat_columns(parts)
    start = 0
    for part in parts:
        view = frame_range(every, start, start + part.num_frames)
        _same_columns(view, part)
        assert np.shares_memory(view.position_m, every.position_m) or view.position_m.size == 0  # a view, not a copy
        start += part.num_frames
    ids = [f"{k}_{c.clip_id}" for k, c in enumerate(clips)]
    _same_tables(raw_tables_joined([_joined(parts, ids)]), raw_tables(list(zip(ids, parts, strict=True))))


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clips=st.lists(strategies.clips(), min_size=2, max_size=4, unique_by=lambda c: c.clip_id),
       cut=st.integers(1, 3))  # fmt: skip
def test_joined_groups_with_kept_codes_give_the_clip_by_clip_tables(tmp_path, clips, cut):
    folders = [write_clip(clip, tmp_path / "data", replace=True) for clip in clips]
    read = read_clips_concatenated(folders, _LOOSE)
    assume(read is not None)
    columnar, _ = read
    cut = min(cut, len(columnar) - 1)
    groups = [columnar[:cut], columnar[cut:]]  # a part of two groups the reader joined
    joined = [_joined([c.columns for c in g], [c.clip_id for c in g]) for g in groups]
    for name in STRING_FIELDS:  # the joins carry the sidecars' codes, and the views keep them
        assert joined[0].columns.coded(name) is not None, name
        assert frame_range(joined[0].columns, 0, columnar[0].num_frames).coded(name) is not None, name
    pairs = [(c.clip_id, c.columns) for c in columnar]
    _same_tables(raw_tables_joined(joined), raw_tables(pairs))


def test_joined_columns_refuse_counts_that_do_not_add_up():
    columns = FrameColumns.from_frames([])
    with pytest.raises(ValidationError, match="JoinedColumns"):
        JoinedColumns(columns, ("1_a",), (3,))


@pytest.fixture
def extracted(tmp_path):
    from fixtures.store_synthetic import synthetic_scene_clip

    folders = [write_clip(synthetic_scene_clip(k, num_frames=5 + k), tmp_path / "data") for k in range(4)]
    clips, every = read_clips_concatenated(folders)
    config = load_extraction_config()
    outcomes = extract_columnar_many(clips, config, source_paths=[str(f) for f in folders], concatenated=every)
    assert outcomes is not None
    return [o.clip for o in outcomes], config


def test_extracted_clips_share_the_readers_join_and_hold_views_of_it(extracted):
    clips, _ = extracted
    joined = clips[0].raw_joined
    assert isinstance(joined, JoinedColumns)
    assert all(c.raw_joined is joined for c in clips)
    assert joined.clip_ids == tuple(c.clip_id for c in clips)
    for clip in clips:
        assert np.shares_memory(clip.raw.position_m, joined.columns.position_m)  # the clip's own arrays are freed


def test_a_part_uses_the_join_only_for_whole_groups_in_order(extracted, monkeypatch):
    clips, config = extracted
    calls = []
    real = prepared.raw_tables_joined
    monkeypatch.setattr(prepared, "raw_tables_joined", lambda groups: calls.append(len(groups)) or real(groups))
    kinds, relations = config.node_kinds, config.relations
    whole = prepare_part(clips, kinds, relations)
    assert calls == [1]
    # Without the join (another group's clip, a subset, another order) the part is built clip by
    # clip, to the same tables.
    for subset in (clips[1:], clips[::-1], [dataclasses.replace(clips[0], raw_joined=None), *clips[1:]]):
        calls.clear()
        part = prepare_part(subset, kinds, relations)
        assert calls == []
        expected = raw_tables([(c.clip_id, c.raw) for c in subset])
        _same_tables({k: v for k, v in part.tables.items() if k.startswith("raw_")}, expected)
    alone = raw_tables([(c.clip_id, c.raw) for c in clips])
    _same_tables({k: v for k, v in whole.tables.items() if k.startswith("raw_")}, alone)


def test_a_join_does_not_cross_processes(extracted):
    import pickle

    clips, _ = extracted
    sent = pickle.loads(pickle.dumps(clips))  # as a worker's results reach the parent
    assert all(c.raw_joined is None for c in sent)
    _same_columns(sent[0].raw, clips[0].raw)
