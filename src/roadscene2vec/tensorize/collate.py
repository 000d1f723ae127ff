"""Batch many clips at once: every frame graph of every clip in one PyG ``Batch``.

The collate concatenates per-clip arrays with offsets (a Python loop over clips, none over
frames), so batching 32 clips of 20 frames costs about as much as batching 32 graphs.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
import torch
from torch_geometric.data import Batch

from roadscene2vec.errors import ValidationError
from roadscene2vec.tensorize.clip_graphs import ClipGraphs


@dataclass(frozen=True, slots=True, eq=False)
class ClipBatch:
    """``C`` clips with ``G`` frame graphs, ``N`` nodes and ``E`` edges in total.

    Frames of a clip are contiguous and in time order: clip ``c`` owns frame graphs
    ``clip_ptr[c]:clip_ptr[c+1]``. Node and edge tensors are those of :attr:`graphs`.

    Attributes:
        x: Node features, float32 ``[N, F]``.
        edge_index: Global (source, target) node rows, int64 ``[2, E]``.
        edge_type: Relation index, int64 ``[E]``.
        pos: ``(x_ego_m, y_ego_m)`` [m], float32 ``[N, 2]``; NaN replaced by 0, see ``pos_mask``.
        pos_mask: True where ``pos`` is known, bool ``[N]``.
        batch: Frame-graph index of each node, int64 ``[N]`` (values ``0..G-1``).
        ptr: Node offsets of the frame graphs, int64 ``[G + 1]``.
        frame_clip: Clip index of each frame graph, int64 ``[G]``.
        clip_ptr: Frame-graph offsets of the clips, int64 ``[C + 1]``.
        frame_index: Source frame number of each frame graph, int64 ``[G]``.
        timestamp_s: Time of each frame graph since its clip start [s], float64 ``[G]``.
        y_frame: Per-frame label, int64 ``[G]``.
        y_clip: Clip label (1 risky, 0 safe, -1 unknown), int64 ``[C]``.
        risk_mean: Mean risk rating 1..5 (NaN unrated), float32 ``[C]``.
        collision: 1 / 0 / -1 unknown, int64 ``[C]``.
        collision_frame: Source frame number of the first collision, -1 if none, int64 ``[C]``.
        clip_ids: The ``C`` clip ids.
        graphs: PyG ``Batch`` of the ``G`` frame graphs (``x``, ``edge_index``, ``edge_type``,
            ``pos``, ``pos_mask``, ``y`` = ``y_frame``, ``batch``, ``ptr``); ``to_data_list()`` works.
    """

    x: torch.Tensor
    edge_index: torch.Tensor
    edge_type: torch.Tensor
    pos: torch.Tensor
    pos_mask: torch.Tensor
    batch: torch.Tensor
    ptr: torch.Tensor
    frame_clip: torch.Tensor
    clip_ptr: torch.Tensor
    frame_index: torch.Tensor
    timestamp_s: torch.Tensor
    y_frame: torch.Tensor
    y_clip: torch.Tensor
    risk_mean: torch.Tensor
    collision: torch.Tensor
    collision_frame: torch.Tensor
    clip_ids: list[str]
    graphs: Batch

    @property
    def num_clips(self) -> int:
        """Number of clips ``C``."""
        return len(self.clip_ids)

    @property
    def num_graphs(self) -> int:
        """Number of frame graphs ``G``."""
        return int(self.frame_clip.shape[0])

    @property
    def num_nodes(self) -> int:
        """Number of nodes ``N``."""
        return int(self.x.shape[0])

    @property
    def frames_per_clip(self) -> torch.Tensor:
        """Frame graphs per clip, int64 ``[C]``."""
        return self.clip_ptr.diff()

    def to(self, device: torch.device | str, non_blocking: bool = False) -> ClipBatch:
        """Copy with every tensor on ``device``."""
        return self._map(lambda t: t.to(device, non_blocking=non_blocking))

    def pin_memory(self) -> ClipBatch:
        """Copy in pinned memory (used by ``DataLoader(pin_memory=True)``)."""
        return self._map(lambda t: t.pin_memory())

    def _map(self, fn) -> ClipBatch:
        values = {}
        for f in fields(self):
            value = getattr(self, f.name)
            values[f.name] = fn(value) if isinstance(value, torch.Tensor) else value
        graphs = copy.copy(self.graphs).apply(fn)  # PyG's apply works in place: copy the shell first
        for name in ("x", "edge_index", "edge_type", "pos", "pos_mask", "batch", "ptr"):
            values[name] = getattr(graphs, name)
        values["graphs"] = graphs
        return ClipBatch(**values)

    def to_padded(self, frame_values: torch.Tensor, fill: float = 0.0) -> tuple[torch.Tensor, torch.Tensor]:
        """Regroup per-frame values into padded clip sequences (for recurrent/temporal models).

        Args:
            frame_values: One row per frame graph, ``[G, *]`` (e.g. pooled embeddings ``[G, H]``).
            fill: Value of the padding.

        Returns:
            ``(padded [C, T_max, *], mask [C, T_max])`` where ``mask`` is True on real frames.
        """
        if frame_values.shape[0] != self.num_graphs:
            raise ValidationError(f"to_padded: expected {self.num_graphs} rows, found {frame_values.shape[0]}")
        lengths = self.frames_per_clip
        t_max = int(lengths.max()) if self.num_clips else 0
        clip = self.frame_clip.to(frame_values.device)
        step = torch.arange(self.num_graphs, device=frame_values.device) - self.clip_ptr.to(frame_values.device)[clip]
        padded = frame_values.new_full((self.num_clips, t_max, *frame_values.shape[1:]), fill)
        padded[clip, step] = frame_values
        mask = torch.zeros(self.num_clips, t_max, dtype=torch.bool, device=frame_values.device)
        mask[clip, step] = True
        return padded, mask


def _ptr(counts: np.ndarray) -> np.ndarray:
    out = np.zeros(counts.shape[0] + 1, dtype=np.int64)
    np.cumsum(counts, out=out[1:])
    return out


def _cat(tensors: list[torch.Tensor], dim: int = 0) -> torch.Tensor:
    # numpy for CPU tensors: on the project's 2-core machines torch's intra-op threads make
    # small cat/add/repeat_interleave calls 10-400x slower than numpy (measured in bench_store).
    if all(t.device.type == "cpu" and not t.requires_grad for t in tensors):
        return torch.from_numpy(np.concatenate([t.numpy() for t in tensors], axis=dim))
    return torch.cat(tensors, dim=dim)


def collate_clips(items: Sequence[ClipGraphs]) -> ClipBatch:
    """Batch clips (the ``collate_fn`` for ``torch.utils.data.DataLoader``).

    Args:
        items: Clips, all with the same feature dimension (CPU tensors take the fast path).

    Returns:
        The :class:`ClipBatch`; clip ``c`` is ``items[c]``.
    """
    if not items:
        raise ValidationError("collate_clips: expected at least one clip")
    widths = {item.x.shape[1] for item in items}
    if len(widths) != 1:
        raise ValidationError(f"collate_clips: clips have different feature dimensions {sorted(widths)}")
    frames = np.fromiter((item.num_frames for item in items), np.int64, len(items))
    clip_nodes = np.fromiter((item.num_nodes for item in items), np.int64, len(items))
    clip_edges = np.fromiter((item.num_edges for item in items), np.int64, len(items))
    node_counts = np.concatenate([np.diff(item.node_ptr.numpy()) for item in items])
    edge_counts = np.concatenate([np.diff(item.edge_ptr.numpy()) for item in items])
    num_graphs = int(frames.sum())

    edge_index = _cat([item.edge_index for item in items], dim=1)
    shift = np.repeat(_ptr(clip_nodes)[:-1], clip_edges)
    if edge_index.device.type == "cpu":
        edge_index = torch.from_numpy(edge_index.numpy() + shift)
    else:
        edge_index = edge_index + torch.from_numpy(shift).to(edge_index.device)
    ptr = torch.from_numpy(_ptr(node_counts))
    edge_ptr = torch.from_numpy(_ptr(edge_counts))
    batch = torch.from_numpy(np.repeat(np.arange(num_graphs, dtype=np.int64), node_counts))
    y_frame = _cat([item.y_frame for item in items])

    graphs = Batch(
        x=_cat([item.x for item in items]),
        edge_index=edge_index,
        edge_type=_cat([item.edge_type for item in items]),
        pos=_cat([item.pos for item in items]),
        pos_mask=_cat([item.pos_mask for item in items]),
        y=y_frame,
        batch=batch,
        ptr=ptr,
    )
    zeros = torch.zeros(num_graphs, dtype=torch.long)
    # Bookkeeping PyG needs for Batch.to_data_list() / get_example(), as Batch.from_data_list sets it.
    # These are PyG internals: the public Batch.from_data_list is 8x slower here (26 ms vs 3 ms
    # for 32 clips of 20 frames), so they are written by hand and pinned by
    # tests/tensorize/test_collate.py::test_private_pyg_bookkeeping_matches_from_data_list.
    graphs._num_graphs = num_graphs
    graphs._slice_dict = {
        "x": ptr, "edge_index": edge_ptr, "edge_type": edge_ptr, "pos": ptr, "pos_mask": ptr,
        "y": torch.arange(num_graphs + 1),
    }  # fmt: skip
    graphs._inc_dict = {"x": zeros, "edge_index": ptr[:-1], "edge_type": zeros, "pos": zeros, "pos_mask": zeros, "y": zeros}

    return ClipBatch(
        x=graphs.x,
        edge_index=graphs.edge_index,
        edge_type=graphs.edge_type,
        pos=graphs.pos,
        pos_mask=graphs.pos_mask,
        batch=batch,
        ptr=ptr,
        frame_clip=torch.from_numpy(np.repeat(np.arange(len(items), dtype=np.int64), frames)),
        clip_ptr=torch.from_numpy(_ptr(frames)),
        frame_index=_cat([item.frame_index for item in items]),
        timestamp_s=_cat([item.timestamp_s for item in items]),
        y_frame=y_frame,
        y_clip=torch.tensor([item.y_clip for item in items], dtype=torch.long),
        risk_mean=torch.tensor([item.risk_mean for item in items], dtype=torch.float32),
        collision=torch.tensor([item.collision for item in items], dtype=torch.long),
        collision_frame=torch.tensor([item.collision_frame for item in items], dtype=torch.long),
        clip_ids=[item.clip_id for item in items],
        graphs=graphs,
    )
