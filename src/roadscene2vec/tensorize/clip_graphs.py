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

    def take_frames(self, positions: np.ndarray) -> ClipGraphs:
        """Copy with only the frames at ``positions`` (increasing frame positions ``[T']``).

        Node rows, edges and per-frame values of the kept frames are kept in order; edge rows are
        renumbered into the new ``x``. Clip-level labels (``y_clip``, ``collision_frame``, ...)
        are unchanged, and ``frame_index`` keeps the source frame numbers, so lead times and
        per-frame outputs still refer to the source clip.
        """
        positions = np.asarray(positions, dtype=np.int64)
        t = self.num_frames
        if positions.ndim != 1 or (positions.size and (positions.min() < 0 or positions.max() >= t)) or (
            np.diff(positions) <= 0
        ).any():
            raise SceneGraphError(f"clip {self.clip_id!r}: frame positions must increase within 0..{t - 1}")
        node_ptr, edge_ptr = self.node_ptr.numpy(), self.edge_ptr.numpy()
        node_counts, edge_counts = np.diff(node_ptr)[positions], np.diff(edge_ptr)[positions]
        nodes = _ranges(node_ptr[positions], node_counts)
        edges = _ranges(edge_ptr[positions], edge_counts)
        new_node_ptr = np.zeros(positions.size + 1, dtype=np.int64)
        np.cumsum(node_counts, out=new_node_ptr[1:])
        new_edge_ptr = np.zeros(positions.size + 1, dtype=np.int64)
        np.cumsum(edge_counts, out=new_edge_ptr[1:])
        # An edge of kept frame j moves by (new start of j) - (old start of j).
        shift = np.repeat(new_node_ptr[:-1] - node_ptr[positions], edge_counts)
        edge_index = self.edge_index.numpy()[:, edges] + shift
        pick_nodes, pick_frames = torch.from_numpy(nodes), torch.from_numpy(positions)
        return replace(
            self,
            x=self.x[pick_nodes], edge_index=torch.from_numpy(edge_index), edge_type=self.edge_type[torch.from_numpy(edges)],
            pos=self.pos[pick_nodes], pos_mask=self.pos_mask[pick_nodes],
            node_ptr=torch.from_numpy(new_node_ptr), edge_ptr=torch.from_numpy(new_edge_ptr),
            frame_index=self.frame_index[pick_frames], timestamp_s=self.timestamp_s[pick_frames],
            y_frame=self.y_frame[pick_frames],
        )  # fmt: skip

    def every(self, stride: int) -> ClipGraphs:
        """Every ``stride``-th frame from the first (``self`` when ``stride`` is 1)."""
        if stride < 1:
            raise SceneGraphError(f"clip {self.clip_id!r}: frame stride must be >= 1, found {stride}")
        return self if stride == 1 else self.take_frames(np.arange(0, self.num_frames, stride))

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


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The concatenated ranges ``starts[i] : starts[i] + counts[i]``, int64."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    return np.arange(total, dtype=np.int64) + offsets


@dataclass(frozen=True)
class FrameStride:
    """Dataset transform keeping every ``stride``-th frame of each clip (see :meth:`ClipGraphs.every`)."""

    stride: int

    def __call__(self, clip: ClipGraphs) -> ClipGraphs:
        return clip.every(self.stride)
