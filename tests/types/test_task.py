"""One task vocabulary: long names, the short aliases, and the label policy that takes both."""

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.tensorize.labels import LabelPolicy
from roadscene2vec.types.task import TASK_ALIASES, Task


def test_short_names_map_to_the_long_ones():
    assert Task.parse("risk") is Task.SEQUENCE_CLASSIFICATION
    assert Task.parse("collision") is Task.COLLISION_PREDICTION
    assert Task.parse("graph_classification") is Task.GRAPH_CLASSIFICATION
    assert set(TASK_ALIASES.values()) <= set(Task)


def test_an_unknown_task_lists_the_valid_names():
    with pytest.raises(ValueError, match="sequence_classification.*risk"):
        Task.parse("regression")


@pytest.mark.parametrize("old, new", [("risk", "sequence_classification"), ("collision", "collision_prediction")])
def test_label_policy_accepts_both_spellings(old, new):
    assert LabelPolicy(task=old) == LabelPolicy(task=new)
    assert LabelPolicy(task=old).task is Task.parse(new)


def test_label_policy_rejects_an_unknown_task():
    with pytest.raises(ConfigError, match="LabelPolicy.task"):
        LabelPolicy(task="regression")


def test_per_frame_tasks():
    assert [t.per_frame for t in Task] == [False, True, True]
