"""MRGCN and MRGIN: every combination trains, outputs follow the contract, invariances hold."""

from __future__ import annotations

import itertools

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from models_synthetic import NUM_FEATURES, NUM_RELATIONS, collate, make_clip

from roadscene2vec.errors import ValidationError
from roadscene2vec.models import MRGCN, MRGIN, TEMPORAL_HEADS, build_model
from roadscene2vec.models.gnn import RelationalSAGPooling, VectorizedRGCNConv

MODELS = ("mrgcn", "mrgin")
POOLINGS = ("sagpool", "topk", "none")
SEQUENCE_HEADS = ("lstm_last", "lstm_sum", "lstm_max", "lstm_attn", "mean")


def _loss(out, batch):
    rows = out.logits.size(0)
    target = torch.arange(rows) % 2
    return torch.nn.functional.cross_entropy(out.logits, target)


def _assert_every_parameter_gets_gradient(model):
    dead = [name for name, p in model.named_parameters() if p.grad is None or not torch.any(p.grad != 0)]
    assert not dead, f"parameters without gradient: {dead}"


@pytest.mark.parametrize(
    ("name", "temporal", "pooling"), list(itertools.product(MODELS, TEMPORAL_HEADS, POOLINGS))
)
def test_every_combination_runs_forward_and_backward(name, temporal, pooling, clips, small_kwargs):
    torch.manual_seed(0)
    model = build_model(name, temporal=temporal, pooling=pooling, **small_kwargs)
    batch = collate(clips)
    out = model(*batch.args())
    num_graphs, num_clips = batch.frame_clip.numel(), batch.num_clips
    per_frame = temporal in ("lstm_seq", "none")
    assert out.per_frame is per_frame is model.per_frame
    assert out.logits.shape == ((num_graphs if per_frame else num_clips), 2)
    assert torch.isfinite(out.logits).all()
    assert out.frame_embeddings.shape == (num_graphs, small_kwargs["lstm_input_dim"])
    if temporal == "none":
        assert out.clip_embeddings is None
    else:
        assert out.clip_embeddings.shape == (num_clips, small_kwargs["lstm_hidden_dim"])
    if pooling == "none":
        assert out.node_scores is None and out.kept_nodes is None
    else:
        assert out.node_scores.shape == out.kept_nodes.shape
        kept_per_frame = torch.bincount(batch.batch[out.kept_nodes], minlength=num_graphs)
        nodes_per_frame = torch.bincount(batch.batch, minlength=num_graphs)
        assert kept_per_frame.tolist() == torch.ceil(nodes_per_frame / 2).long().tolist()
        assert torch.all(out.node_scores.abs() <= 1)
    if temporal in ("lstm_attn", "mean"):
        sums = torch.zeros(num_clips).index_add_(0, batch.frame_clip, out.temporal_weights)
        torch.testing.assert_close(sums, torch.ones(num_clips))
        if temporal == "mean":  # the average weighs every frame of a clip the same
            lengths = torch.bincount(batch.frame_clip, minlength=num_clips).float()
            torch.testing.assert_close(out.temporal_weights, 1.0 / lengths[batch.frame_clip])
    else:
        assert out.temporal_weights is None
    _loss(out, batch).backward()
    _assert_every_parameter_gets_gradient(model)


@pytest.mark.parametrize(
    "options",
    [
        dict(conv="fast_rgcn"),
        dict(num_bases=2),
        dict(conv="fast_rgcn", num_bases=2),
        dict(concat_layers=False),
        dict(concat_layers=False, pooling="topk"),
        dict(readout="mean", activation="leaky_relu"),
        dict(readout="max", activation="elu"),
        dict(activation="gelu", dropout=0.0, pooling_ratio=1.0),
        dict(hidden_dims=[5]),
        dict(hidden_dims=[6, 5, 4], num_classes=3),
    ],
    ids=repr,
)
@pytest.mark.parametrize("name", MODELS)
def test_options_train_every_parameter(name, options, clips, small_kwargs):
    torch.manual_seed(0)
    model = build_model(name, **{**small_kwargs, **options})
    batch = collate(clips)
    out = model(*batch.args())
    assert out.logits.shape == (3, options.get("num_classes", 2))
    _loss(out, batch).backward()
    _assert_every_parameter_gets_gradient(model)


