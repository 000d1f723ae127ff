"""`part_columns`: a whole part's raw tables as one FrameColumns, the same arrays as clip by clip + concat."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.extract.columnar import concat_columns
from roadscene2vec.ingest.whole_part import kept_positions
from roadscene2vec.store.raw import columns_of_part, part_columns, raw_tables
from roadscene2vec.types.columns import ARRAY_FIELDS, FrameColumns


def _same_columns(a: FrameColumns, b: FrameColumns) -> None:
    for name in ARRAY_FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape, name
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert x.tolist() == y.tolist(), name


def _tables(clips) -> tuple[dict[str, pa.Table], list[str]]:
    ids = [f"{k}_{clip.clip_id}" for k, clip in enumerate(clips)]  # unique ids, frame numbers may repeat
    return raw_tables([(cid, FrameColumns.from_frames(clip.frames)) for cid, clip in zip(ids, clips, strict=True)]), ids


@settings(max_examples=60, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=4))
def test_part_columns_equal_the_clips_columns_concatenated(clips):
    tables, ids = _tables(clips)
    found = part_columns(tables, ids)
    assert found is not None
    columns, frames = found
    per_clip = columns_of_part(tables, ids, where="part")
    _same_columns(columns, concat_columns([per_clip[cid] for cid in ids]))
    assert frames.tolist() == [clip.num_frames for clip in clips]


@settings(max_examples=20, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=2, max_size=3))
def test_part_columns_refuse_what_is_not_the_part_in_order(clips):
    tables, ids = _tables(clips)
    assert part_columns(tables, ids) is not None
    assert part_columns(tables, ids[::-1]) is None  # not the tables' order: clip by clip instead
    assert part_columns(tables, ids[:-1]) is None  # a clip of the tables not listed
    assert part_columns(tables, [*ids, "99_extra"]) is None  # a listed clip without rows
    shuffled = dict(tables, raw_actors=tables["raw_actors"].take(np.arange(tables["raw_actors"].num_rows)[::-1]))
    if shuffled["raw_actors"].num_rows > 1:
        assert part_columns(shuffled, ids) is None  # rows out of frame order


def test_kept_positions_follow_subsample_per_clip():
    positions, kept = kept_positions(np.array([10, 2, 5]), 3)
    # clip 0: step 3 -> 0, 3, 6; clip 1 (2 frames): step 1 -> 0, 1; clip 2: step 1 -> 0, 1, 2
    assert positions.tolist() == [0, 3, 6, 10, 11, 12, 13, 14]
    assert kept.tolist() == [3, 2, 3]
    positions, kept = kept_positions(np.array([2, 3]), None)
    assert positions.tolist() == [0, 1, 2, 3, 4] and kept.tolist() == [2, 3]


def _frames_times(tables: dict[str, pa.Table], factor: int) -> dict[str, pa.Table]:
    """The tables with every frame number multiplied by ``factor`` (gaps between a clip's frames)."""
    out = {}
    for name, table in tables.items():
        i = table.schema.get_field_index("frame_index")
        numbers = pa.array(table.column("frame_index").to_numpy() * factor, type=table.schema.field(i).type)
        out[name] = table.set_column(i, table.schema.field(i), numbers)
    return out


@settings(max_examples=30, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=3))
def test_part_columns_with_gaps_in_frame_numbers_and_rows_at_missing_frames(clips):
    tables, ids = _tables(clips)
    gapped = _frames_times(tables, 2)  # frames 0, 2, 4, ...: positions found by search, not by number
    found = part_columns(gapped, ids)
    assert found is not None
    columns, _ = found
    _same_columns(columns, concat_columns([columns_of_part(gapped, ids, where="part")[cid] for cid in ids]))
    actors = gapped["raw_actors"]
    if actors.num_rows:
        i = actors.schema.get_field_index("frame_index")
        numbers = actors.column("frame_index").to_numpy().copy()
        numbers[0] += 1  # an actor row in a frame the clip does not have
        moved = actors.set_column(i, actors.schema.field(i), pa.array(numbers, type=actors.schema.field(i).type))
        assert part_columns(dict(gapped, raw_actors=moved), ids) is None
