"""Raw columns read back as numpy: views of the Arrow buffers when nothing is null, NaN / INT_NULL fills otherwise."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from roadscene2vec.store.raw import _numpy
from roadscene2vec.types.columns import INT_NULL


def test_columns_without_nulls_are_views_of_the_arrow_buffers():
    floats = pa.array([1.5, -2.0, 3.25], type=pa.float64())
    ints = pa.array([4, 5, 6], type=pa.int64())
    for column, kind in ((floats, "f"), (ints, "i")):
        values = _numpy(column, kind)
        assert values.tolist() == column.to_pylist()
        assert np.shares_memory(values, np.frombuffer(column.buffers()[1], dtype=values.dtype))


def test_columns_with_nulls_are_filled_copies():
    floats = pa.array([1.5, None, 3.25], type=pa.float64())
    ints = pa.array([None, 5, 6], type=pa.int64())
    filled = _numpy(floats, "n")
    assert np.isnan(filled[1]) and filled[[0, 2]].tolist() == [1.5, 3.25]
    assert _numpy(ints, "i").tolist() == [INT_NULL, 5, 6]
    narrow = _numpy(pa.array([1.0, 2.0], type=pa.float32()), "f")  # another width: converted
    assert narrow.dtype == np.float64 and narrow.tolist() == [1.0, 2.0]
