"""The learning task: one vocabulary for labels, training, checkpoints and experiments.

The training config, checkpoints and experiment files spell a task by its long name
(``"sequence_classification"`` ...). The label policies and the experiment grids also use two
short names, ``"risk"`` and ``"collision"``; :data:`TASK_ALIASES` is the one mapping from those
to the long names, and :meth:`Task.parse` accepts both spellings.
"""

from __future__ import annotations

from enum import Enum


class Task(str, Enum):  # noqa: UP042 (kept `(str, Enum)` like roadscene2vec.types.kinds)
    """What a model predicts from a clip."""

    #: One label per clip (risky or safe): the original's sequence classification.
    SEQUENCE_CLASSIFICATION = "sequence_classification"
    #: One label per frame (a collision within the horizon): the original's collision prediction.
    COLLISION_PREDICTION = "collision_prediction"
    #: One label per frame, each frame classified on its own (no temporal model).
    GRAPH_CLASSIFICATION = "graph_classification"

    @property
    def per_frame(self) -> bool:
        """True for the tasks scored per frame (every task except sequence classification)."""
        return self is not Task.SEQUENCE_CLASSIFICATION

    @classmethod
    def parse(cls, value: str | Task) -> Task:
        """The task named ``value``: a long name or a short alias (:data:`TASK_ALIASES`).

        Raises:
            ValueError: ``value`` names no task (the message lists the valid names).
        """
        if isinstance(value, Task):
            return value
        alias = TASK_ALIASES.get(value)
        if alias is not None:
            return alias
        try:
            return cls(value)
        except ValueError:
            valid = [t.value for t in cls] + sorted(TASK_ALIASES)
            raise ValueError(f"task: expected one of {valid}, found {value!r}") from None


#: Short task names (label policies, experiment task names) -> task.
TASK_ALIASES: dict[str, Task] = {
    "risk": Task.SEQUENCE_CLASSIFICATION,
    "collision": Task.COLLISION_PREDICTION,
}
