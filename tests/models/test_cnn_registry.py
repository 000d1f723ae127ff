"""The image baselines register lazily: listed and buildable by name without importing them up front."""

from __future__ import annotations

import subprocess
import sys

import pytest

from roadscene2vec.models import available_models, build_model, get_model

pytestmark = pytest.mark.torch

FRESH = """
import sys
import roadscene2vec.models as models
before = "roadscene2vec.models.cnn" in sys.modules, "torchvision" in sys.modules
names = models.available_models()
listed = "roadscene2vec.models.cnn" in sys.modules
cls = models.get_model("cnn_lstm")
print(before, listed, "resnet50" in names and "cnn_lstm" in names, cls.__name__,
      "roadscene2vec.models.cnn" in sys.modules, "torchvision" in sys.modules)
"""


def test_a_fresh_process_imports_the_baselines_on_first_use():
    out = subprocess.run([sys.executable, "-c", FRESH], capture_output=True, text=True, check=True).stdout.split()
    # nothing imported up front, listing does not import, get_model does (and still no torchvision)
    assert out == ["(False,", "False)", "False", "True", "CNNLSTM", "True", "False"]


def test_channels_come_from_the_data_unless_given():
    from roadscene2vec.models.cnn import CNNLSTM, ResNet50Baseline

    assert {"resnet50", "cnn_lstm"} <= set(available_models()) and get_model("resnet50") is ResNet50Baseline
    grey = build_model("cnn_lstm", num_node_features=1, num_relations=0, num_classes=2)
    assert isinstance(grey, CNNLSTM) and grey.encoder[0].in_channels == 1 and grey.hparams["in_channels"] == 1
    explicit = build_model("cnn_lstm", in_channels=3, num_node_features=1, num_relations=0)
    assert explicit.encoder[0].in_channels == 3
    assert CNNLSTM().encoder[0].in_channels == 3  # no data: colour
    resnet = build_model("resnet50", num_node_features=1, num_relations=0, lstm_input_dim=8, lstm_hidden_dim=8)
    assert resnet.backbone.conv1.in_channels == 1 and resnet.input_kind == "image-tensors"
