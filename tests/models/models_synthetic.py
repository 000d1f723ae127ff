"""Synthetic frame graphs and clips for the model tests (built in code, tiny).

A uniquely named module (not ``conftest``) so that test files can import the helpers."""

from __future__ import annotations

from dataclasses import dataclass

import torch

NUM_KINDS = 4  # one-hot node kinds
NUM_KINEMATIC = 3  # extra continuous columns
NUM_FEATURES = NUM_KINDS + NUM_KINEMATIC
NUM_RELATIONS = 5


@dataclass
class Batch:
    """A collated batch, in the model's argument order (see :meth:`args`)."""

    x: torch.Tensor
    edge_index: torch.Tensor
    edge_type: torch.Tensor
    batch: torch.Tensor
    frame_clip: torch.Tensor
    num_clips: int

    def args(self):
        return self.x, self.edge_index, self.edge_type, self.batch, self.frame_clip, self.num_clips


def make_frame(generator: torch.Generator, num_nodes: int | None = None):
    """One frame graph ``(x, edge_index, edge_type)`` with every relation present."""
    if num_nodes is None:
        num_nodes = int(torch.randint(5, 12, (1,), generator=generator))
    kinds = torch.randint(0, NUM_KINDS, (num_nodes,), generator=generator)
    x = torch.cat(
        [
            torch.nn.functional.one_hot(kinds, NUM_KINDS).float(),
            torch.randn(num_nodes, NUM_KINEMATIC, generator=generator),
        ],
        dim=1,
    )
    num_edges = max(NUM_RELATIONS, 2 * num_nodes)
    edge_index = torch.randint(0, num_nodes, (2, num_edges), generator=generator)
    edge_type = torch.arange(num_edges) % NUM_RELATIONS
    edge_type = edge_type[torch.randperm(num_edges, generator=generator)]
    return x, edge_index, edge_type


def make_clip(generator: torch.Generator, num_frames: int):
    """A clip: a list of ``num_frames`` frame graphs."""
    return [make_frame(generator) for _ in range(num_frames)]


def collate(clips) -> Batch:
    """Concatenate the frames of all clips into one batch (what the data colleague's collate does)."""
    xs, edges, types, batch, frame_clip = [], [], [], [], []
    offset = 0
    graph = 0
    for clip_index, clip in enumerate(clips):
        for x, edge_index, edge_type in clip:
            xs.append(x)
            edges.append(edge_index + offset)
            types.append(edge_type)
            batch.append(torch.full((x.size(0),), graph, dtype=torch.long))
            frame_clip.append(clip_index)
            offset += x.size(0)
            graph += 1
    return Batch(
        torch.cat(xs),
        torch.cat(edges, dim=1),
        torch.cat(types),
        torch.cat(batch),
        torch.tensor(frame_clip, dtype=torch.long),
        len(clips),
    )
