"""The plain step functions (what the Lightning module wraps) and model/config wiring."""

from __future__ import annotations

import pytest
import torch

from roadscene2vec.errors import ConfigError, ValidationError
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.runtime import build_configured_model, model_kwargs
from roadscene2vec.train.step import eval_step, train_step


def _model(risk_data, *overrides):
    cfg = load_train_config(None, ["model.hidden_dims=[16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
                                   *overrides]).config
    torch.manual_seed(0)
    kwargs = model_kwargs(cfg, num_node_features=risk_data.num_node_features, num_relations=len(risk_data.relations))
    return cfg, build_configured_model(cfg, kwargs)


def test_train_step_lowers_the_loss_without_lightning(risk_data):
    cfg, model = _model(risk_data)
    batch = risk_data.collate(risk_data.items[:32])
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-2)
    weights = torch.tensor([1.0, 1.0])
    losses = [train_step(model, batch, optimizer, task=cfg.task, class_weights=weights, grad_clip_norm=5.0).loss
              for _ in range(15)]
    assert losses[-1] < losses[0]
    model.eval()
    out = eval_step(model, batch, task=cfg.task, class_weights=weights)
    assert out.prob.shape == (32,) and not out.per_frame and out.weight_sum == 32
    with torch.no_grad():
        logits = model(batch.x, batch.edge_index, batch.edge_type, batch.batch, batch.frame_clip, batch.num_clips).logits
    assert out.loss_sum / out.weight_sum == pytest.approx(float(torch.nn.functional.cross_entropy(logits, batch.y_clip)), rel=1e-5)


def test_head_that_does_not_fit_the_task_is_a_clear_error(risk_data):
    cfg, model = _model(risk_data, "task=collision_prediction")
    batch = risk_data.collate(risk_data.items[:4])
    with pytest.raises(ValidationError, match="needs per-clip outputs"):
        eval_step(model, batch, task="sequence_classification")


def test_model_kwargs_fit_the_constructor(risk_data):
    cfg = load_train_config(None, ["model.options={concat_layers: false}"]).config
    kwargs = model_kwargs(cfg, num_node_features=6, num_relations=12)
    assert kwargs["concat_layers"] is False and kwargs["temporal"] == "lstm_attn" and kwargs["num_classes"] == 2
    bad = load_train_config(None, ["model.options={no_such_arg: 1}"]).config
    with pytest.raises(ConfigError, match="no_such_arg"):
        model_kwargs(bad, num_node_features=6, num_relations=12)
    unknown = load_train_config(None, ["model.name=transformer9"]).config
    with pytest.raises(ConfigError, match="mrgcn"):
        model_kwargs(unknown, num_node_features=6, num_relations=12)
