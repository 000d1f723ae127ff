"""The learning task: one vocabulary for labels, training, checkpoints and experiments.

The training config, checkpoints and experiment files spell a task by its long name
(``"sequence_classification"`` ...). The label policies and the experiment grids also use two
short names, ``"risk"`` and ``"collision"``; :data:`TASK_ALIASES` is the one mapping from those
to the long names, and :meth:`Task.parse` accepts both spellings (:func:`task_value` is the same
check for config validators, which keep the task as its plain long name).
"""

from __future__ import annotations

from enum import Enum
from typing import Literal

#: What happens to a colliding clip's frames after its collision frame: kept, or dropped (the
#: clip ends at the collision). Used by the training config and the label policy.
AfterCollision = Literal["keep", "drop"]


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
            raise ValueError(f"task: expected one of {list(TASK_NAMES)}, found {value!r}") from None


#: Short task names (label policies, experiment task names) -> task.
TASK_ALIASES: dict[str, Task] = {
    "risk": Task.SEQUENCE_CLASSIFICATION,
    "collision": Task.COLLISION_PREDICTION,
}
#: Every name :meth:`Task.parse` accepts: the long names, then the short ones.
TASK_NAMES: tuple[str, ...] = (*(task.value for task in Task), *sorted(TASK_ALIASES))


def task_value(value: object) -> str:
    """The long name of the task ``value`` names (a :class:`Task`, a long name or a short alias).

    For config validators: a config keeps the plain string, since a ``(str, Enum)`` member formats
    as ``Task.SEQUENCE_CLASSIFICATION`` in the f-strings of reports, logs and messages.

    Raises:
        ValueError: ``value`` names no task. The message lists :data:`TASK_NAMES` and leaves the
            field and the value found to the caller's error format.
    """
    if isinstance(value, str):  # a Task member is a str too
        try:
            return Task.parse(value).value
        except ValueError:
            pass
    raise ValueError(f"expected one of {list(TASK_NAMES)}")
