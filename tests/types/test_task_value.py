"""``task_value``: the task check that configs share, keeping the plain long name."""

from __future__ import annotations

import pytest

from roadscene2vec.types.task import TASK_ALIASES, TASK_NAMES, Task, task_value


def test_every_spelling_gives_the_long_name():
    for task in Task:
        assert task_value(task) == task.value and type(task_value(task)) is str
        assert task_value(task.value) == task.value
    for alias, task in TASK_ALIASES.items():
        assert task_value(alias) == task.value


@pytest.mark.parametrize("bad", ["regression", "", None, 3, ["risk"]])
def test_a_bad_value_lists_every_name(bad):
    with pytest.raises(ValueError) as info:
        task_value(bad)
    assert str(info.value) == f"expected one of {list(TASK_NAMES)}"
    assert TASK_NAMES[: len(Task)] == tuple(task.value for task in Task)
