"""nonzero_2d is np.nonzero of a 2-D array."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from roadscene2vec.util.indices import nonzero_2d


@settings(max_examples=200, deadline=None)
@given(mask=arrays(np.bool_, st.tuples(st.integers(0, 9), st.integers(0, 9))), step=st.sampled_from([1, 2]))
def test_nonzero_2d_is_numpys(mask, step):
    view = mask[:, ::step]  # a strided view too: the columns of a slice, as the compat rules pass
    rows, cols = nonzero_2d(view)
    want_rows, want_cols = np.nonzero(view)
    assert rows.dtype == want_rows.dtype and cols.dtype == want_cols.dtype
    np.testing.assert_array_equal(rows, want_rows)
    np.testing.assert_array_equal(cols, want_cols)


def test_nonzero_2d_known_answer():
    rows, cols = nonzero_2d(np.array([[0.0, 2.0, 0.0], [1.0, 0.0, np.nan]]))
    assert rows.tolist() == [0, 1, 1] and cols.tolist() == [1, 0, 2]  # NaN is non-zero, as in numpy


def test_nonzero_2d_refuses_other_dimensions():
    with pytest.raises(ValueError, match="2-D"):
        nonzero_2d(np.ones(3, dtype=bool))
