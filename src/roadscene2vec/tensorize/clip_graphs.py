"""One clip as tensors: the frame graphs concatenated, plus the clip's labels."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch
from torch_geometric.data import Data

from roadscene2vec.errors import SceneGraphError


@dataclass(frozen=True, slots=True, eq=False)
class ClipGraphs:
    """The ``T`` frame graphs of one clip, concatenated (``N`` nodes, ``E`` edges in total).

    Frame ``t`` owns nodes ``node_ptr[t]:node_ptr[t+1]`` and edges ``edge_ptr[t]:edge_ptr[t+1]``;
    ``edge_index`` holds clip-level node rows (rows into ``x``), so frames never share nodes.

    Attributes:
        clip_id: Clip id.
        x: Node features (see the dataset's ``FeatureSpec``), float32 ``[N, F]``.
        edge_index: (source, target) rows into ``x``, int64 ``[2, E]``.
        edge_type: Relation index per edge, int64 ``[E]``.
        pos: ``(x_ego_m, y_ego_m)`` per node [m], float32 ``[N, 2]``; 0 where unknown.
        pos_mask: True where ``pos`` is known (actors; False for lanes and the road), bool ``[N]``.
        node_ptr: int64 ``[T + 1]``.
        edge_ptr: int64 ``[T + 1]``.
        frame_index: Source frame numbers, int64 ``[T]``.
        timestamp_s: Frame times since the clip start [s], float64 ``[T]``.
        y_frame: Per-frame label, int64 ``[T]`` (see the dataset's ``frame_label_mode``).
        y_clip: Clip label: 1 risky, 0 safe, -1 unknown (kept only when the task does not need it).
        risk_mean: Mean risk rating 1..5, NaN when unrated.
        collision: 1 / 0, -1 unknown.
        collision_frame: Source frame number of the first collision, -1 if none.
    """

    clip_id: str
    x: torch.Tensor
    edge_index: torch.Tensor
    edge_type: torch.Tensor
    pos: torch.Tensor
    pos_mask: torch.Tensor
    node_ptr: torch.Tensor
    edge_ptr: torch.Tensor
    frame_index: torch.Tensor
    timestamp_s: torch.Tensor
    y_frame: torch.Tensor
    y_clip: int
    risk_mean: float
    collision: int
    collision_frame: int

    @property
    def num_frames(self) -> int:
        """Number of frame graphs ``T``."""
        return int(self.frame_index.shape[0])

    @property
    def num_nodes(self) -> int:
        """Total nodes ``N``."""
        return int(self.x.shape[0])

    @property
    def num_edges(self) -> int:
        """Total edges ``E``."""
        return int(self.edge_type.shape[0])

    def frame(self, t: int) -> Data:
        """Frame ``t`` as a PyG ``Data`` (frame-local ``edge_index``; ``y`` = ``y_frame[t]``)."""
        if not 0 <= t < self.num_frames:
            raise IndexError(f"clip {self.clip_id!r}: frame position {t} outside 0..{self.num_frames - 1}")
        n0, n1 = int(self.node_ptr[t]), int(self.node_ptr[t + 1])
        e0, e1 = int(self.edge_ptr[t]), int(self.edge_ptr[t + 1])
        return Data(
            x=self.x[n0:n1],
            edge_index=self.edge_index[:, e0:e1] - n0,
            edge_type=self.edge_type[e0:e1],
            pos=self.pos[n0:n1],
            pos_mask=self.pos_mask[n0:n1],
            y=self.y_frame[t : t + 1],
            num_nodes=n1 - n0,
        )

    def to_data_list(self) -> list[Data]:
        """Every frame as a PyG ``Data``, in time order."""
        return [self.frame(t) for t in range(self.num_frames)]

    def with_features(self, x: torch.Tensor) -> ClipGraphs:
        """Copy with other node features (for transforms); ``x`` must have ``N`` rows."""
        if x.shape[0] != self.num_nodes:
            raise SceneGraphError(f"clip {self.clip_id!r}: new features have {x.shape[0]} rows, expected {self.num_nodes}")
        return replace(self, x=x)

    def validate(self) -> None:
        """Check shapes and index ranges (tests and debug mode).

        Raises:
            SceneGraphError: An inconsistency, named.
        """
        n, e, t = self.num_nodes, self.num_edges, self.num_frames
        where = f"clip {self.clip_id!r}"
        checks = [
            (self.edge_index.shape == (2, e), f"edge_index shape {tuple(self.edge_index.shape)}, expected (2, {e})"),
            (self.pos.shape == (n, 2) and self.pos_mask.shape == (n,), "pos/pos_mask shapes"),
            (self.node_ptr.shape == (t + 1,) and self.edge_ptr.shape == (t + 1,), "node_ptr/edge_ptr length"),
            (int(self.node_ptr[-1]) == n and int(self.edge_ptr[-1]) == e, "ptr totals"),
            (self.y_frame.shape == (t,) and self.timestamp_s.shape == (t,), "y_frame/timestamp_s length"),
        ]
        for ok, what in checks:
            if not ok:
                raise SceneGraphError(f"{where}: {what}")
        if e:
            frame_of_edge = torch.from_numpy(np.repeat(np.arange(t), self.edge_ptr.diff().numpy()))
            lo, hi = self.node_ptr[:-1][frame_of_edge], self.node_ptr[1:][frame_of_edge]
            if bool(((self.edge_index < lo) | (self.edge_index >= hi)).any()):
                raise SceneGraphError(f"{where}: an edge joins nodes of different frames or leaves its frame")