def test_defaults_follow_the_papers_experiments():
    model = MRGCN(9, 12)
    assert model.hidden_dims == (64, 64) and len(model.convs) == 2
    assert all(type(conv) is VectorizedRGCNConv for conv in model.convs)
    assert isinstance(model.pool, RelationalSAGPooling) and model.pool.ratio == 0.5
    assert model.readout.mode == "add" and model.temporal.kind == "lstm_attn"
    assert model.frame_proj.in_features == 128 and model.frame_proj.out_features == 50
    assert model.classifier.in_features == 20 and model.classifier.out_features == 2
    assert model.dropout == 0.1 and model.activation == "relu"
    gin = MRGIN(9, 12)
    assert len(gin.pools) == 2 and gin.frame_proj.in_features == 128
    assert gin.hparams == {**model.hparams, "gin_mlp": "shared"}
    assert build_model("mrgin", **gin.hparams).hparams == gin.hparams
    assert build_model("mrgcn", **model.hparams).hparams == model.hparams


def test_mrgin_pooling_modules_are_registered_and_saved():
    model = MRGIN(NUM_FEATURES, NUM_RELATIONS, hidden_dims=(4, 4))
    names = list(model.state_dict())
    assert any(n.startswith("pools.0.") for n in names) and any(n.startswith("pools.1.") for n in names)


@pytest.mark.parametrize("name", MODELS)
def test_state_dict_layout_is_stable(name):
    """Saved checkpoints keep loading: the sub-module names of both models are fixed."""
    model = build_model(name, num_node_features=NUM_FEATURES, num_relations=NUM_RELATIONS, hidden_dims=(4, 3))
    tops = {key.split(".")[0] for key in model.state_dict()}
    pooling = "pool" if name == "mrgcn" else "pools"
    assert tops == {"frame_proj", "temporal", "classifier", "convs", pooling}
    assert {key for key in model.state_dict() if key.startswith("convs.1.")} >= (
        {"convs.1.weight", "convs.1.root", "convs.1.bias"} if name == "mrgcn"
        else {"convs.1.relational.weight", "convs.1.relational.root", "convs.1.norm.weight", "convs.1.linear.weight"}
    )
    if name == "mrgin":  # the per-relation form of earlier releases keeps its names
        old = build_model(name, num_node_features=NUM_FEATURES, num_relations=NUM_RELATIONS, hidden_dims=(4, 3),
                          gin_mlp="per_relation")
        assert {key for key in old.state_dict() if key.startswith("convs.1.")} >= {
            "convs.1.weight1", "convs.1.bias1", "convs.1.weight2", "convs.1.bias2", "convs.1.eps"}


def _permute_within_frames(batch, generator):
    perm = torch.empty_like(batch.batch)
    for g in range(batch.frame_clip.numel()):
        rows = (batch.batch == g).nonzero().view(-1)
        perm[rows] = rows[torch.randperm(rows.numel(), generator=generator)]
    # new node i is old node perm[i]
    inverse = torch.empty_like(perm)
    inverse[perm] = torch.arange(perm.numel())
    permuted = type(batch)(
        batch.x[perm],
        inverse[batch.edge_index],
        batch.edge_type,
        batch.batch[perm],
        batch.frame_clip,
        batch.num_clips,
    )
    return permuted, perm


def _check_permutation_invariance(model, batch, generator):
    model.eval()
    permuted, perm = _permute_within_frames(batch, generator)
    with torch.no_grad():
        a, b = model(*batch.args()), model(*permuted.args())
    torch.testing.assert_close(a.logits, b.logits, atol=1e-5, rtol=1e-4)
    if a.kept_nodes is not None:
        torch.testing.assert_close(a.node_scores, b.node_scores, atol=1e-5, rtol=1e-4)
        # Nodes of exactly equal score (e.g. all-zero features after a ReLU) may swap places.
        moved = perm[b.kept_nodes] != a.kept_nodes
        assert torch.equal(a.node_scores[moved], b.node_scores[moved]), "kept nodes differ beyond ties"


