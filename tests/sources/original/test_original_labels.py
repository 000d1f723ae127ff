"""label.txt / ignore.txt / metadata.txt semantics, including the original's neutral-is-risky rule."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.sources.original.labels import (
    format_label_text,
    parse_label_text,
    read_ignore,
    read_labels,
    read_metadata,
)
from roadscene2vec.types import Labels

P = Path("label.txt")


@pytest.mark.parametrize(
    ("text", "mean", "count"),
    [
        ("0, 1", 3.0, 1),
        ("-2.0, 4", 1.0, 4),
        ("2, 2", 5.0, 2),
        ("0.5", 3.5, 1),
        ("  -0.25 , 3.0 \nextra", 2.75, 3),
    ],
)
def test_parse_label_text(text, mean, count):
    assert parse_label_text(text, P) == (mean, count)


@given(st.lists(st.integers(1, 5), min_size=1, max_size=20))
def test_annotator_running_mean_round_trips_through_label_text(ratings):
    # The annotator folds ratings r into a running mean of r - 3; label.txt stores that mean.
    labels = Labels()
    for rating in ratings:
        labels = labels.with_rating(rating)
    mean, count = parse_label_text(format_label_text(labels), P)
    assert count == len(ratings)
    assert mean == pytest.approx(sum(ratings) / len(ratings), abs=1e-12)
    # Binarised as the original: centred mean >= 0 <=> mean rating >= 3.
    assert Labels(mean, count).risky == (sum(r - 3 for r in ratings) / len(ratings) >= -1e-12)


def test_neutral_is_risky_by_default_and_threshold_is_configurable(tmp_path):
    (tmp_path / "label.txt").write_text("0.0, 2")
    assert read_labels(tmp_path).risky is True
    assert read_labels(tmp_path, risky_threshold=3.5).risky is False
    assert read_labels(tmp_path / "missing").is_rated is False


@pytest.mark.parametrize(("text", "ignored"), [("0", False), ("1", True), (" 2\n", True), ("-1", True)])
def test_ignore_file(tmp_path, text, ignored):
    (tmp_path / "ignore.txt").write_text(text)
    assert read_ignore(tmp_path) is ignored


def test_missing_ignore_and_metadata(tmp_path):
    assert read_ignore(tmp_path) is False and read_metadata(tmp_path) == {}


def test_metadata_nested_objects_become_plain_dicts(tmp_path):
    (tmp_path / "metadata.txt").write_text('{"weather": {"fog_density": 2.5}, "presets": [1, 2]}')
    value = read_metadata(tmp_path)
    assert value == {"weather": {"fog_density": 2.5}, "presets": [1, 2]}
    assert type(value["weather"]) is dict
