"""store.arrow_arrays.identical_tables: the same columns, types and values bit for bit."""

from __future__ import annotations

import io

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from roadscene2vec.store.arrow_arrays import identical_tables


def _table(**columns: pa.Array) -> pa.Table:
    return pa.table(columns)


def _roundtrip(table: pa.Table) -> pa.Table:
    sink = io.BytesIO()
    pq.write_table(table, sink)
    return pq.read_table(io.BytesIO(sink.getvalue()))


def _nodes() -> pa.Table:
    kinds = pa.DictionaryArray.from_arrays(pa.array([0, 1, 1, 2], pa.int32()), pa.array(["ego", "car", "lane"]))
    return _table(kind=kinds, row=pa.array([0, 1, 2, 3], pa.int32()), frame=pa.array([5, 5, 5, 5], pa.int64()),
                  x=pa.array([0.0, 1.5, np.nan, -2.0], pa.float32()), seen=pa.array([True, False, True, True]),
                  name=pa.array(["a", "b", "c", "d"]))  # fmt: skip


def test_a_table_and_its_parquet_copy_are_identical_metadata_aside():
    table = _nodes()
    assert identical_tables(table, _roundtrip(table))
    assert identical_tables(table, table.replace_schema_metadata({"anything": "else"}))
    # Chunked the other way: the values decide, not the chunks.
    assert identical_tables(table, pa.concat_tables([table.slice(0, 1), table.slice(1)]))


@pytest.mark.parametrize("change", ["negative zero", "other nan bits", "value", "bool", "string", "dictionary order",
                                    "type", "rows", "column name"])  # fmt: skip
def test_any_difference_of_bits_types_or_shape_is_found(change):
    table = _nodes()
    x = table.column("x").to_numpy()
    if change == "negative zero":  # Table.equals calls -0.0 and 0.0 equal; their bits differ
        other = table.set_column(3, "x", pa.array(np.where(x == 0, -0.0, x).astype(np.float32)))
        assert table.slice(0, 2).equals(other.slice(0, 2))  # (without the NaN, which Table.equals never matches)
    elif change == "other nan bits":
        bits = x.view(np.uint32).copy()
        bits[2] = 0x7FC00001
        other = table.set_column(3, "x", pa.array(bits.view(np.float32)))
    elif change == "value":
        other = table.set_column(1, "row", pa.array([0, 1, 2, 4], pa.int32()))
    elif change == "bool":
        other = table.set_column(4, "seen", pa.array([True, False, True, False]))
    elif change == "string":
        other = table.set_column(5, "name", pa.array(["a", "b", "c", "e"]))
    elif change == "dictionary order":  # the same strings, coded otherwise
        kinds = pa.DictionaryArray.from_arrays(pa.array([1, 0, 0, 2], pa.int32()), pa.array(["car", "ego", "lane"]))
        other = table.set_column(0, "kind", kinds)
        assert other.column("kind").to_pylist() == table.column("kind").to_pylist()
    elif change == "type":
        other = table.set_column(2, "frame", pa.array([5, 5, 5, 5], pa.int32()))
    elif change == "rows":
        other = table.slice(0, 3)
    else:
        other = table.rename_columns(["kind", "row", "frame", "x", "seen", "label"])
    assert not identical_tables(table, other)


def test_nulls_are_compared_where_exact_and_never_in_float_columns():
    ints = _table(a=pa.array([1, None, 3], pa.int64()))
    assert identical_tables(ints, _roundtrip(ints))
    assert not identical_tables(ints, _table(a=pa.array([1, 2, 3], pa.int64())))
    floats = _table(a=pa.array([1.0, None], pa.float64()))
    assert not identical_tables(floats, _roundtrip(floats))  # the values under a null are not compared: no claim


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float32, st.integers(0, 40), elements=st.floats(width=32, allow_nan=True)),
       st.integers(0, 40), st.integers(0, 2**32 - 1))  # fmt: skip
def test_float_columns_are_identical_exactly_when_their_bits_are(values, at, bits):
    table = _table(v=pa.array(values, pa.float32()))
    changed = values.copy()
    if changed.size:
        changed.view(np.uint32)[at % changed.size] = bits
    assert identical_tables(table, _roundtrip(table))
    assert identical_tables(table, _table(v=pa.array(changed, pa.float32()))) == (changed.tobytes() == values.tobytes())