@pytest.mark.parametrize(
    ("name", "temporal", "pooling"), list(itertools.product(MODELS, TEMPORAL_HEADS, POOLINGS))
)
def test_node_permutation_within_frames_keeps_the_outputs(
    name, temporal, pooling, clips, small_kwargs, generator
):
    torch.manual_seed(0)
    model = build_model(name, temporal=temporal, pooling=pooling, **small_kwargs)
    _check_permutation_invariance(model, collate(clips), generator)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), lengths=st.lists(st.integers(1, 4), min_size=1, max_size=3))
def test_permutation_invariance_property(seed, lengths):
    torch.manual_seed(seed % 1000)
    generator = torch.Generator().manual_seed(seed)
    model = MRGCN(NUM_FEATURES, NUM_RELATIONS, hidden_dims=(6, 6), lstm_input_dim=5, lstm_hidden_dim=4)
    batch = collate([make_clip(generator, n) for n in lengths])
    _check_permutation_invariance(model, batch, generator)


@pytest.mark.parametrize(("name", "temporal"), list(itertools.product(MODELS, TEMPORAL_HEADS)))
def test_batch_of_clips_equals_each_clip_alone(name, temporal, clips, small_kwargs):
    torch.manual_seed(0)
    model = build_model(name, temporal=temporal, **small_kwargs).eval()
    with torch.no_grad():
        together = model(*collate(clips).args())
        alone = [model(*collate([clip]).args()) for clip in clips]
    torch.testing.assert_close(together.logits, torch.cat([o.logits for o in alone]), atol=1e-5, rtol=1e-4)
    if temporal == "lstm_attn":
        torch.testing.assert_close(together.temporal_weights, torch.cat([o.temporal_weights for o in alone]))
    offsets = torch.cumsum(torch.tensor([0] + [sum(f[0].size(0) for f in c) for c in clips[:-1]]), 0)
    expected_kept = torch.cat([o.kept_nodes + off for o, off in zip(alone, offsets.tolist(), strict=True)])
    assert together.kept_nodes.tolist() == expected_kept.tolist()


def test_frames_without_nodes_read_out_as_zero(small_kwargs):
    torch.manual_seed(0)
    model = MRGCN(**small_kwargs, temporal="lstm_seq").eval()
    generator = torch.Generator().manual_seed(0)
    clip = make_clip(generator, 3)
    empty = (
        torch.zeros(0, NUM_FEATURES),
        torch.zeros(2, 0, dtype=torch.long),
        torch.zeros(0, dtype=torch.long),
    )
    batch = collate([clip[:1] + [empty] + clip[1:]])
    out = model(*batch.args())
    assert out.logits.shape == (4, 2) and torch.isfinite(out.logits).all()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(num_node_features=0), "num_node_features: expected an integer >= 1, found 0"),
        (dict(num_relations=2.5), "num_relations: expected an integer >= 1, found 2.5"),
        (dict(num_classes=1), "num_classes: expected an integer >= 2, found 1"),
        (dict(hidden_dims=()), "hidden_dims: expected at least one layer width"),
        (dict(hidden_dims="64,64"), "hidden_dims: expected a sequence of layer widths"),
        (dict(hidden_dims=[64, 0]), r"hidden_dims\[1\]: expected an integer >= 1, found 0"),
        (dict(hidden_dims=[True]), r"hidden_dims\[0\]: expected an integer >= 1, found True"),
        (dict(conv="FastRGCNConv"), r"conv: expected one of \['rgcn', 'fast_rgcn'\], found 'FastRGCNConv'"),
        (dict(num_bases=0), "num_bases: expected an integer >= 1, found 0"),
        (dict(activation="tanh"), r"activation: expected one of \['relu', 'leaky_relu', 'elu', 'gelu'\]"),
        (dict(dropout=1.0), r"dropout: expected a number in \[0.0, 1.0\), found 1.0"),
        (dict(dropout=-0.1), "dropout"),
        (dict(pooling="sag"), r"pooling: expected one of \['sagpool', 'topk', 'none'\], found 'sag'"),
        (dict(pooling_ratio=0), r"pooling_ratio: expected a number in \(0.0, 1.0\], found 0.0"),
        (dict(pooling_ratio=float("nan")), "pooling_ratio"),
        (dict(readout="sum"), r"readout: expected one of \['add', 'mean', 'max'\], found 'sum'"),
        (
            dict(temporal="lstm"),
            r"temporal: expected one of \['lstm_last', 'lstm_sum', 'lstm_max', 'lstm_attn', 'lstm_seq', 'mean', 'none'\]",
        ),
        (dict(lstm_input_dim=0), "lstm_input_dim: expected an integer >= 1, found 0"),
        (dict(lstm_hidden_dim=None), "lstm_hidden_dim: expected an integer >= 1, found None"),
        (dict(concat_layers=1), "concat_layers: expected True or False, found 1"),
    ],
    ids=lambda v: repr(v)[:40],
)
@pytest.mark.parametrize("name", MODELS)
def test_bad_arguments_are_refused_with_their_name(name, options, message):
    kwargs = {"num_node_features": 9, "num_relations": 12, **options}
    with pytest.raises(ValidationError, match=message):
        build_model(name, **kwargs)


