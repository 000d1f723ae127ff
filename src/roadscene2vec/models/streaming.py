"""Collision prediction one frame at a time, with the LSTM state carried between frames."""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from roadscene2vec.errors import ValidationError
from roadscene2vec.models.base import SpatioTemporalModel
from roadscene2vec.models.temporal import CAUSAL_HEADS


class StreamingPredictor:
    """Feed frames one by one; get each frame's positive-class probability at once.

    Works with causal temporal heads (``lstm_seq``, and ``none`` whose frames are independent).
    The probabilities equal those of the batch path (``model(...)`` over the whole clip,
    softmax of the per-frame logits) up to float rounding. The model is put in eval mode and run
    under ``torch.inference_mode``; the predictor never changes its weights.

    Args:
        model: A :class:`~roadscene2vec.models.base.SpatioTemporalModel` with a causal head.
        positive_class: Class whose probability :meth:`step` returns.

    Raises:
        ValidationError: The model is not a spatio-temporal model, its head is not causal, or
            ``positive_class`` is not one of its classes.

    Example::

        predictor = StreamingPredictor(model)
        for x, edge_index, edge_type in frames_of_a_clip:
            risk = predictor.step(x, edge_index, edge_type)
        predictor.reset()  # before the next clip
    """

    def __init__(self, model: SpatioTemporalModel, positive_class: int = 1) -> None:
        if not isinstance(model, SpatioTemporalModel):
            raise ValidationError(
                f"model: expected a SpatioTemporalModel (e.g. build_model('mrgcn', ...)), found {type(model).__name__}"
            )
        head = model.temporal
        if not head.causal:
            raise ValidationError(
                f"model.temporal: streaming needs a causal head, one of {list(CAUSAL_HEADS)}; found {head.kind!r}, "
                f"which looks at the whole clip (train a model with temporal='lstm_seq' for collision prediction)"
            )
        if (
            isinstance(positive_class, bool)
            or not isinstance(positive_class, int)
            or not (0 <= positive_class < model.num_classes)
        ):
            raise ValidationError(
                f"positive_class: expected a class index in 0..{model.num_classes - 1}, found {positive_class!r}"
            )
        self.model = model.eval()
        self.positive_class = positive_class
        self._state: Any = None
        self._frames = 0
        param = next(model.parameters(), None)
        self._device = param.device if param is not None else torch.device("cpu")

    @property
    def frames_seen(self) -> int:
        """Frames fed since construction or the last :meth:`reset`."""
        return self._frames

    def reset(self) -> None:
        """Forget the clip so far (call before feeding a new clip)."""
        self._state = None
        self._frames = 0

    def step(self, x: Tensor, edge_index: Tensor, edge_type: Tensor) -> float:
        """Feed the next frame graph; return its positive-class probability.

        Args:
            x: Node features of the frame ``[N, F]``.
            edge_index: ``[2, E]`` frame-local node rows.
            edge_type: Relation of every edge ``[E]``.

        Returns:
            Softmax probability of ``positive_class`` for this frame, given all earlier frames.
        """
        return float(self.step_logits(x, edge_index, edge_type).softmax(-1)[self.positive_class])

    def step_logits(self, x: Tensor, edge_index: Tensor, edge_type: Tensor) -> Tensor:
        """Like :meth:`step`, but return the frame's raw logits ``[num_classes]``."""
        model = self.model
        if model.training:  # someone switched it back; dropout would make outputs random
            model.eval()
        with torch.inference_mode():
            batch = torch.zeros(x.size(0), dtype=torch.long, device=x.device)
            model.check_inputs(x, edge_index, edge_type, batch, 1)
            frame, _ = model.encode_frames(x, edge_index, edge_type, batch, 1)
            features, self._state = model.temporal.step(frame, self._state)
            logits = model.classifier(features)[0]
        self._frames += 1
        return logits
