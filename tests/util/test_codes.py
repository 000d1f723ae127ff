"""`first_seen_codes`: codes in first-appearance order, whichever of its two ways it takes."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.util.codes import first_seen_codes


def test_known_answer():
    codes, distinct = first_seen_codes(np.array(["b", "a", "b", "c", "a"], dtype=object))
    assert codes.tolist() == [0, 1, 0, 2, 1] and distinct == ["b", "a", "c"]
    codes, distinct = first_seen_codes([])
    assert codes.tolist() == [] and distinct == []


@given(st.lists(st.sampled_from(["", "x", "y", "lane", "ü", "a_b"]) | st.text(max_size=3), max_size=60))
def test_codes_index_the_distinct_values_in_first_seen_order(items):
    array = np.empty(len(items), dtype=object)
    array[:] = items
    for values in (array, items):  # few distinct values take the comparison path, many the dict path
        codes, distinct = first_seen_codes(values)
        assert codes.dtype == np.int64
        assert [distinct[c] for c in codes.tolist()] == items
        assert distinct == list(dict.fromkeys(items))


def test_values_beyond_the_probe_and_non_strings_take_the_dict_path():
    items = ["a"] * 3000 + ["b", "c", "d", "e", "f", "a"]  # the first rows show one value, five more follow
    array = np.empty(len(items), dtype=object)
    array[:] = items
    codes, distinct = first_seen_codes(array)
    assert distinct == ["a", "b", "c", "d", "e", "f"] and codes[-7:].tolist() == [0, 1, 2, 3, 4, 5, 0]
    mixed = np.empty(3, dtype=object)
    mixed[:] = [1, "1", 1]
    codes, distinct = first_seen_codes(mixed)
    assert codes.tolist() == [0, 1, 0] and distinct == [1, "1"]


@given(st.lists(st.integers(0, 40), max_size=200))
def test_compact_codes_is_unique_with_inverse(values):
    from roadscene2vec.util.codes import compact_codes

    codes = np.asarray(values, dtype=np.int64)
    present, inverse = compact_codes(codes, 41)
    expected, expected_inverse = np.unique(codes, return_inverse=True)
    assert present.tolist() == expected.tolist() and inverse.tolist() == expected_inverse.reshape(-1).tolist()


# -- StringCodes: strings kept with the codes a reader had -------------------------------------

_WORDS = st.sampled_from(["", "a", "b", "car", "ü", "lane_1"])


@st.composite
def _coded(draw):
    """Codes into a vocabulary whose entries may repeat or go unused, in any order."""
    vocabulary = draw(st.lists(_WORDS, max_size=6))
    codes = draw(st.lists(st.integers(0, len(vocabulary) - 1), max_size=40)) if vocabulary else []
    return np.asarray(codes, dtype=np.int32), vocabulary


@given(_coded())
def test_string_codes_are_the_strings_and_their_first_seen_codes(coded):
    from roadscene2vec.util.codes import StringCodes

    codes, vocabulary = coded
    kept = StringCodes.build(codes, vocabulary)
    assert kept.strings.dtype == object and kept.strings.tolist() == [vocabulary[c] for c in codes.tolist()]
    assert len(set(kept.vocabulary)) == len(kept.vocabulary)  # distinct: equal strings, equal codes
    assert [kept.vocabulary[c] for c in kept.codes.tolist()] == kept.strings.tolist()
    found, distinct = kept.first_seen()
    expected, expected_distinct = first_seen_codes(kept.strings)
    assert found.tolist() == expected.tolist() and distinct == expected_distinct
    rows = np.arange(len(codes))[::2]
    assert kept.take(rows).strings.tolist() == kept.strings[rows].tolist()
    assert kept.take(rows).first_seen()[1] == first_seen_codes(kept.strings[rows])[1]


@given(st.lists(_coded(), max_size=4))
def test_concatenated_string_codes_are_those_of_the_concatenated_strings(parts):
    from roadscene2vec.util.codes import StringCodes, concat_first_seen, concat_string_codes

    kept = [StringCodes.build(codes, vocabulary) for codes, vocabulary in parts]
    strings = np.concatenate([k.strings for k in kept]) if kept else np.zeros(0, dtype=object)
    merged = concat_string_codes(kept)
    assert merged.strings.tolist() == strings.tolist()
    assert [merged.vocabulary[c] for c in merged.codes.tolist()] == strings.tolist()
    codes, distinct = concat_first_seen(kept)
    expected, expected_distinct = first_seen_codes(strings)
    assert codes.tolist() == expected.tolist() and distinct == expected_distinct


def test_a_code_outside_the_vocabulary_is_refused():
    import pytest

    from roadscene2vec.util.codes import StringCodes

    for codes in ([0, 2], [-1]):
        with pytest.raises(ValueError, match="outside"):
            StringCodes.build(np.asarray(codes), ["a", "b"])
