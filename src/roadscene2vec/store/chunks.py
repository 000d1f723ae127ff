"""Extraction of long or crowded clips in frame chunks, so peak memory is set by a budget, not the clip.

The relation rules work on padded ``[F, M, M]`` pair arrays (``F`` frames, ``M`` actors of the
most crowded frame), so a whole clip of 4,000 actors x 100 frames needs tens of gigabytes at
once. Frames are independent for the rules, so the kept frames are cut into consecutive chunks
whose padded pair count ``frames x M_chunk^2`` stays within ``pair_budget`` (at least one frame
per chunk), each chunk is extracted alone and the graphs are concatenated: the same graphs as
one pass (tested), with memory bounded by the budget.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from itertools import chain

import numpy as np

from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch, NodeIdCodes
from roadscene2vec.util.codes import merge_codes

#: Default padded actor pairs per chunk (about 4,000 actors x 1 frame, or 450 x 20).
DEFAULT_PAIR_BUDGET = 16_000_000


def chunk_positions(positions: Sequence[int], actors_per_frame: np.ndarray, pair_budget: int) -> Iterator[np.ndarray]:
    """Consecutive runs of ``positions`` whose ``len(run) * max(actors)^2`` fits ``pair_budget``.

    Args:
        positions: Kept frame positions, increasing.
        actors_per_frame: Actors (ego included) of every frame of the clip, indexed by position.
        pair_budget: Padded pairs allowed per chunk (a single frame above it is its own chunk).
    """
    kept = np.asarray(positions, dtype=np.int64)
    if kept.shape[0] == 0:
        return
    widest_all = int(np.asarray(actors_per_frame)[kept].max()) + 1
    if kept.shape[0] * widest_all * widest_all <= pair_budget:
        yield kept  # the usual case: everything fits one chunk (no loop over frames)
        return
    start, widest = 0, 0
    for i, position in enumerate(kept):
        wide = max(widest, int(actors_per_frame[position]) + 1)  # + 1: lanes/road nodes pad too
        if i > start and (i - start + 1) * wide * wide > pair_budget:
            yield kept[start:i]
            start, wide = i, int(actors_per_frame[position]) + 1
        widest = wide
    if start < kept.shape[0]:
        yield kept[start:]


def concat_graphs(batches: Sequence[GraphBatch]) -> GraphBatch:
    """One :class:`GraphBatch` of consecutive batches' frames (edge rows are frame-local: unchanged)."""
    if len(batches) == 1:
        return batches[0]

    def ptr(name: str) -> np.ndarray:
        offsets = np.cumsum([0] + [int(getattr(b, name)[-1]) for b in batches])
        return np.concatenate([[0]] + [np.asarray(getattr(b, name))[1:] + off for b, off in zip(batches, offsets, strict=False)])

    node_ids = tuple(chain.from_iterable(b.node_ids for b in batches))  # C-level: no Python step per node
    coded = [b.coded_node_ids() for b in batches]
    codes = None
    if all(c is not None for c in coded):  # the extractor's codes, on one vocabulary
        codes = NodeIdCodes(node_ids, *merge_codes(coded))
    return GraphBatch(
        frame_index=np.concatenate([b.frame_index for b in batches]).astype(np.int64),
        node_ptr=ptr("node_ptr").astype(np.int64),
        node_ids=node_ids,
        node_kind=np.concatenate([b.node_kind for b in batches]),
        node_values={k: np.concatenate([np.asarray(b.node_values[k]) for b in batches]) for k in NODE_COLUMNS},
        edge_ptr=ptr("edge_ptr").astype(np.int64),
        edge_index=np.concatenate([b.edge_index for b in batches], axis=1),
        edge_type=np.concatenate([b.edge_type for b in batches]),
        node_id_codes=codes,
    )


def extract_in_chunks(positions: Sequence[int], actors_per_frame: np.ndarray, pair_budget: int,
                      extract: Callable[[np.ndarray], GraphBatch]) -> GraphBatch:  # fmt: skip
    """``extract(chunk_positions)`` per chunk (see :func:`chunk_positions`), concatenated."""
    return concat_graphs([extract(chunk) for chunk in chunk_positions(positions, actors_per_frame, pair_budget)])


def split_graphs(graphs: GraphBatch, frames: Sequence[int]) -> list[GraphBatch]:
    """Inverse of :func:`concat_graphs`: consecutive batches of ``frames[i]`` frames each."""
    if len(frames) == 1:
        return [graphs]
    bounds = np.cumsum([0, *frames])
    if int(bounds[-1]) != graphs.num_frames:
        raise ValueError(f"split_graphs: {int(bounds[-1])} frames asked of a batch of {graphs.num_frames}")
    node_ptr, edge_ptr = np.asarray(graphs.node_ptr), np.asarray(graphs.edge_ptr)
    coded = graphs.coded_node_ids()
    out = []
    for f0, f1 in zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True):
        n0, n1, e0, e1 = int(node_ptr[f0]), int(node_ptr[f1]), int(edge_ptr[f0]), int(edge_ptr[f1])
        ids = graphs.node_ids[n0:n1]
        out.append(GraphBatch(
            frame_index=np.asarray(graphs.frame_index[f0:f1], dtype=np.int64), node_ptr=node_ptr[f0 : f1 + 1] - n0,
            node_ids=ids, node_kind=graphs.node_kind[n0:n1],
            node_values={k: np.asarray(v)[n0:n1] for k, v in graphs.node_values.items()},
            edge_ptr=edge_ptr[f0 : f1 + 1] - e0, edge_index=graphs.edge_index[:, e0:e1], edge_type=graphs.edge_type[e0:e1],
            node_id_codes=None if coded is None else NodeIdCodes(ids, coded.codes[n0:n1], coded.vocabulary),
        ))  # fmt: skip
    return out
