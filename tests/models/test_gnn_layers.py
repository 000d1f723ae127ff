"""Layers against PyG references and hand-checked answers (PyG-style equivalence tests)."""

from __future__ import annotations

import math

import pytest
import torch
from torch_geometric.nn import FastRGCNConv, GINConv, RGCNConv

from roadscene2vec.errors import ValidationError
from roadscene2vec.models.gnn import (
    GraphReadout,
    RelationalGINConv,
    RelationalSAGPooling,
    SharedMLPRelationalGINConv,
    VectorizedRGCNConv,
    build_relational_conv,
    filter_edges,
    select_topk,
)
from roadscene2vec.models.gnn.rgcn_conv import GROUPED_MIN_EDGES


def _graph(seed=0, num_nodes=12, num_edges=40, num_relations=5, features=7):
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(num_nodes, features, generator=g)
    edge_index = torch.randint(0, num_nodes, (2, num_edges), generator=g)
    edge_type = torch.randint(0, num_relations, (num_edges,), generator=g)
    return x, edge_index, edge_type


@pytest.mark.parametrize(
    "out_channels", [16, 3]
)  # widening (aggregate first) and narrowing (transform first)
@pytest.mark.parametrize("num_bases", [None, 2])
@pytest.mark.parametrize(
    ("num_nodes", "num_edges"), [(12, 40), (1000, GROUPED_MIN_EDGES + 5)], ids=["slots", "grouped"]
)
@pytest.mark.parametrize("aggr", ["mean", "add"])
def test_vectorized_rgcn_equals_pyg_rgcn(out_channels, num_bases, num_nodes, num_edges, aggr):
    torch.manual_seed(0)
    x, edge_index, edge_type = _graph(num_nodes=num_nodes, num_edges=num_edges)
    ours = VectorizedRGCNConv(7, out_channels, 5, num_bases=num_bases, aggr=aggr)
    reference = RGCNConv(7, out_channels, 5, num_bases=num_bases, aggr=aggr)
    reference.load_state_dict(ours.state_dict())
    xa = x.clone().requires_grad_()
    xb = x.clone().requires_grad_()
    out, expected = ours(xa, edge_index, edge_type), reference(xb, edge_index, edge_type)
    assert out.shape == (num_nodes, out_channels)
    torch.testing.assert_close(out, expected, atol=1e-5, rtol=1e-5)
    out.square().sum().backward()
    expected.square().sum().backward()
    torch.testing.assert_close(xa.grad, xb.grad, atol=1e-5, rtol=1e-5)
    for (name, p), q in zip(ours.named_parameters(), reference.parameters(), strict=True):
        torch.testing.assert_close(p.grad, q.grad, atol=1e-4, rtol=1e-5, msg=name)


def test_vectorized_rgcn_node_without_edges_gets_root_and_bias_only():
    conv = VectorizedRGCNConv(4, 3, 2)
    x = torch.randn(3, 4)
    out = conv(x, torch.tensor([[0], [1]]), torch.tensor([1]))
    torch.testing.assert_close(out[2], x[2] @ conv.root + conv.bias)


def test_fast_rgcn_choice_computes_the_same_function_with_the_same_weights():
    x, edge_index, edge_type = _graph(seed=3)
    ours = build_relational_conv("rgcn", 7, 8, 5)
    fast = build_relational_conv("fast_rgcn", 7, 8, 5)
    assert isinstance(fast, FastRGCNConv) and isinstance(ours, RGCNConv)
    fast.load_state_dict(ours.state_dict())
    torch.testing.assert_close(
        ours(x, edge_index, edge_type), fast(x, edge_index, edge_type), atol=1e-5, rtol=1e-5
    )


def test_build_relational_conv_refuses_unknown_name():
    with pytest.raises(ValidationError, match=r"conv: expected one of \['rgcn', 'fast_rgcn'\], found 'gcn'"):
        build_relational_conv("gcn", 3, 3, 2)


@pytest.mark.parametrize("train_eps", [False, True])
def test_relational_gin_equals_sum_of_pyg_gin_per_relation(train_eps):
    torch.manual_seed(0)
    x, edge_index, edge_type = _graph(seed=5)
    ours = RelationalGINConv(7, 6, 5, eps=0.25, train_eps=train_eps)
    total = torch.zeros(12, 6)
    for r in range(5):
        mlp = torch.nn.Sequential(torch.nn.Linear(7, 6), torch.nn.ReLU(), torch.nn.Linear(6, 6))
        gin = GINConv(mlp, eps=0.25)  # resets mlp, so copy the weights afterwards
        with torch.no_grad():
            mlp[0].weight.copy_(ours.weight1[r].T)
            mlp[0].bias.copy_(ours.bias1[r, 0])
            mlp[2].weight.copy_(ours.weight2[r].T)
            mlp[2].bias.copy_(ours.bias2[r, 0])
        total = total + gin(x, edge_index[:, edge_type == r])
    torch.testing.assert_close(ours(x, edge_index, edge_type), total, atol=1e-5, rtol=1e-5)
    assert ("eps" in dict(ours.named_parameters())) is train_eps


def test_shared_mlp_relational_gin_matches_its_formula_by_hand():
    torch.manual_seed(0)
    x = torch.randn(3, 4)
    # node 0 <- node 1 twice by relation 0 (a sum counts both), node 0 <- node 2 by relation 1
    edge_index = torch.tensor([[1, 1, 2], [0, 0, 0]])
    edge_type = torch.tensor([0, 0, 1])
    conv = SharedMLPRelationalGINConv(4, 5, 2)
    weight, root, bias = conv.relational.weight, conv.relational.root, conv.relational.bias
    pre = x @ root + bias
    pre[0] = pre[0] + 2 * x[1] @ weight[0] + x[2] @ weight[1]
    hidden = torch.relu(torch.nn.functional.layer_norm(pre, (5,), conv.norm.weight, conv.norm.bias))
    torch.testing.assert_close(conv(x, edge_index, edge_type), hidden @ conv.linear.weight.T + conv.linear.bias)


