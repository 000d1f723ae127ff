"""Strings kept with their readers' codes (``FrameColumns.string_codes``) give the same results as
strings coded again: the same raw tables byte for byte, the same checks and graphs."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.sources.limits import ReadLimits
from roadscene2vec.sources.original import exact_sidecar, write_clip
from roadscene2vec.sources.original.columnar import read_clips_concatenated
from roadscene2vec.store.raw import columns_of_part, part_columns, raw_tables
from roadscene2vec.types.columns import STRING_FIELDS, FrameColumns, concat_columns
from roadscene2vec.util.codes import first_seen_codes


def _consistent(columns: FrameColumns, fields=STRING_FIELDS) -> None:
    """Every listed field carries codes, and they describe its strings."""
    for name in fields:
        kept = columns.coded(name)
        assert kept is not None, name
        strings = getattr(columns, name)
        assert [kept.vocabulary[c] for c in kept.codes.tolist()] == strings.tolist(), name
        found, distinct = columns.first_seen_codes(name)
        expected, expected_distinct = first_seen_codes(strings)
        assert found.tolist() == expected.tolist() and distinct == expected_distinct, name


#: Limits no generated clip reaches (the strategy draws extreme values on purpose).
_LOOSE = ReadLimits(max_abs_coordinate_m=1e308, max_abs_speed_mps=1e308, max_size_m=1e308, max_abs_angle_rad=1e308,
                    max_abs_lane_index=2**62, max_actors_per_frame=10**9, max_frames=10**9)


def _plain(columns: FrameColumns) -> FrameColumns:
    return dataclasses.replace(columns, string_codes=None)


def test_string_fields_are_the_sidecars_string_columns():
    assert set(STRING_FIELDS) == set(exact_sidecar._STRINGS)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=3, unique_by=lambda c: c.clip_id))
def test_codes_from_the_sidecar_give_the_raw_tables_of_the_strings(tmp_path, clips):
    folders = [write_clip(clip, tmp_path / "data", replace=True) for clip in clips]
    read = read_clips_concatenated(folders, _LOOSE)
    assume(read is not None)  # None: a clip only the one-by-one reader takes (none seen with these limits)
    columnar, every = read
    for clip in columnar:
        _consistent(clip.columns)
    _consistent(every)  # concat_columns keeps them
    pairs = [(c.clip_id, c.columns) for c in columnar]
    coded, plain = raw_tables(pairs), raw_tables([(cid, _plain(c)) for cid, c in pairs])
    for name, table in coded.items():
        assert table.equals(plain[name]), name
        for column in table.column_names:  # the dictionaries too, in the same order
            a, b = table.column(column).combine_chunks(), plain[name].column(column).combine_chunks()
            assert a.type == b.type and a.to_pylist() == b.to_pylist(), (name, column)
            if hasattr(a, "dictionary"):
                assert a.dictionary.to_pylist() == b.dictionary.to_pylist(), (name, column)
    # read back from the tables, the clips carry the tables' codes
    ids = [c.clip_id for c in columnar]
    per_clip = columns_of_part(coded, ids, where="part")
    for cid in ids:
        _consistent(per_clip[cid])
    whole = part_columns(coded, ids)
    assert whole is not None
    _consistent(whole[0])
    _consistent(concat_columns([per_clip[cid] for cid in ids]))


@settings(max_examples=10, deadline=None)
@given(clip=strategies.clips())
def test_codes_of_a_replaced_array_are_ignored(clip):
    from roadscene2vec.util.codes import StringCodes

    base = FrameColumns.from_frames(clip.frames)
    kept = StringCodes.build(*first_seen_codes(base.actor_id))
    columns = dataclasses.replace(base, actor_id=kept.strings, string_codes={"actor_id": kept})
    assert columns.coded("actor_id") is kept
    other = np.asarray(["x"] * base.actor_id.shape[0] + [None], dtype=object)[:-1]
    changed = dataclasses.replace(columns, actor_id=other)  # the codes no longer describe the field
    assert changed.coded("actor_id") is None
    assert changed.first_seen_codes("actor_id")[1] == (["x"] if other.size else [])
