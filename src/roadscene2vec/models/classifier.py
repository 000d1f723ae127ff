"""The tail every model shares: per-frame vectors -> projection -> temporal head -> classifier.

The scene-graph models (:class:`~roadscene2vec.models.base.SpatioTemporalModel`) and the image
baselines (:class:`~roadscene2vec.models.cnn.base.ImageSequenceModel`) differ only in how a
frame becomes a vector; the projection to the temporal head's width, the temporal head, the
classifier and ``reset_parameters`` are built here once.
"""

from __future__ import annotations

from torch import nn

from roadscene2vec.models._checks import ACTIVATIONS, check_choice, check_int
from roadscene2vec.models.temporal import TEMPORAL_HEADS, TemporalHead, build_temporal_head


class TemporalClassifier(nn.Module):
    """Base of the models: holds ``frame_proj``, ``temporal`` and ``classifier``.

    Subclasses call :meth:`build_head` in their ``__init__`` (after ``super().__init__()``) and
    run ``classifier(temporal(act(frame_proj(vectors)), layout).features)`` in ``forward``.
    """

    frame_proj: nn.Module
    temporal: TemporalHead
    classifier: nn.Linear

    def build_head(
        self,
        frame_dim: int,
        num_classes: int,
        temporal: str,
        lstm_input_dim: int,
        lstm_hidden_dim: int,
        activation: str,
        *,
        identity_projection: bool = False,
    ) -> None:
        """Validate the head's arguments and create its modules (in this order: the parameter
        initialisation under a fixed seed, and so the golden tests, depend on it).

        Args:
            frame_dim: Width of the per-frame vectors the subclass computes.
            num_classes: Number of output classes (at least 2).
            temporal: One of :data:`~roadscene2vec.models.temporal.TEMPORAL_HEADS`.
            lstm_input_dim: Width of the temporal head's input.
            lstm_hidden_dim: Width of the temporal head's output.
            activation: A key of ``ACTIVATIONS`` (projection and ``mean``/``none`` heads).
            identity_projection: No projection layer when ``lstm_input_dim == frame_dim``.

        Raises:
            ValidationError: An argument is out of range (the message names it).
        """
        check_int("frame_dim", frame_dim)
        self.num_classes = check_int("num_classes", num_classes, minimum=2)
        check_choice("temporal", temporal, TEMPORAL_HEADS)
        self.activation = check_choice("activation", activation, tuple(ACTIVATIONS))
        self.act = ACTIVATIONS[activation]
        check_int("lstm_input_dim", lstm_input_dim)
        if identity_projection and lstm_input_dim == frame_dim:
            self.frame_proj = nn.Identity()
        else:
            self.frame_proj = nn.Linear(frame_dim, lstm_input_dim)
        self.temporal = build_temporal_head(temporal, lstm_input_dim, lstm_hidden_dim, activation)
        self.classifier = nn.Linear(self.temporal.output_dim, num_classes)

    @property
    def per_frame(self) -> bool:
        """True when the logits have one row per frame (graph), not per clip."""
        return bool(self.temporal.per_frame)

    def reset_parameters(self) -> None:
        """Re-initialise every sub-module that has ``reset_parameters``."""
        for module in self.modules():
            reset = getattr(module, "reset_parameters", None)
            if module is not self and callable(reset):
                reset()
