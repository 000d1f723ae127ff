"""Store part -> per-clip tensors, in one vectorised pass per part (no per-frame Python objects)."""

from __future__ import annotations

from collections.abc import Collection

import numpy as np
import torch

from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.reader import PartData
from roadscene2vec.tensorize.clip_graphs import ClipGraphs
from roadscene2vec.tensorize.labels import LabelPolicy


def part_to_clip_graphs(
    part: PartData, spec: FeatureSpec, policy: LabelPolicy, keep: Collection[str] | None = None
) -> dict[str, ClipGraphs]:
    """Convert the clips of one part.

    Args:
        part: Arrays of a part (``SceneGraphStore.read_part``).
        spec: Node features to build.
        policy: Label policy.
        keep: Clip ids to convert (``None``: all).

    Returns:
        ``{clip_id: ClipGraphs}``; every tensor owns its memory (no view into the part), so a
        clip sent to a DataLoader worker does not drag the whole part along.
    """
    x_all = spec.build(part.node_kind, part.node_values)
    pos_all = np.stack([part.node_values["x_ego_m"], part.node_values["y_ego_m"]], axis=1)
    mask_all = np.isfinite(pos_all).all(axis=1)
    pos_all = np.where(mask_all[:, None], pos_all, 0.0).astype(np.float32)
    # Clip-level node rows of each edge: frame-local row + the frame's offset inside its clip.
    frames_per_clip = np.diff(part.clip_frame_ptr)
    frame_clip = np.repeat(np.arange(frames_per_clip.shape[0]), frames_per_clip)
    clip_node0 = part.frame_node_ptr[part.clip_frame_ptr[:-1]]
    frame_offset = part.frame_node_ptr[:-1] - clip_node0[frame_clip]
    edge_frame = np.repeat(np.arange(frame_clip.shape[0]), np.diff(part.frame_edge_ptr))
    edge_index_all = part.edge_index + frame_offset[edge_frame]

    out: dict[str, ClipGraphs] = {}
    for c, record in enumerate(part.records):
        if keep is not None and record.clip_id not in keep:
            continue
        f0, f1 = int(part.clip_frame_ptr[c]), int(part.clip_frame_ptr[c + 1])
        f1 = f0 + policy.frame_count(record, part.frame_index[f0:f1])
        n0, n1 = int(part.frame_node_ptr[f0]), int(part.frame_node_ptr[f1])
        e0, e1 = int(part.frame_edge_ptr[f0]), int(part.frame_edge_ptr[f1])
        frame_index = part.frame_index[f0:f1]
        timestamp_s = part.timestamp_s[f0:f1]
        y_clip = policy.clip_label(record)
        labels = record.labels
        out[record.clip_id] = ClipGraphs(
            clip_id=record.clip_id,
            x=torch.from_numpy(x_all[n0:n1].copy()),
            edge_index=torch.from_numpy(edge_index_all[:, e0:e1].copy()),
            edge_type=torch.from_numpy(part.edge_type[e0:e1].copy()),
            pos=torch.from_numpy(pos_all[n0:n1].copy()),
            pos_mask=torch.from_numpy(mask_all[n0:n1].copy()),
            node_ptr=torch.from_numpy(part.frame_node_ptr[f0 : f1 + 1] - n0),
            edge_ptr=torch.from_numpy(part.frame_edge_ptr[f0 : f1 + 1] - e0),
            frame_index=torch.from_numpy(frame_index.copy()),
            timestamp_s=torch.from_numpy(timestamp_s.copy()),
            y_frame=torch.from_numpy(policy.frame_labels(record, frame_index, timestamp_s, y_clip)),
            y_clip=y_clip,
            risk_mean=float("nan") if labels.risk_mean is None else float(labels.risk_mean),
            collision=-1 if labels.collision is None else int(labels.collision),
            collision_frame=-1 if labels.collision_frame is None else int(labels.collision_frame),
        )
    return out
