"""A part's clips converted in one build: the same tables as clip by clip, and a bad clip still refused alone."""

from __future__ import annotations

import io
import sys
from dataclasses import replace

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fixtures.store_synthetic import NODE_KINDS, RELATIONS, synthetic_clips
from roadscene2vec.ingest.buffer import ClipBuffer
from roadscene2vec.ingest.options import ExtractionFailedError, ExtractReport
from roadscene2vec.ingest.work import ExtractionOutcome
from roadscene2vec.store import SceneGraphStore
from roadscene2vec.store import arrow_arrays as arrow
from roadscene2vec.store.prepared import concat_prepared, prepare_clip, prepare_part
from roadscene2vec.store.records import SkipRecord


def _bytes(table: pa.Table) -> bytes:
    out = io.BytesIO()
    pq.write_table(table, out)
    return out.getvalue()


# -- arrays from buffers equal pa.array's ------------------------------------------------------


@pytest.mark.parametrize("type_, values", [
    (pa.int64(), np.array([3, -2**62, 0, 7], np.int64)), (pa.int32(), np.array([1, 2, -5, 9], np.int32)),
    (pa.int8(), np.array([0, 1, 2, -1], np.int8)), (pa.float64(), np.array([0.5, np.nan, -1e300, 2.0])),
    (pa.float32(), np.array([1.5, np.nan, 0.0, -3.25], np.float32)), (pa.bool_(), np.array([True, False, True, True])),
])  # fmt: skip
@pytest.mark.parametrize("null", [None, np.array([False, True, False, True]), np.zeros(4, bool)])
def test_numeric_arrays_equal_pa_array_and_read_back(type_, values, null):
    built = arrow.numeric(values, type_, null)
    expected = pa.array(values, type_, mask=null)
    assert built.type == expected.type and built.null_count == expected.null_count
    assert built.to_pylist() == expected.to_pylist() or np.isnan(values).any()
    assert _bytes(pa.table({"c": built})) == _bytes(pa.table({"c": expected}))
    for array in (built, built.slice(1, 3)):  # offsets: a slice of a larger buffer
        mask = arrow.null_mask(array)
        assert mask.tolist() == [v is None for v in array.to_pylist()]
        got = arrow.to_numpy(array)[~mask]
        want = np.asarray([v for v in array.to_pylist() if v is not None], dtype=got.dtype)
        np.testing.assert_array_equal(got, want)


def test_strings_and_their_dictionary_encoding_equal_pyarrow():
    values = ["car_1", "", "ünïcode ✓", "car_1", "lane_0", "", "car_1"]
    assert arrow.strings(values).equals(pa.array(values, pa.string()))
    nulls = np.array([False, True, False, False, True, False, False])
    assert arrow.strings(values, nulls).equals(pa.array(values, pa.string(), mask=nulls))
    encoded = arrow.encode_strings(np.asarray(values, dtype=object))
    assert encoded.equals(pa.array(values, pa.string()).dictionary_encode())
    assert arrow.decode_strings(encoded).tolist() == values
    assert arrow.decode_strings(arrow.strings(values)).tolist() == values
    assert arrow.dictionary(np.array([2, 0, 0]), ["a", "b", "c"]).to_pylist() == ["c", "a", "a"]
    with pytest.raises(UnicodeEncodeError):
        arrow.strings(["fine", "car_\ud800"])
    with pytest.raises(OverflowError):
        arrow.checked_int32(np.array([2**31]), "nodes per frame")


def test_store_conversion_does_not_import_pandas():
    # pyarrow's pa.array/to_numpy import pandas on first use (~0.4 s): the hot path avoids both.
    import subprocess

    code = ("import sys\nfrom fixtures.store_synthetic import NODE_KINDS, RELATIONS, synthetic_clips\n"
            "from roadscene2vec.store.prepared import prepare_part\n"
            "prepare_part(synthetic_clips(2, num_frames=3), NODE_KINDS, RELATIONS)\n"
            "print('pandas' in sys.modules)\n")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=str(__import__("pathlib").Path(__file__).parents[1]))  # fmt: skip
    assert done.stdout.strip() == "False"


# -- one build per part ------------------------------------------------------------------------


def test_part_built_at_once_equals_clips_built_one_by_one():
    clips = synthetic_clips(5, num_frames=6, num_cars=4)
    at_once = prepare_part(clips, NODE_KINDS, RELATIONS)
    one_by_one = concat_prepared([prepare_clip(c, NODE_KINDS, RELATIONS) for c in clips])
    assert at_once.clip_ids == tuple(c.clip_id for c in clips)
    assert set(at_once.tables) == set(one_by_one)
    for name, table in one_by_one.items():
        assert _bytes(at_once.tables[name]) == _bytes(table), name


# -- containment: a clip that cannot be converted, in the middle of a part ----------------------


def _bad(clip):
    """A clip whose action cannot be written as UTF-8 (its conversion fails, nothing before it)."""
    return replace(clip, record=replace(clip.record, action="lane\ud800change"))


def _outcomes():
    clips = synthetic_clips(6, num_frames=3)
    clips[2] = _bad(clips[2])
    outcomes = [ExtractionOutcome(c.record.source_path, clip=c) for c in clips]
    outcomes.insert(4, ExtractionOutcome("/data/x", skip=SkipRecord("x", "/data/x", "SourceFormatError: unreadable")))
    return clips, outcomes


def test_a_bad_clip_is_skipped_alone_and_skips_keep_their_order(tmp_path, open_writer):
    clips, outcomes = _outcomes()
    report = ExtractReport(store=tmp_path / "s", folders=len(outcomes))
    with open_writer(tmp_path / "s") as writer:
        buffer = ClipBuffer(writer, report, chunk_clips=10, skip_errors=True)
        for outcome in outcomes:
            buffer.take(outcome)
        buffer.flush()
    assert [s.clip_id for s in report.skipped] == [clips[2].clip_id, "x"]
    assert report.skipped[0].reason.startswith("SourceFormatError: ") and "cannot convert clip" in report.skipped[0].reason
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == [c.clip_id for i, c in enumerate(clips) if i != 2]
    assert [s.clip_id for s in store.manifest.skipped] == [clips[2].clip_id, "x"]
    assert store.manifest.counts()["parts"] == 1


def test_a_bad_clip_raises_after_the_clips_before_it_are_committed(tmp_path, open_writer):
    clips, outcomes = _outcomes()
    report = ExtractReport(store=tmp_path / "s", folders=len(outcomes))
    with open_writer(tmp_path / "s") as writer:
        buffer = ClipBuffer(writer, report, chunk_clips=10, skip_errors=False)
        for outcome in outcomes:
            buffer.take(outcome)
        with pytest.raises(ExtractionFailedError, match="cannot convert clip"):
            buffer.flush()
        buffer.flush()  # nothing waits any more
    assert SceneGraphStore(tmp_path / "s").clip_ids == [c.clip_id for c in clips[:2]]
