"""Temporal heads: turn one vector per frame graph into one vector per clip (or per frame).

Every head sees the whole batch at once: the LSTM heads pack all clips' frame sequences and make
one LSTM call per batch; attention over time is masked to each clip's real length.

============  ==========  ======  ===============================================================
kind          per frame   causal  output
============  ==========  ======  ===============================================================
lstm_last     no          no      final LSTM hidden state of each clip
lstm_sum      no          no      sum of the LSTM outputs over each clip's frames
lstm_max      no          no      maximum of the LSTM outputs over each clip's frames (per unit)
lstm_attn     no          no      attention over the LSTM outputs (final state as query), fed
                                  for one step into a decoder LSTM started from the final state
lstm_seq      yes         yes     the LSTM output at every frame (collision prediction)
mean          no          no      average frame vector -> Linear -> activation (weights 1/T)
none          yes         yes     every frame on its own: Linear -> activation
============  ==========  ======  ===============================================================

Causal heads also offer :meth:`TemporalHead.step` (one frame at a time, carrying a state),
which the :class:`~roadscene2vec.models.streaming.StreamingPredictor` uses.
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import torch
from torch import Tensor, nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.models._checks import ACTIVATIONS, check_choice, check_int
from roadscene2vec.models.attention import TemporalAttention
from roadscene2vec.models.sequence import ClipLayout

#: Every temporal head, by name.
TEMPORAL_HEADS: tuple[str, ...] = ("lstm_last", "lstm_sum", "lstm_max", "lstm_attn", "lstm_seq", "mean", "none")


class TemporalOutput(NamedTuple):
    """Result of a temporal head.

    Attributes:
        features: What the classifier reads: ``[C, H]``, or ``[G, H]`` for per-frame heads.
        clip_features: One vector per clip ``[C, H]``, or ``None`` (``none`` head).
        weights: Attention weight of every frame within its clip ``[G]``, or ``None``.
    """

    features: Tensor
    clip_features: Tensor | None = None
    weights: Tensor | None = None


class TemporalHead(nn.Module):
    """Base class of the temporal heads.

    Args:
        input_dim: Size of each frame vector ``D``.
        hidden_dim: Size of the output vectors ``H`` (the LSTM width).
        activation: Activation of the ``mean`` and ``none`` projections.

    Shapes:
        - **input:** frames ``[G, D]`` and a :class:`ClipLayout` of ``C`` clips
        - **output:** :class:`TemporalOutput` with features ``[C, H]`` (or ``[G, H]``)
    """

    kind: ClassVar[str]
    per_frame: ClassVar[bool] = False
    causal: ClassVar[bool] = False

    def __init__(self, input_dim: int, hidden_dim: int, activation: str = "relu") -> None:
        super().__init__()
        self.input_dim = check_int("lstm_input_dim", input_dim)
        self.hidden_dim = check_int("lstm_hidden_dim", hidden_dim)
        self.activation = check_choice("activation", activation, tuple(ACTIVATIONS))
        self.act = ACTIVATIONS[activation]

    @property
    def output_dim(self) -> int:
        """Size of the output vectors."""
        return self.hidden_dim

    def reset_parameters(self) -> None:
        """Re-initialise every sub-module that can."""
        for module in self.children():
            reset = getattr(module, "reset_parameters", None)
            if callable(reset):
                reset()

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:  # pragma: no cover
        raise NotImplementedError

    def step(self, frame: Tensor, state: Any) -> tuple[Tensor, Any]:
        """Advance by one frame: ``frame [1, D]`` -> ``([1, H], new state)``; ``state`` starts as None.

        Raises:
            ValidationError: The head looks at the whole clip (it is not causal).
        """
        raise ValidationError(
            f"temporal head {self.kind!r} is not causal (it needs the whole clip); "
            f"step-by-step prediction needs one of {list(CAUSAL_HEADS)}"
        )

    def extra_repr(self) -> str:
        return f"{self.input_dim}, {self.hidden_dim}"


class _LSTMHead(TemporalHead):
    def __init__(self, input_dim: int, hidden_dim: int, activation: str = "relu") -> None:
        super().__init__(input_dim, hidden_dim, activation)
        self.lstm = nn.LSTM(input_dim, hidden_dim, batch_first=True)

    def _encode(self, frames: Tensor, layout: ClipLayout) -> tuple[Tensor, Tensor, Tensor]:
        packed, (h, c) = self.lstm(layout.pack(frames))
        return layout.unpack(packed), h, c


class LSTMLast(_LSTMHead):
    """Final LSTM hidden state of each clip."""

    kind = "lstm_last"

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        _, h, _ = self._encode(frames, layout)
        return TemporalOutput(h[-1], h[-1])


class LSTMSum(_LSTMHead):
    """Sum of the LSTM outputs over each clip's real frames."""

    kind = "lstm_sum"

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        outputs, _, _ = self._encode(frames, layout)
        total = outputs.sum(dim=1)  # padding steps are zero
        return TemporalOutput(total, total)


