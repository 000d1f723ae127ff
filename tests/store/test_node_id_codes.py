"""Node-id codes kept from the batch to the nodes table: always the strings they stand for."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.columnar import batch_from_columns
from roadscene2vec.store import arrow_arrays as arrow
from roadscene2vec.store.chunks import concat_graphs, split_graphs
from roadscene2vec.store.tables import _node_id_column
from roadscene2vec.types.columns import FrameColumns
from roadscene2vec.util.codes import first_seen_codes, renumber_first_seen

CONFIGS = [load_extraction_config(preset=name) for name in ("default", "risk")]
EXTRACTORS = [GraphExtractor(config) for config in CONFIGS]


def _consistent(graphs) -> None:
    coded = graphs.coded_node_ids()
    assert coded is not None
    assert [coded.vocabulary[c] for c in coded.codes.tolist()] == list(graphs.node_ids)


@settings(max_examples=200, deadline=None)
@given(vocabulary=st.lists(st.sampled_from(["a", "b", "c", "car_1", "road", ""]), min_size=1, max_size=8),
       data=st.data())
def test_renumbering_codes_equals_coding_the_strings(vocabulary, data):
    codes = data.draw(st.lists(st.integers(0, len(vocabulary) - 1), max_size=40))
    strings = [vocabulary[c] for c in codes]
    found, distinct = renumber_first_seen(np.asarray(codes, dtype=np.int64), vocabulary)
    expected, expected_distinct = first_seen_codes(np.asarray(strings, dtype=object))
    assert found.tolist() == expected.tolist() and distinct == expected_distinct


@settings(max_examples=60, deadline=None)
@given(clip=strategies.clips())
def test_extracted_graphs_carry_codes_of_their_node_ids(clip):
    columns = FrameColumns.from_frames(clip.frames)
    for config, extractor in zip(CONFIGS, EXTRACTORS, strict=True):
        try:
            graphs = extractor.extract_batch(batch_from_columns(columns, config, clip_id=clip.clip_id))
        except SceneGraphError:
            continue
        _consistent(graphs)
        # The nodes table's column is the one coded from the strings.
        assert _node_id_column(graphs).equals(arrow.encode_strings(graphs.node_ids))
        halves = [graphs.num_frames // 2, graphs.num_frames - graphs.num_frames // 2]
        parts = split_graphs(graphs, halves)
        for part in parts:
            _consistent(part)
        again = concat_graphs(parts)
        _consistent(again)
        assert again.node_ids == graphs.node_ids
        # Codes are trusted only for the tuple they were made for.
        other = dataclasses.replace(graphs, node_ids=tuple(reversed(graphs.node_ids)))
        assert other.coded_node_ids() is None
        assert _node_id_column(other).equals(arrow.encode_strings(other.node_ids))
        # A batch without codes among others: the concatenation has none (its strings are coded).
        plain = dataclasses.replace(parts[0], node_id_codes=None)
        assert concat_graphs([plain, parts[1]]).coded_node_ids() is None
