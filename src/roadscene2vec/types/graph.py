"""Scene graphs of single frames, as structure-of-arrays (numpy, no torch).

A :class:`FrameGraph` is what extraction produces for one frame and what the store writes as rows
of its ``nodes`` and ``edges`` tables. Node kinds and relations are indices into vocabularies that
belong to the extraction config (and are saved in the store's manifest), so the arrays stay small.

Ego frame: the ego's position is the origin, ``x`` points along the ego heading and ``y`` to the
ego's left (right-handed, as ISO 8855); metres, radians counter-clockwise from ``x``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from roadscene2vec.errors import SceneGraphError

#: Named per-node columns every graph carries (NaN where a node has no such quantity, e.g. lanes).
NODE_COLUMNS: tuple[str, ...] = (
    "x_ego_m",  # position along the ego heading [m]
    "y_ego_m",  # position to the ego's left [m]
    "vx_ego_mps",  # velocity relative to the ego, ego frame [m/s]
    "vy_ego_mps",
    "heading_ego_rad",  # heading relative to the ego's, wrapped to (-pi, pi] [rad]
    "distance_m",  # ground distance from the ego [m]
)


@dataclass(frozen=True, slots=True, eq=False)
class FrameGraph:
    """Typed directed multigraph of one frame.

    Attributes:
        frame_index: Source frame number.
        node_ids: Stable node names, unique within the frame (``"ego"``, ``"car_12"``, ``"lane_1"``,
            ``"road"``). Shape ``[N]``.
        node_kind: Index of each node's kind in the node vocabulary, int64 ``[N]``.
        node_values: Named float32 columns of shape ``[N]`` (see :data:`NODE_COLUMNS`).
        edge_index: ``[2, E]`` int64 (source row, target row) into the node arrays. An edge
            ``(s, t)`` with relation ``r`` reads "node s is r of node t" (``car_1 inSFrontOf ego``).
        edge_type: Index of each edge's relation in the relation vocabulary, int64 ``[E]``.
    """

    frame_index: int
    node_ids: tuple[str, ...]
    node_kind: np.ndarray
    node_values: Mapping[str, np.ndarray] = field(default_factory=dict)
    edge_index: np.ndarray = field(default_factory=lambda: np.zeros((2, 0), dtype=np.int64))
    edge_type: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        ids = tuple(self.node_ids)
        set_(self, "node_ids", ids)
        n = len(ids)
        if len(set(ids)) != n:
            raise SceneGraphError(f"frame {self.frame_index}: duplicate node ids in {ids!r}")
        kind = np.asarray(self.node_kind, dtype=np.int64).reshape(-1)
        if kind.shape != (n,):
            raise SceneGraphError(
                f"frame {self.frame_index}: node_kind has {kind.shape[0]} entries for {n} nodes"
            )
        set_(self, "node_kind", kind)
        values = {}
        for name in NODE_COLUMNS:
            column = self.node_values.get(name)
            column = np.full(n, np.nan, np.float32) if column is None else np.asarray(column, np.float32)
            if column.shape != (n,):
                raise SceneGraphError(
                    f"frame {self.frame_index}: node column {name!r} has shape {column.shape}, expected ({n},)"
                )
            values[name] = column
        unknown = set(self.node_values) - set(NODE_COLUMNS)
        if unknown:
            raise SceneGraphError(f"frame {self.frame_index}: unknown node columns {sorted(unknown)}")
        set_(self, "node_values", values)
        edges = np.asarray(self.edge_index, dtype=np.int64)
        if edges.size == 0:
            edges = edges.reshape(2, 0)
        if edges.ndim != 2 or edges.shape[0] != 2:
            raise SceneGraphError(f"frame {self.frame_index}: edge_index must be [2, E], found {edges.shape}")
        types = np.asarray(self.edge_type, dtype=np.int64).reshape(-1)
        if types.shape[0] != edges.shape[1]:
            raise SceneGraphError(
                f"frame {self.frame_index}: {edges.shape[1]} edges but {types.shape[0]} edge types"
            )
        if edges.size and (edges.min() < 0 or edges.max() >= n):
            raise SceneGraphError(
                f"frame {self.frame_index}: edge endpoint outside 0..{n - 1} (found {edges.min()}..{edges.max()})"
            )
        set_(self, "edge_index", edges)
        set_(self, "edge_type", types)

    @property
    def num_nodes(self) -> int:
        """Number of nodes ``N``."""
        return len(self.node_ids)

    @property
    def num_edges(self) -> int:
        """Number of edges ``E``."""
        return int(self.edge_type.shape[0])

    def edge_triples(self) -> set[tuple[str, int, str]]:
        """The edges as a set of ``(source id, relation index, target id)`` (for comparisons)."""
        src, dst = self.edge_index
        return {
            (self.node_ids[s], int(r), self.node_ids[t])
            for s, t, r in zip(src.tolist(), dst.tolist(), self.edge_type.tolist(), strict=True)
        }

    def equals(self, other: FrameGraph, *, atol: float = 1e-5) -> bool:
        """Same nodes (ids, kinds, values within ``atol``) and the same multiset of edges."""
        if self.frame_index != other.frame_index or self.node_ids != other.node_ids:
            return False
        if not np.array_equal(self.node_kind, other.node_kind):
            return False
        for name in NODE_COLUMNS:
            if not np.allclose(self.node_values[name], other.node_values[name], atol=atol, equal_nan=True):
                return False
        mine = sorted(zip(*self.edge_index.tolist(), self.edge_type.tolist(), strict=True))
        theirs = sorted(zip(*other.edge_index.tolist(), other.edge_type.tolist(), strict=True))
        return mine == theirs


@dataclass(frozen=True, slots=True, eq=False)
class NodeIdCodes:
    """:attr:`GraphBatch.node_ids` as integer codes, kept by the extractor for the store's writer.

    The writer stores node ids dictionary-coded; coding the 120,000 ids of 100 clips again by
    hashing them took 6-8 ms of a 0.15 s re-extraction (2026-12-25). A batch trusts the codes only for the very tuple
    they were made for (:meth:`GraphBatch.coded_node_ids`), so a batch rebuilt with other ids
    (``dataclasses.replace``) falls back to coding its strings.

    Attributes:
        ids: The node ids the codes describe.
        codes: int64 ``[N]``, ``vocabulary[codes[i]] == ids[i]``.
        vocabulary: The names coded (entries may repeat; not all need be used).
    """

    ids: tuple[str, ...]
    codes: np.ndarray
    vocabulary: tuple[str, ...]


@dataclass(frozen=True, slots=True, eq=False)
class GraphBatch:
    """The graphs of many frames, concatenated (what a vectorised extractor returns at once).

    Frame ``f`` owns nodes ``node_ptr[f]:node_ptr[f+1]`` and edges ``edge_ptr[f]:edge_ptr[f+1]``;
    ``edge_index`` holds frame-local node rows (as in :class:`FrameGraph`).

    Attributes:
        frame_index: Source frame numbers, int64 ``[F]``.
        node_ptr: int64 ``[F + 1]`` offsets into the node arrays.
        node_ids: Node names, ``[N]`` in total.
        node_kind: int64 ``[N]``.
        node_values: Named float32 ``[N]`` columns (all of :data:`NODE_COLUMNS`).
        edge_ptr: int64 ``[F + 1]`` offsets into the edge arrays.
        edge_index: int64 ``[2, E]``, frame-local node rows.
        edge_type: int64 ``[E]``.
        node_id_codes: The node ids' codes, when the extractor kept them (:class:`NodeIdCodes`).
    """

    frame_index: np.ndarray
    node_ptr: np.ndarray
    node_ids: tuple[str, ...]
    node_kind: np.ndarray
    node_values: Mapping[str, np.ndarray]
    edge_ptr: np.ndarray
    edge_index: np.ndarray
    edge_type: np.ndarray
    node_id_codes: NodeIdCodes | None = None

    def coded_node_ids(self) -> NodeIdCodes | None:
        """The codes of :attr:`node_ids`, if this batch carries codes made for this very tuple."""
        coded = self.node_id_codes
        return coded if coded is not None and coded.ids is self.node_ids else None

    @property
    def num_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.frame_index.shape[0])

    def frame(self, position: int) -> FrameGraph:
        """The graph of the frame at ``position`` (0-based position in this batch)."""
        n0, n1 = int(self.node_ptr[position]), int(self.node_ptr[position + 1])
        e0, e1 = int(self.edge_ptr[position]), int(self.edge_ptr[position + 1])
        return FrameGraph(
            frame_index=int(self.frame_index[position]),
            node_ids=self.node_ids[n0:n1],
            node_kind=self.node_kind[n0:n1],
            node_values={k: v[n0:n1] for k, v in self.node_values.items()},
            edge_index=self.edge_index[:, e0:e1],
            edge_type=self.edge_type[e0:e1],
        )

    def to_frame_graphs(self) -> list[FrameGraph]:
        """Split into one :class:`FrameGraph` per frame."""
        return [self.frame(i) for i in range(self.num_frames)]

    @staticmethod
    def from_frame_graphs(graphs: list[FrameGraph]) -> GraphBatch:
        """Concatenate frame graphs (inverse of :meth:`to_frame_graphs`)."""
        node_counts = [g.num_nodes for g in graphs]
        edge_counts = [g.num_edges for g in graphs]
        return GraphBatch(
            frame_index=np.asarray([g.frame_index for g in graphs], dtype=np.int64),
            node_ptr=np.concatenate([[0], np.cumsum(node_counts)]).astype(np.int64),
            node_ids=tuple(i for g in graphs for i in g.node_ids),
            node_kind=np.concatenate([g.node_kind for g in graphs] or [np.zeros(0, np.int64)]),
            node_values={
                k: np.concatenate([g.node_values[k] for g in graphs] or [np.zeros(0, np.float32)])
                for k in NODE_COLUMNS
            },
            edge_ptr=np.concatenate([[0], np.cumsum(edge_counts)]).astype(np.int64),
            edge_index=np.concatenate([g.edge_index for g in graphs] or [np.zeros((2, 0), np.int64)], axis=1),
            edge_type=np.concatenate([g.edge_type for g in graphs] or [np.zeros(0, np.int64)]),
        )