class LSTMMax(_LSTMHead):
    """Maximum of the LSTM outputs over each clip's real frames, unit by unit.

    A clip is risky if it is risky at *some* moment: the maximum lets one frame's evidence
    decide, where the final state must carry it to the end of the clip (on the image baselines
    the final state did not learn; README).
    """

    kind = "lstm_max"

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        outputs, _, _ = self._encode(frames, layout)  # [C, T, H], zeros in the padding
        padding = ~layout.mask().to(outputs.device)  # [C, T]
        peak = outputs.masked_fill(padding.unsqueeze(-1), float("-inf")).max(dim=1).values
        return TemporalOutput(peak, peak)


class LSTMAttention(_LSTMHead):
    """Attention over the LSTM outputs, then one step of a decoder LSTM (the original's ``lstm_attn``)."""

    kind = "lstm_attn"

    def __init__(self, input_dim: int, hidden_dim: int, activation: str = "relu") -> None:
        super().__init__(input_dim, hidden_dim, activation)
        self.attention = TemporalAttention(hidden_dim)
        self.decoder = nn.LSTM(hidden_dim, hidden_dim, batch_first=True)

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        outputs, h, c = self._encode(frames, layout)
        attended, weights = self.attention(h[-1], outputs, layout.mask())
        decoded, _ = self.decoder(attended.unsqueeze(1), (h, c))
        decoded = decoded[:, 0]
        return TemporalOutput(decoded, decoded, layout.unpad(weights))


class LSTMSequence(_LSTMHead):
    """The LSTM output at every frame (one prediction per frame, causal)."""

    kind = "lstm_seq"
    per_frame = True
    causal = True

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        outputs, h, _ = self._encode(frames, layout)
        return TemporalOutput(layout.unpad(outputs), h[-1])

    def step(
        self, frame: Tensor, state: tuple[Tensor, Tensor] | None
    ) -> tuple[Tensor, tuple[Tensor, Tensor]]:
        lstm = self.lstm
        if lstm.num_layers != 1 or lstm.bidirectional or lstm.proj_size or not lstm.bias:
            output, state = lstm(frame.unsqueeze(1), state)
            return output[:, 0], state
        # One time step of a one-layer LSTM is one LSTM cell: the fused cell skips nn.LSTM's
        # per-call sequence handling, most of the step's cost for a single frame.
        if state is None:
            zeros = frame.new_zeros(frame.size(0), lstm.hidden_size)
            hx, cx = zeros, zeros
        else:
            hx, cx = state[0][0], state[1][0]
        w_ih, w_hh, b_ih, b_hh = lstm.all_weights[0]
        h, c = torch.lstm_cell(frame, (hx, cx), w_ih, w_hh, b_ih, b_hh)
        return h, (h.unsqueeze(0), c.unsqueeze(0))


class MeanOverTime(TemporalHead):
    """Average of each clip's frame vectors, then ``Linear(D, H)`` and the activation.

    Its frame weights are the uniform ``1 / T`` of the average (reported as ``weights``, so
    explanations show what the head does: every frame counts the same).
    """

    kind = "mean"

    def __init__(self, input_dim: int, hidden_dim: int, activation: str = "relu") -> None:
        super().__init__(input_dim, hidden_dim, activation)
        self.proj = nn.Linear(input_dim, hidden_dim)

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        sums = frames.new_zeros(layout.num_clips, frames.size(1)).index_add_(0, layout.frame_clip, frames)
        means = sums / layout.lengths.to(frames.device, frames.dtype).unsqueeze(1)
        clip = self.act(self.proj(means))
        weights = 1.0 / layout.lengths.to(frames.device, frames.dtype)[layout.frame_clip]
        return TemporalOutput(clip, clip, weights)


class PerFrame(TemporalHead):
    """No temporal context: every frame through ``Linear(D, H)`` and the activation."""

    kind = "none"
    per_frame = True
    causal = True

    def __init__(self, input_dim: int, hidden_dim: int, activation: str = "relu") -> None:
        super().__init__(input_dim, hidden_dim, activation)
        self.proj = nn.Linear(input_dim, hidden_dim)

    def forward(self, frames: Tensor, layout: ClipLayout) -> TemporalOutput:
        return TemporalOutput(self.act(self.proj(frames)))

    def step(self, frame: Tensor, state: None) -> tuple[Tensor, None]:
        return self.act(self.proj(frame)), None


_HEADS: dict[str, type[TemporalHead]] = {
    cls.kind: cls for cls in (LSTMLast, LSTMSum, LSTMMax, LSTMAttention, LSTMSequence, MeanOverTime, PerFrame)
}
assert tuple(_HEADS) == TEMPORAL_HEADS
#: Heads that can run one frame at a time (:meth:`TemporalHead.step`).
CAUSAL_HEADS: tuple[str, ...] = tuple(kind for kind, cls in _HEADS.items() if cls.causal)


def build_temporal_head(kind: str, input_dim: int, hidden_dim: int, activation: str = "relu") -> TemporalHead:
    """Build the temporal head called ``kind`` (one of :data:`TEMPORAL_HEADS`).

    Raises:
        ValidationError: Unknown ``kind`` (the message lists the valid ones) or bad sizes.
    """
    check_choice("temporal", kind, TEMPORAL_HEADS)
    return _HEADS[kind](input_dim, hidden_dim, activation)
