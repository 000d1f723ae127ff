"""util.fast_numpy gives what numpy gives: nonzero_2d is np.nonzero of a 2-D array, hypot_below np.hypot(x, y) < limit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from roadscene2vec.util.fast_numpy import hypot_below, nonzero_2d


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


_FLOATS = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -0.0, 1e-160, 1e155, 5e-324])


@settings(max_examples=400, deadline=None)
@given(x=arrays(np.float64, st.integers(0, 12), elements=_FLOATS), data=st.data(),
       limit=_FLOATS | st.floats(0.01, 200.0))  # fmt: skip
def test_hypot_below_is_numpys(x, data, limit):
    y = data.draw(arrays(np.float64, x.shape, elements=_FLOATS))
    with np.errstate(over="ignore"):  # (hypot of huge values)
        expected = np.hypot(x, y) < limit
    np.testing.assert_array_equal(hypot_below(x, y, limit), expected)


@settings(max_examples=300, deadline=None)
@given(limit=st.floats(1e-3, 1e4), angle=st.floats(0.0, 2 * np.pi), steps=st.integers(-3, 3))
def test_hypot_below_at_the_limit(limit, angle, steps):
    # Points within a few ulp of the circle of radius ``limit``: where only hypot itself decides.
    r = limit
    for _ in range(abs(steps)):
        r = np.nextafter(r, np.inf if steps > 0 else 0.0)
    x, y = np.array([r * np.cos(angle), r, 0.0]), np.array([r * np.sin(angle), 0.0, r])
    np.testing.assert_array_equal(hypot_below(x, y, limit), np.hypot(x, y) < limit)


def test_hypot_below_other_dtypes_and_shapes():
    x32 = np.array([[3.0, 1e-3], [np.nan, 4.0]], dtype=np.float32)
    np.testing.assert_array_equal(hypot_below(x32, x32, 5.0), np.hypot(x32, x32) < 5.0)
    assert hypot_below(np.zeros((2, 3)), np.zeros((2, 3)), -1.0).shape == (2, 3)
    assert hypot_below(np.array([3.0]), np.array([4.0]), 5.0).tolist() == [False]  # exactly 5: not below


def test_hypot_below_column_major_and_strided_inputs():
    # A value just below the limit is decided by hypot itself: its answer must land in the result
    # whatever the inputs' memory layout.
    near = 5.0 * (1 - 1e-12)
    x = np.asfortranarray([[near, 1.0, 7.0], [0.0, 2.0, near]])
    y = np.zeros_like(x, order="F")
    for a, b in ((x, y), (x.T, y.T), (x[:, ::-1], y[:, ::-1])):
        got = hypot_below(a, b, 5.0)
        np.testing.assert_array_equal(got, np.hypot(a, b) < 5.0)
        assert got.sum() == 5  # all but the 7
