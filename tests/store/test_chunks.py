"""Frame-chunked extraction gives the same graphs as one pass, whatever the chunk budget."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures.seed_clips import seed_clips
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest.work import extract_columnar
from roadscene2vec.sources.original.columnar import read_clip_columns
from roadscene2vec.store.chunks import chunk_positions
from roadscene2vec.types.graph import NODE_COLUMNS


def test_chunks_respect_the_budget_and_cover_every_frame():
    actors = np.array([3, 3, 10, 1, 1, 1, 50, 2])
    chunks = list(chunk_positions(range(8), actors, pair_budget=200))
    assert np.concatenate(chunks).tolist() == list(range(8))
    for chunk in chunks:
        width = int(actors[chunk].max()) + 1
        assert len(chunk) == 1 or len(chunk) * width * width <= 200


@pytest.mark.parametrize("rules", ["default", "compat"])
def test_chunked_extraction_equals_one_pass(tmp_path, rules):
    config = load_extraction_config(None, rules=rules)
    for folder in seed_clips(tmp_path):
        clip = read_clip_columns(folder)
        whole = extract_columnar(clip, config, source_path=str(folder), pair_budget=10**12)
        parts = extract_columnar(clip, config, source_path=str(folder), pair_budget=1)
        if whole.skip is not None:
            assert parts.skip is not None
            continue
        a, b = whole.clip.graphs, parts.clip.graphs
        assert a.node_ids == b.node_ids
        for name in ("frame_index", "node_ptr", "node_kind", "edge_ptr", "edge_index", "edge_type"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (folder.name, name)
        for name in NODE_COLUMNS:
            assert np.array_equal(a.node_values[name], b.node_values[name], equal_nan=True), (folder.name, name)