@pytest.mark.parametrize("num_relations", [2, 40])
def test_shared_mlp_relational_gin_scale_does_not_grow_with_relations(num_relations):
    # The per-relation form sums R MLP outputs for every node; this one normalises once.
    torch.manual_seed(0)
    x, edge_index, edge_type = _graph(num_relations=num_relations, num_nodes=200, num_edges=600)
    h = x
    for _ in range(3):
        h = SharedMLPRelationalGINConv(h.size(1), 32, num_relations)(h, edge_index, edge_type)
    assert h.abs().mean() < 2.0


def test_select_topk_keeps_the_best_ceil_ratio_of_every_graph():
    score = torch.tensor([0.1, 0.9, 0.5, 0.3, -0.2, 0.8, 0.7])
    batch = torch.tensor([0, 0, 0, 1, 1, 1, 2])
    kept = select_topk(score, batch, 0.5)
    # graph 0: ceil(1.5)=2 -> nodes 1, 2; graph 1: 2 -> nodes 5, 3; graph 2: ceil(0.5)=1 -> node 6
    assert kept.tolist() == [1, 2, 5, 3, 6]


def test_select_topk_unsorted_batch_and_float_rounding():
    score = torch.arange(20, dtype=torch.float)
    batch = torch.arange(20) % 2  # interleaved graphs of 10 nodes
    kept = select_topk(score, batch, 0.3)  # 0.3 * 10 keeps 3, not ceil(3.0000000000000004) = 4
    assert kept.tolist() == [18, 16, 14, 19, 17, 15]


def test_select_topk_keeps_at_least_one_node_and_handles_empty_graphs():
    score = torch.tensor([0.2, 0.4])
    batch = torch.tensor([0, 2])  # graph 1 has no nodes
    assert select_topk(score, batch, 1e-12, num_graphs=3).tolist() == [0, 1]
    assert select_topk(torch.zeros(0), torch.zeros(0, dtype=torch.long), 0.5).numel() == 0


def test_filter_edges_keeps_edges_between_kept_nodes_renumbered():
    edge_index = torch.tensor([[0, 1, 2, 3, 3], [1, 2, 3, 0, 1]])
    edge_type = torch.tensor([0, 1, 2, 3, 4])
    new_index, new_type = filter_edges(edge_index, edge_type, torch.tensor([3, 1]), 4)
    assert new_index.tolist() == [[0], [1]]  # only 3 -> 1 survives; node 3 is row 0, node 1 row 1
    assert new_type.tolist() == [4]


def test_relational_sagpool_output_matches_its_definition():
    torch.manual_seed(0)
    x, edge_index, edge_type = _graph(seed=7, num_nodes=10, num_edges=30)
    batch = torch.tensor([0] * 6 + [1] * 4)
    pool = RelationalSAGPooling(7, 5, ratio=0.5)
    out, new_index, new_type, new_batch, perm, score = pool(x, edge_index, edge_type, batch)
    full_score = torch.tanh(pool.scorer(x, edge_index, edge_type)).view(-1)
    assert torch.bincount(new_batch).tolist() == [3, 2]
    assert set(perm[:3].tolist()) == set(torch.topk(full_score[:6], 3).indices.tolist())
    torch.testing.assert_close(score, full_score[perm])
    torch.testing.assert_close(out, x[perm] * score.unsqueeze(1))
    kept = set(perm.tolist())
    expected = sorted(
        (perm.tolist().index(s), perm.tolist().index(t), r)
        for s, t, r in zip(*edge_index.tolist(), edge_type.tolist(), strict=True)
        if s in kept and t in kept
    )
    assert sorted(zip(*new_index.tolist(), new_type.tolist(), strict=True)) == expected
    assert "RelationalSAGPooling(VectorizedRGCNConv, 7, ratio=0.5" in repr(pool)


def test_relational_sagpool_validates_its_arguments():
    with pytest.raises(ValidationError, match="pooling_ratio"):
        RelationalSAGPooling(4, 2, ratio=0.0)
    with pytest.raises(ValidationError, match="pooling_ratio"):
        RelationalSAGPooling(4, 2, ratio=1.5)
    with pytest.raises(ValidationError, match="num_bases"):
        RelationalSAGPooling(4, 2, num_bases=0)


@pytest.mark.parametrize("mode", ["add", "mean", "max"])
def test_readout_reduces_every_graph_and_reads_empty_graphs_as_zero(mode):
    x = torch.tensor([[1.0, -2.0], [3.0, 4.0], [5.0, 6.0]])
    batch = torch.tensor([0, 0, 2])
    out = GraphReadout(mode)(x, batch, 3)
    first = {"add": [4.0, 2.0], "mean": [2.0, 1.0], "max": [3.0, 4.0]}[mode]
    assert out.tolist() == [first, [0.0, 0.0], [5.0, 6.0]]


def test_readout_refuses_unknown_mode():
    with pytest.raises(
        ValidationError, match=r"readout: expected one of \['add', 'mean', 'max'\], found 'sum'"
    ):
        GraphReadout("sum")


def test_rgin_reset_parameters_bounds():
    conv = RelationalGINConv(16, 4, 3)
    assert conv.weight1.abs().max() <= 1 / math.sqrt(16)
    assert conv.weight2.abs().max() <= 1 / math.sqrt(4)
