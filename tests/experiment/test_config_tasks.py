"""Experiment tasks: ``kind`` takes the names of :class:`~roadscene2vec.types.task.Task`."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from roadscene2vec.experiment.config import ExperimentConfig, TaskSpec
from roadscene2vec.types.task import TASK_ALIASES, TASK_NAMES, Task


def _config(tasks: dict) -> ExperimentConfig:
    return ExperimentConfig.model_validate({
        "name": "t", "datasets": {"d": {"path": "data"}}, "models": {"mrgcn": {}}, "tasks": tasks,
    })


@pytest.mark.parametrize("kind", [*(task.value for task in Task), *TASK_ALIASES])
def test_kind_is_stored_as_the_long_name(kind):
    assert TaskSpec(kind=kind).kind == Task.parse(kind).value
    assert type(TaskSpec(kind=kind).kind) is str


def test_tasks_named_by_a_short_name_default_their_kind():
    config = _config({"risk": {}, "collision": {}, "frames": {"kind": "graph_classification"}})
    assert config.task_kind("risk") == "sequence_classification"
    assert config.task_kind("collision") == "collision_prediction"
    assert config.task_kind("frames") == "graph_classification"


def test_errors_list_the_accepted_names():
    with pytest.raises(ValidationError) as info:
        TaskSpec(kind="regression")
    assert all(repr(name) in str(info.value) for name in TASK_NAMES)
    with pytest.raises(ValidationError) as info:
        _config({"mine": {}})
    message = str(info.value)
    assert "tasks.mine.kind" in message and "'graph_classification'" in message
    assert all(repr(name) in message for name in sorted(TASK_ALIASES))
