"""Where each frame graph of a batch sits in its clip: the layout the temporal heads pack from.

A batch holds the frames of ``C`` clips; ``frame_clip[g]`` is the clip of frame graph ``g``. The
frames of a clip are contiguous and in time order, and clips may differ in length. The layout
turns that into ``(clip, position)`` pairs so that all clips go through one LSTM call as a packed
sequence, instead of one call per clip as in the original.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor
from torch.nn.utils.rnn import PackedSequence, pack_padded_sequence, pad_packed_sequence

from roadscene2vec.errors import ValidationError


@dataclass(frozen=True, slots=True, eq=False)
class ClipLayout:
    """Clip and time step of every frame graph in a batch.

    Attributes:
        frame_clip: Clip of each frame graph, int64 ``[G]``.
        position: Time step of each frame graph within its clip, int64 ``[G]``.
        lengths: Number of frames of each clip, int64 ``[C]`` (on the CPU, as packing wants).
        num_clips: ``C``.
        max_length: Longest clip, ``T``.
    """

    frame_clip: Tensor
    position: Tensor
    lengths: Tensor
    num_clips: int
    max_length: int

    @classmethod
    def from_frame_clip(cls, frame_clip: Tensor, num_clips: int) -> ClipLayout:
        """Build and validate the layout.

        Args:
            frame_clip: Clip index of each frame graph, int64 ``[G]``, values ``0..C-1``.
            num_clips: ``C``; every clip needs at least one frame.

        Raises:
            ValidationError: Bad shape or dtype, a clip without frames, an index out of range or
                a clip whose frames are not contiguous.
        """
        if isinstance(num_clips, bool) or not isinstance(num_clips, int) or num_clips < 1:
            raise ValidationError(f"num_clips: expected an integer >= 1, found {num_clips!r}")
        if frame_clip.dim() != 1 or frame_clip.dtype != torch.long or frame_clip.numel() == 0:
            raise ValidationError(
                f"frame_clip: expected a non-empty int64 tensor [G], found {frame_clip.dtype} "
                f"{list(frame_clip.shape)}"
            )
        lo, hi = (int(bound) for bound in torch.aminmax(frame_clip))
        if lo < 0 or hi >= num_clips:
            raise ValidationError(f"frame_clip: expected clip ids in 0..{num_clips - 1}, found {lo}..{hi}")
        num_frames = frame_clip.numel()
        lengths = torch.bincount(frame_clip, minlength=num_clips)
        frame_row = torch.arange(num_frames, device=frame_clip.device)
        start = torch.full((num_clips,), num_frames, dtype=torch.long, device=frame_clip.device)
        start = start.scatter_reduce(0, frame_clip, frame_row, reduce="amin")
        position = frame_row - start[frame_clip]
        shortest, longest, overflow = torch.stack(
            [lengths.min(), lengths.max(), (position >= lengths[frame_clip]).sum()]
        ).tolist()
        if shortest < 1:
            empty = (lengths == 0).nonzero().view(-1)[:5].tolist()
            raise ValidationError(f"frame_clip: every clip needs at least one frame; clips {empty} have none")
        if overflow:
            raise ValidationError(
                "frame_clip: the frames of each clip must be contiguous (and in time order); "
                f"found {overflow} frame(s) separated from the rest of their clip"
            )
        return cls(frame_clip, position, lengths.cpu(), num_clips, int(longest))

    @classmethod
    def single_clip(cls, num_frames: int, device: torch.device | str | None = None) -> ClipLayout:
        """Layout of one clip of ``num_frames`` frames."""
        frame_clip = torch.zeros(num_frames, dtype=torch.long, device=device)
        return cls.from_frame_clip(frame_clip, 1)

    def mask(self) -> Tensor:
        """``[C, T]`` bool, true where a clip has a real frame."""
        steps = torch.arange(self.max_length, device=self.frame_clip.device)
        return steps.unsqueeze(0) < self.lengths.to(self.frame_clip.device).unsqueeze(1)

    def pad(self, frames: Tensor) -> Tensor:
        """Scatter per-frame rows ``[G, D]`` into a zero-padded ``[C, T, D]`` tensor."""
        padded = frames.new_zeros(self.num_clips, self.max_length, frames.size(-1))
        return padded.index_put((self.frame_clip, self.position), frames)

    def unpad(self, padded: Tensor) -> Tensor:
        """Gather ``[C, T, ...]`` back to one entry per frame graph, ``[G, ...]``."""
        return padded[self.frame_clip, self.position]

    def pack(self, frames: Tensor) -> PackedSequence:
        """Pack per-frame rows ``[G, D]`` as a batch-first sequence for ``torch.nn.LSTM``."""
        return pack_padded_sequence(self.pad(frames), self.lengths, batch_first=True, enforce_sorted=False)

    def unpack(self, packed: PackedSequence) -> Tensor:
        """Unpack an LSTM's packed output to ``[C, T, H]`` (zeros past each clip's end)."""
        padded, _ = pad_packed_sequence(packed, batch_first=True, total_length=self.max_length)
        return padded
