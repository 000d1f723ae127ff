"""The speed-ups of the relational layers compute what the plain definitions compute.

Shared edge preparation (:class:`RelationalEdges`), the hand-written backward of the grouped
messages, the narrow-layer path for big batches, the per-graph top-k sort and SAGPool's
``select`` are each checked against the slow, obvious form of the same computation.
"""

from __future__ import annotations

import pytest
import torch
from torch_geometric.nn import RGCNConv

from roadscene2vec.models.gnn import RelationalSAGPooling, VectorizedRGCNConv, select_topk
from roadscene2vec.models.gnn.grouped_messages import grouped_relational_messages
from roadscene2vec.models.gnn.relational_edges import RelationalEdges, stable_argsort_small_ints
from roadscene2vec.models.gnn.rgcn_conv import GROUPED_MIN_EDGES


def _batch(seed: int, num_graphs: int, num_relations: int = 6, features: int = 9):
    """Frame graphs of 5..14 nodes and ~2.5 edges per node, nodes of a graph contiguous."""
    g = torch.Generator().manual_seed(seed)
    sizes = torch.randint(5, 15, (num_graphs,), generator=g)
    batch = torch.repeat_interleave(torch.arange(num_graphs), sizes)
    ptr = torch.cumsum(sizes, 0) - sizes
    edges = []
    for start, n in zip(ptr.tolist(), sizes.tolist(), strict=True):
        edges.append(torch.randint(0, n, (2, int(2.5 * n)), generator=g) + start)
    edge_index = torch.cat(edges, 1)
    edge_type = torch.randint(0, num_relations, (edge_index.size(1),), generator=g)
    x = torch.randn(int(sizes.sum()), features, generator=g)
    return x, edge_index, edge_type, batch


def test_stable_argsort_small_ints_equals_torch_stable_argsort():
    values = torch.randint(0, 12, (5000,), generator=torch.Generator().manual_seed(0))
    assert torch.equal(stable_argsort_small_ints(values, 12), torch.argsort(values, stable=True))
    assert stable_argsort_small_ints(values, 2**16).dtype == torch.long  # torch's sort beyond int16


def test_relational_edges_shared_by_layers_equals_each_layer_on_its_own():
    x, edge_index, edge_type, _ = _batch(0, 300)
    assert edge_index.size(1) >= GROUPED_MIN_EDGES  # the grouped path
    torch.manual_seed(0)
    first, second = VectorizedRGCNConv(9, 16, 6), VectorizedRGCNConv(16, 16, 6)
    edges = RelationalEdges(edge_index, edge_type, x.size(0), 6)
    shared = second(first(x, edge_index, edge_type, edges=edges), edge_index, edge_type, edges=edges)
    alone = second(first(x, edge_index, edge_type), edge_index, edge_type)
    torch.testing.assert_close(shared, alone, atol=1e-6, rtol=1e-6)
    src, dst, types, norm, sizes = edges.grouped(torch.float32)
    assert sizes == torch.bincount(edge_type, minlength=6).tolist()
    assert torch.equal(types, torch.sort(edge_type, stable=True).values)
    assert src.numel() == dst.numel() == norm.size(0) == edge_index.size(1)


def test_relational_edges_of_other_tensors_are_ignored():
    x, edge_index, edge_type, _ = _batch(1, 20)
    conv = VectorizedRGCNConv(9, 4, 6)
    stale = RelationalEdges(edge_index[:, :5], edge_type[:5], x.size(0), 6)
    torch.testing.assert_close(conv(x, edge_index, edge_type, edges=stale), conv(x, edge_index, edge_type))
    assert not stale.matches(edge_index, edge_type, x.size(0), 6)


