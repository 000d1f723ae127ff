"""build_tables checks a part's graphs once over their concatenation, and still names the clip at fault."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fixtures.store_synthetic import NODE_KINDS, RELATIONS, synthetic_clips
from roadscene2vec.errors import SceneGraphError
from roadscene2vec.store.tables import build_tables, check_graphs


def _with(clip, **changes):
    return dataclasses.replace(clip, graphs=dataclasses.replace(clip.graphs, **changes))


def _clips():
    return synthetic_clips(4, num_frames=6)


def test_a_bad_value_names_its_clip():
    clips = _clips()
    bad = clips[2]
    edge_type = bad.graphs.edge_type.copy()
    edge_type[-1] = len(RELATIONS)  # outside the vocabulary
    clips[2] = _with(bad, edge_type=edge_type)
    with pytest.raises(SceneGraphError, match=f"clip {bad.clip_id!r}: relation index outside"):
        build_tables(clips, NODE_KINDS, RELATIONS)


def test_lengths_that_would_cancel_in_the_concatenation_are_refused():
    clips = _clips()
    a, b = clips[0], clips[1]
    clips[0] = _with(a, node_ids=(*a.graphs.node_ids, "extra"))  # one id too many ...
    clips[1] = _with(b, node_ids=b.graphs.node_ids[:-1])  # ... and one too few: the totals agree
    with pytest.raises(SceneGraphError, match=f"clip {a.clip_id!r}: array lengths disagree"):
        build_tables(clips, NODE_KINDS, RELATIONS)


def test_an_endpoint_beyond_its_frame_names_its_clip():
    clips = _clips()
    bad = clips[3]
    index = bad.graphs.edge_index.copy()
    first_frame_nodes = int(bad.graphs.node_ptr[1])
    index[0, 0] = first_frame_nodes  # a row of the next frame: inside the part, outside its frame
    clips[3] = _with(bad, edge_index=index)
    with pytest.raises(SceneGraphError, match=f"clip {bad.clip_id!r}: edge endpoint outside"):
        build_tables(clips, NODE_KINDS, RELATIONS)


def test_good_parts_give_the_tables_of_per_clip_checks():
    clips = _clips()
    for clip in clips:
        check_graphs(clip.clip_id, clip.graphs, len(NODE_KINDS), len(RELATIONS))
    tables = build_tables(clips, NODE_KINDS, RELATIONS)
    assert tables["frames"].num_rows == sum(c.graphs.num_frames for c in clips)
    assert tables["edges"].num_rows == sum(int(np.asarray(c.graphs.edge_ptr)[-1]) for c in clips)
