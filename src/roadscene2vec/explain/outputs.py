"""Split a batch's :class:`~roadscene2vec.models.ModelOutput` into one :class:`ClipOutputs` per clip.

This is the computation behind ``rs2v explain``, ``rs2v embed``, ``Model.predict`` of the Python
API and the browser app's model view: one forward pass, then per clip the probabilities, the
temporal attention, the pooling scores of the kept nodes and the embeddings, as numpy arrays.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
import torch

from roadscene2vec.train.step import forward


@dataclass(frozen=True, slots=True, eq=False)
class ClipOutputs:
    """What a model computed for one clip of ``T`` frame graphs and ``N`` nodes.

    Attributes:
        clip_id: Clip id.
        frame_index: Source frame numbers, int64 ``[T]``.
        timestamp_s: Frame times since the clip start [s], float64 ``[T]``.
        per_frame: True for per-frame heads (``lstm_seq``, ``none``).
        clip_prob: P(positive class) of the clip (sequence heads; the max over frames for
            per-frame heads).
        frame_prob: P(positive class) per frame, float64 ``[T]`` (per-frame heads), else ``None``.
        log_prob: Log-probabilities ``[K]`` of the clip (sequence heads) or of its last frame.
        attention: Temporal attention per frame, float64 ``[T]`` summing to one (``lstm_attn``),
            else ``None``.
        node_rows: Clip-level node row (row of the clip's ``ClipGraphs.x``) of each kept node,
            int64 ``[K]``, or ``None`` without pooling.
        node_frame: Frame position ``0..T-1`` of each kept node, int64 ``[K]``, or ``None``.
        node_scores: Pooling score of each kept node, float64 ``[K]``, or ``None``.
        frame_embeddings: Input of the temporal head, float32 ``[T, D]``.
        clip_embedding: The clip's vector, float32 ``[D']``, or ``None`` (head ``none``).
        num_nodes: Nodes of the clip ``N``.
        y_clip: Clip label (1 risky, 0 safe, -1 unknown).
        collision: 1 / 0 / -1 unknown.
        collision_frame: Source frame number of the first collision, -1 if none.
    """

    clip_id: str
    frame_index: np.ndarray
    timestamp_s: np.ndarray
    per_frame: bool
    clip_prob: float
    frame_prob: np.ndarray | None
    log_prob: np.ndarray
    attention: np.ndarray | None
    node_rows: np.ndarray | None
    node_frame: np.ndarray | None
    node_scores: np.ndarray | None
    frame_embeddings: np.ndarray
    clip_embedding: np.ndarray | None
    num_nodes: int
    y_clip: int
    collision: int
    collision_frame: int

    @property
    def num_frames(self) -> int:
        """Number of frame graphs ``T``."""
        return int(self.frame_index.shape[0])

    def most_attended(self, k: int) -> list[int]:
        """Positions of the ``k`` frames with the highest attention (else highest probability,
        else the last frames), highest first."""
        weights = self.attention if self.attention is not None else self.frame_prob
        if weights is None:
            return list(range(self.num_frames - 1, max(-1, self.num_frames - 1 - k), -1))
        return [int(i) for i in np.argsort(-weights, kind="stable")[:k]]


def _np(tensor: torch.Tensor) -> np.ndarray:
    return tensor.detach().cpu().numpy()


def split_output(output, batch) -> list[ClipOutputs]:
    """One :class:`ClipOutputs` per clip of ``batch`` (a ``ClipBatch``) from its ``ModelOutput``."""
    log_prob = _np(output.logits.float().log_softmax(dim=-1)).astype(np.float64)
    prob = np.exp(log_prob[:, 1])
    frame_clip, clip_ptr, node_ptr = _np(batch.frame_clip), _np(batch.clip_ptr), _np(batch.ptr)
    kept = None if output.kept_nodes is None else _np(output.kept_nodes)
    graph_of_kept = None if kept is None else _np(batch.batch)[kept]
    out = []
    for c, clip_id in enumerate(batch.clip_ids):
        g0, g1 = int(clip_ptr[c]), int(clip_ptr[c + 1])
        n0, n1 = int(node_ptr[g0]), int(node_ptr[g1])
        rows = frame_prob = attention = node_frame = scores = None
        if kept is not None and graph_of_kept is not None:  # both or neither
            mine = (graph_of_kept >= g0) & (graph_of_kept < g1)
            rows, node_frame = kept[mine] - n0, graph_of_kept[mine] - g0
            scores = _np(output.node_scores)[mine].astype(np.float64)
        if output.per_frame:
            frame_prob = prob[g0:g1]
            clip_prob, clip_log = float(frame_prob.max()), log_prob[g1 - 1]
        else:
            clip_prob, clip_log = float(prob[c]), log_prob[c]
        if output.temporal_weights is not None:
            attention = _np(output.temporal_weights)[g0:g1].astype(np.float64)
        out.append(ClipOutputs(
            clip_id=clip_id, frame_index=_np(batch.frame_index)[g0:g1], timestamp_s=_np(batch.timestamp_s)[g0:g1],
            per_frame=bool(output.per_frame), clip_prob=clip_prob, frame_prob=frame_prob, log_prob=clip_log,
            attention=attention, node_rows=rows, node_frame=node_frame, node_scores=scores,
            frame_embeddings=_np(output.frame_embeddings)[g0:g1],
            clip_embedding=None if output.clip_embeddings is None else _np(output.clip_embeddings)[c],
            num_nodes=n1 - n0, y_clip=int(batch.y_clip[c]), collision=int(batch.collision[c]),
            collision_frame=int(batch.collision_frame[c]),
        ))  # fmt: skip
    assert all((frame_clip[int(clip_ptr[c]):int(clip_ptr[c + 1])] == c).all() for c in range(len(out)))
    return out


@torch.no_grad()
def run_model(model, batches: Iterable) -> Iterator[ClipOutputs]:
    """Eval-mode forward passes over ``ClipBatch`` es, yielding each clip's outputs in order."""
    model.eval()
    for batch in batches:
        yield from split_output(forward(model, batch), batch)
