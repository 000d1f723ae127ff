"""Building a :class:`GraphBatch` from padded node blocks and per-frame edge lists."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch


@dataclass(frozen=True, slots=True, eq=False)
class Edges:
    """Edges of many frames: frame position, source row, target row and relation, int64 ``[E]``."""

    frame: np.ndarray
    source: np.ndarray
    target: np.ndarray
    relation: np.ndarray

    @staticmethod
    def concat(parts: Sequence[Edges]) -> Edges:
        """All of ``parts``, in order."""
        if not parts:
            empty = np.zeros(0, dtype=np.int64)
            return Edges(empty, empty, empty, empty)
        return Edges(*(np.concatenate([getattr(p, n) for p in parts]).astype(np.int64, copy=False)
                       for n in ("frame", "source", "target", "relation")))

    def take(self, order: np.ndarray) -> Edges:
        """The edges reordered by ``order``."""
        return Edges(self.frame[order], self.source[order], self.target[order], self.relation[order])


@dataclass(frozen=True, slots=True, eq=False)
class MergedEdges:
    """Edges of many frames merged frame by frame (what :func:`interleave` gives).

    Attributes:
        index: int64 ``[2, E]``, sources over targets: a graph batch's ``edge_index`` as it is.
        relation: int64 ``[E]``.
        per_frame: int64 ``[F]`` edges of each frame (the edges of frame ``f`` follow those of
            the frames before it).
    """

    index: np.ndarray
    relation: np.ndarray
    per_frame: np.ndarray


def interleave(groups: Sequence[Edges], num_frames: int) -> MergedEdges:
    """Merge edge groups, each sorted by frame, into one: per frame, group 0's edges, then 1's, ...

    A counting sort: every edge's destination is its frame's start, plus the edges of the earlier
    groups in that frame, plus its rank within its group and frame. Each group's frame bounds
    come from a binary search of its sorted frames (``F`` searches, not a count over every
    edge), each edge's shift from one ``repeat`` per frame, and the merged frames are written in
    order, not scattered: 11.8 against 8.5 ms for the 300,000 edges of 100 highway clips
    (2026-12-25). The merged edges carry no frame column: the counting sort's per-frame totals
    say where each frame's edges are (counted again from a frame column, they took 1.7 ms per
    12,800 frames, 2026-12-25).
    """
    frames = np.arange(num_frames + 1)
    bounds = [np.searchsorted(g.frame, frames) for g in groups]  # [F + 1]: each frame's first edge, then the size
    counts = [np.diff(b) for b in bounds]
    total = np.sum(counts, axis=0) if counts else np.zeros(num_frames, dtype=np.int64)
    offset = np.cumsum(total) - total
    size = int(total.sum())
    # Sources and targets written into the two rows of one block: the graphs' edge_index, with
    # no [2, E] stack made afterwards (a 4.8 MB copy per 10,000 frames).
    pair = np.empty((2, size), dtype=np.int64)
    relation = np.empty(size, dtype=np.int64)
    for group, bound, count in zip(groups, bounds, counts, strict=True):
        dest = np.arange(group.frame.size) + np.repeat(offset - bound[:-1], count)
        pair[0][dest], pair[1][dest], relation[dest] = group.source, group.target, group.relation
        offset += count
    return MergedEdges(pair, relation, total.astype(np.int64, copy=False))


def edge_index(edges: Edges) -> np.ndarray:
    """int64 ``[2, E]``: the edges' sources over their targets (a new array)."""
    return np.stack([edges.source, edges.target]).astype(np.int64, copy=False).reshape(2, -1)


def node_values(xy_m: np.ndarray, heading_rad: np.ndarray, v_mps: np.ndarray) -> dict[str, np.ndarray]:
    """The :data:`NODE_COLUMNS` of positioned nodes, float32, ego frame.

    Args:
        xy_m: ``[..., 2]`` positions [m].
        heading_rad: ``[...]`` relative headings [rad].
        v_mps: ``[..., 2]`` relative velocities [m/s].
    """
    x, y = xy_m[..., 0], xy_m[..., 1]
    return {
        "x_ego_m": x, "y_ego_m": y, "vx_ego_mps": v_mps[..., 0], "vy_ego_mps": v_mps[..., 1],
        "heading_ego_rad": heading_rad, "distance_m": np.hypot(x, y).astype(np.float32),
    }


def assemble(frame_index: np.ndarray, ids: np.ndarray, kinds: np.ndarray, mask: np.ndarray,
             values: Mapping[str, np.ndarray], edges: Edges, *, sorted_by_frame: bool = False) -> GraphBatch:
    """One :class:`GraphBatch` from padded per-frame node columns.

    Args:
        frame_index: ``[F]`` source frame numbers.
        ids: object ``[F, C]`` node ids; the nodes of frame ``f`` are ``ids[f, mask[f]]`` in order.
        kinds: ``[F, C]`` node-kind indices.
        mask: bool ``[F, C]`` which columns are nodes.
        values: Column name -> ``[F, C]`` floats (NaN where a node has no such value).
        edges: Frame-local rows; kept in order within a frame.
        sorted_by_frame: ``edges.frame`` is already non-decreasing.
    """
    F = int(frame_index.shape[0])
    per_frame = mask.sum(axis=1)
    if not sorted_by_frame and edges.frame.size:
        edges = edges.take(np.argsort(edges.frame, kind="stable"))
    counts = np.bincount(edges.frame, minlength=F) if edges.frame.size else np.zeros(F, dtype=np.int64)
    return GraphBatch(
        frame_index=np.asarray(frame_index, dtype=np.int64),
        node_ptr=np.concatenate([[0], np.cumsum(per_frame)]).astype(np.int64),
        node_ids=tuple(ids[mask].tolist()),
        node_kind=kinds[mask].astype(np.int64),
        node_values={name: np.asarray(values[name], dtype=np.float32)[mask] for name in NODE_COLUMNS},
        edge_ptr=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        edge_index=edge_index(edges),
        edge_type=edges.relation.astype(np.int64, copy=False),
    )