@pytest.mark.parametrize("out_channels", [1, 2])
def test_narrow_layer_on_a_big_batch_equals_pyg(out_channels):
    # R * H <= F: the transform-first path, also for batches big enough to group the edges.
    x, edge_index, edge_type, _ = _batch(2, 300, features=24)
    torch.manual_seed(0)
    ours = VectorizedRGCNConv(24, out_channels, 6)
    reference = RGCNConv(24, out_channels, 6)
    reference.load_state_dict(ours.state_dict())
    xa, xb = x.clone().requires_grad_(), x.clone().requires_grad_()
    out, expected = ours(xa, edge_index, edge_type), reference(xb, edge_index, edge_type)
    torch.testing.assert_close(out, expected, atol=1e-5, rtol=1e-5)
    out.square().sum().backward()
    expected.square().sum().backward()
    torch.testing.assert_close(xa.grad, xb.grad, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize(("in_dim", "out_dim"), [(3, 5), (5, 3)])  # inputs scaled / messages scaled
@pytest.mark.parametrize("weighted", [True, False])
def test_grouped_messages_backward_passes_gradcheck(in_dim, out_dim, weighted):
    g = torch.Generator().manual_seed(3)
    num_nodes, num_rel = 7, 3
    edge_type = torch.sort(torch.randint(0, num_rel, (20,), generator=g)).values
    edge_type[edge_type == 1] = 2  # relation 1 without edges: an empty group
    edge_type = torch.sort(edge_type).values
    src, dst = torch.randint(0, num_nodes, (2, 20), generator=g)
    sizes = torch.bincount(edge_type, minlength=num_rel).tolist()
    norm = torch.rand(20, 1, generator=g, dtype=torch.double) + 0.1 if weighted else None
    x = torch.randn(num_nodes, in_dim, generator=g, dtype=torch.double, requires_grad=True)
    weight = torch.randn(num_rel, in_dim, out_dim, generator=g, dtype=torch.double, requires_grad=True)

    def fn(x, weight):
        return grouped_relational_messages(x, weight, src, dst, norm, sizes)

    assert torch.autograd.gradcheck(fn, (x, weight))
    message = torch.einsum("ef,efh->eh", x[src], weight[edge_type])
    if norm is not None:
        message = message * norm
    expected = torch.zeros(num_nodes, out_dim, dtype=torch.double).index_add_(0, dst, message)
    torch.testing.assert_close(fn(x, weight), expected)


def test_grouped_path_under_cpu_autocast_follows_the_float_path():
    x, edge_index, edge_type, _ = _batch(4, 300)
    conv = VectorizedRGCNConv(9, 16, 6)
    expected = conv(x, edge_index, edge_type)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        found = conv(x, edge_index, edge_type)
    torch.testing.assert_close(found.float(), expected, atol=0.1, rtol=0.05)


def _topk_by_sorting_everything(score, batch, ratio, num_graphs):
    """The definition: per graph, ceil(ratio * n) nodes by descending score, ties by input order."""
    kept = []
    for graph in range(num_graphs):
        rows = (batch == graph).nonzero().view(-1)
        if rows.numel() == 0:
            continue
        keep = max(1, min(rows.numel(), int(torch.ceil(torch.tensor(ratio * rows.numel() - 1e-9)))))
        order = sorted(rows.tolist(), key=lambda row: (-float(score[row]), row))
        kept += order[:keep]
    return kept


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("ratio", [0.5, 0.3, 1.0])
def test_select_topk_per_graph_sort_equals_the_definition(seed, ratio):
    _, _, _, batch = _batch(seed, 40)
    g = torch.Generator().manual_seed(seed)
    score = torch.randint(-3, 4, (batch.numel(),), generator=g).float() / 3  # many ties
    score[::7] = float("-inf")
    found = select_topk(score, batch, ratio, num_graphs=40)
    assert found.tolist() == _topk_by_sorting_everything(score, batch, ratio, 40)


def test_select_topk_falls_back_for_unsorted_or_lopsided_batches():
    g = torch.Generator().manual_seed(5)
    score = torch.randn(60, generator=g)
    shuffled = torch.randint(0, 4, (60,), generator=g)  # graphs not contiguous
    assert select_topk(score, shuffled, 0.5, 4).tolist() == _topk_by_sorting_everything(score, shuffled, 0.5, 4)
    lopsided = torch.cat([torch.zeros(50, dtype=torch.long), torch.arange(1, 11)])  # one big graph
    assert select_topk(score, lopsided, 0.5, 11).tolist() == _topk_by_sorting_everything(score, lopsided, 0.5, 11)


def test_sagpool_select_is_forward_without_the_edges():
    x, edge_index, edge_type, batch = _batch(6, 30)
    pool = RelationalSAGPooling(9, 6, ratio=0.5)
    edges = RelationalEdges(edge_index, edge_type, x.size(0), 6)
    out, _, _, kept_batch, perm, score = pool(x, edge_index, edge_type, batch, 30)
    selected = pool.select(x, edge_index, edge_type, batch, 30, edges=edges)
    for a, b in zip(selected, (out, kept_batch, perm, score), strict=True):
        torch.testing.assert_close(a, b)


@pytest.mark.parametrize("ratio", [0.5, 0.3, 1e-12, 1.0])
def test_select_topk_of_one_graph_equals_the_batched_path(ratio):
    score = torch.tensor([0.2, -0.5, 0.2, 0.9, 0.0, 0.2, -0.1, 0.4, 0.9, 0.3])
    batch = torch.zeros(10, dtype=torch.long)
    one = select_topk(score, batch, ratio, num_graphs=1)
    # the same graph followed by an empty one takes the general path
    general = select_topk(score, batch, ratio, num_graphs=2)
    assert one.tolist() == general.tolist() == _topk_by_sorting_everything(score, batch, ratio, 1)


@pytest.mark.parametrize("mode", ["add", "mean", "max"])
def test_readout_of_one_graph_equals_the_scatter(mode):
    from roadscene2vec.models.gnn import GraphReadout

    x = torch.randn(7, 4, generator=torch.Generator().manual_seed(8))
    batch = torch.zeros(7, dtype=torch.long)
    readout = GraphReadout(mode)
    expected = readout._pool(x, batch, size=1)
    torch.testing.assert_close(readout(x, batch, 1), expected)
    assert readout(x[:0], batch[:0], 1).tolist() == [[0.0] * 4]  # an empty frame reads out as zeros


def test_lstm_sequence_step_equals_the_lstm_frame_by_frame():
    from roadscene2vec.models.temporal import build_temporal_head

    torch.manual_seed(0)
    head = build_temporal_head("lstm_seq", 6, 5)
    frames = torch.randn(1, 4, 6)
    expected, (h_last, c_last) = head.lstm(frames)
    state = None
    with torch.no_grad():
        for t in range(4):
            output, state = head.step(frames[:, t], state)
            torch.testing.assert_close(output, expected[:, t], atol=1e-6, rtol=1e-6)
    torch.testing.assert_close(state[0], h_last, atol=1e-6, rtol=1e-6)
    torch.testing.assert_close(state[1], c_last, atol=1e-6, rtol=1e-6)


def _with_pyg_rgcn(model):
    """The same MRGCN with PyG's ``RGCNConv`` (the per-relation reference) in every relational layer."""
    import copy

    reference = copy.deepcopy(model)
    for i, layer in enumerate(reference.convs):
        conv = RGCNConv(layer.in_channels, layer.out_channels, layer.num_relations)
        conv.load_state_dict(layer.state_dict())
        reference.convs[i] = conv
    scorer = reference.pool.scorer
    conv = RGCNConv(scorer.in_channels, 1, scorer.num_relations)
    conv.load_state_dict(scorer.state_dict())
    reference.pool.scorer = conv
    return reference


def test_mrgcn_training_step_on_a_big_batch_equals_the_pyg_reference():
    # Big enough for the grouped path and the per-graph top-k: logits and every gradient as with
    # PyG's RGCNConv (dropout 0, so both see the same function).
    from models_synthetic import NUM_FEATURES, NUM_RELATIONS, collate, make_clip

    from roadscene2vec.models import build_model

    generator = torch.Generator().manual_seed(11)
    clips = [make_clip(generator, 12) for _ in range(30)]
    batch = collate(clips)
    assert batch.edge_index.size(1) >= GROUPED_MIN_EDGES
    torch.manual_seed(0)
    model = build_model("mrgcn", num_node_features=NUM_FEATURES, num_relations=NUM_RELATIONS, dropout=0.0)
    reference = _with_pyg_rgcn(model)
    out, expected = model(*batch.args()), reference(*batch.args())
    torch.testing.assert_close(out.logits, expected.logits, atol=1e-5, rtol=1e-5)
    assert torch.equal(out.kept_nodes, expected.kept_nodes)
    labels = torch.arange(len(clips)) % 2
    torch.nn.functional.cross_entropy(out.logits, labels).backward()
    torch.nn.functional.cross_entropy(expected.logits, labels).backward()
    for (name, p), q in zip(model.named_parameters(), reference.parameters(), strict=True):
        torch.testing.assert_close(p.grad, q.grad, atol=1e-5, rtol=1e-4, msg=name)