def test_bad_inputs_are_refused_with_their_name(clips, small_kwargs):
    model = MRGCN(**small_kwargs)
    good = collate(clips)
    n, e = good.x.size(0), good.edge_type.numel()

    def run(**change):
        args = dict(
            zip(
                ("x", "edge_index", "edge_type", "batch", "frame_clip", "num_clips"), good.args(), strict=True
            )
        )
        args.update(change)
        return model(**args)

    with pytest.raises(ValidationError, match=rf"x: expected a float tensor \[N, {NUM_FEATURES}\]"):
        run(x=torch.zeros(n, NUM_FEATURES + 1))
    with pytest.raises(ValidationError, match=r"x: expected a float tensor"):
        run(x=torch.zeros(n, NUM_FEATURES, dtype=torch.long))
    with pytest.raises(
        ValidationError,
        match=rf"edge_type: expected relation ids in 0..{NUM_RELATIONS - 1}, found {NUM_RELATIONS}..{NUM_RELATIONS}",
    ):
        run(edge_type=torch.full((e,), NUM_RELATIONS))
    with pytest.raises(ValidationError, match=rf"edge_type: expected an int64 tensor \[{e}\]"):
        run(edge_type=torch.zeros(e - 1, dtype=torch.long))
    with pytest.raises(ValidationError, match=rf"edge_index: expected node rows in 0..{n - 1}"):
        run(edge_index=good.edge_index.clone().fill_(n))
    with pytest.raises(ValidationError, match=r"edge_index: expected an int64 tensor \[2, E\]"):
        run(edge_index=good.edge_index.T.contiguous())
    with pytest.raises(ValidationError, match=r"batch: expected frame-graph ids in 0..8"):
        run(batch=good.batch + 1)
    with pytest.raises(ValidationError, match="frame_clip: the frames of each clip must be contiguous"):
        run(frame_clip=torch.tensor([0, 1, 0, 0, 1, 2, 2, 2, 0]))
    with pytest.raises(ValidationError, match=r"frame_clip: expected clip ids in 0..1, found 0..2"):
        run(num_clips=2)


@pytest.mark.parametrize("name", MODELS)
def test_big_batch_equals_each_clip_alone(name, generator, small_kwargs):
    """A batch big enough for the relation-grouped convolution path gives the per-clip answers."""
    from roadscene2vec.models.gnn.rgcn_conv import GROUPED_MIN_EDGES

    torch.manual_seed(0)
    model = build_model(name, temporal="lstm_seq", **small_kwargs).eval()
    clips = [make_clip(generator, 8) for _ in range(20)]
    batch = collate(clips)
    assert batch.edge_type.numel() >= GROUPED_MIN_EDGES
    with torch.no_grad():
        together = model(*batch.args()).logits
        alone = torch.cat([model(*collate([clip]).args()).logits for clip in clips])
    torch.testing.assert_close(together, alone, atol=1e-5, rtol=1e-4)
