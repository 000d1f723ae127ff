"""The model registry: build by name, clear errors, user models."""

from __future__ import annotations

import pytest
import torch

from roadscene2vec.errors import ConfigError
from roadscene2vec.models import (
    MRGCN,
    MRGIN,
    available_models,
    build_model,
    get_model,
    register_model,
    unregister_model,
)


def test_builtin_models_are_registered():
    assert {"mrgcn", "mrgin"} <= set(available_models())
    assert get_model("mrgcn") is MRGCN and get_model("mrgin") is MRGIN
    model = build_model("mrgcn", num_node_features=9, num_relations=12, temporal="lstm_seq")
    assert isinstance(model, MRGCN) and model.temporal.kind == "lstm_seq"


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(ConfigError, match=r"model: expected one of \[.*'mrgcn', 'mrgin'.*\], found 'mrgnc'"):
        build_model("mrgnc", num_node_features=9, num_relations=12)


def test_unknown_argument_lists_the_accepted_ones():
    with pytest.raises(
        ConfigError, match=r"model 'mrgcn': .*'hiden_dims'.*accepted arguments: \['num_node_features'"
    ):
        build_model("mrgcn", num_node_features=9, num_relations=12, hiden_dims=[8])
    with pytest.raises(ConfigError, match="missing a required argument: 'num_relations'"):
        build_model("mrgcn", num_node_features=9)


def test_user_models_register_replace_and_unregister():
    @register_model("tiny_test_model")
    class Tiny(torch.nn.Module):
        def __init__(self, width: int = 2) -> None:
            super().__init__()
            self.lin = torch.nn.Linear(width, width)

    try:
        assert "tiny_test_model" in available_models()
        assert build_model("tiny_test_model", width=3).lin.in_features == 3
        register_model("tiny_test_model")(Tiny)  # the same class again is fine

        class Other(torch.nn.Module):
            pass

        with pytest.raises(ConfigError, match="'tiny_test_model' is already registered"):
            register_model("tiny_test_model")(Other)
        register_model("tiny_test_model", replace=True)(Other)
        assert get_model("tiny_test_model") is Other
    finally:
        unregister_model("tiny_test_model")
    assert "tiny_test_model" not in available_models()
    with pytest.raises(ConfigError, match="'tiny_test_model' is not registered"):
        unregister_model("tiny_test_model")


@pytest.mark.parametrize("name", ["MRGCN", "my-model", "", "1abc", 3])
def test_bad_names_are_refused(name):
    with pytest.raises(ConfigError, match="model name: expected lower-case letters"):
        register_model(name)


def test_only_modules_can_register():
    with pytest.raises(ConfigError, match="expected a torch.nn.Module subclass"):
        register_model("not_a_module")(dict)
