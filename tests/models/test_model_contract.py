"""One checklist for every model: the built-in ones and the examples of docs/custom-model.md.

The documentation's Python blocks are executed as they are, so the example stays correct.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch
from models_synthetic import NUM_FEATURES, NUM_RELATIONS, collate, make_clip

from roadscene2vec.errors import ValidationError
from roadscene2vec.models import (
    ModelOutput,
    SpatioTemporalModel,
    StreamingPredictor,
    available_models,
    build_model,
    load_weights,
    save_weights,
    unregister_model,
)

DOC = Path(__file__).resolve().parents[2] / "docs" / "custom-model.md"
DOC_MODELS = ("mean_node_mlp", "relation_gine")
CHECKLIST = [
    ("mrgcn", {}),
    ("mrgcn", {"temporal": "lstm_seq"}),
    ("mrgin", {}),
    ("mrgin", {"temporal": "lstm_seq"}),
    ("mean_node_mlp", {}),
    ("mean_node_mlp", {"temporal": "none"}),
    ("relation_gine", {}),
    ("relation_gine", {"temporal": "mean"}),
]


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)


@pytest.fixture(scope="module")
def doc_models():
    blocks = _python_blocks(DOC.read_text())
    assert len(blocks) == 2, "docs/custom-model.md should hold the template and the example"
    namespace: dict = {}
    try:
        for block in blocks:
            exec(compile(block, str(DOC), "exec"), namespace)
        yield namespace
    finally:
        for name in DOC_MODELS:
            if name in available_models():
                unregister_model(name)


@pytest.mark.parametrize(("name", "options"), CHECKLIST, ids=lambda v: str(v))
def test_model_passes_the_checklist(name, options, doc_models, tmp_path):
    generator = torch.Generator().manual_seed(7)
    clips = [make_clip(generator, n) for n in (3, 1, 2)]
    kwargs = dict(num_node_features=NUM_FEATURES, num_relations=NUM_RELATIONS, **options)
    torch.manual_seed(0)
    model = build_model(name, **kwargs)
    batch = collate(clips)

    # 1. output contract
    out = model(*batch.args())
    assert isinstance(out, ModelOutput)
    rows = batch.frame_clip.numel() if out.per_frame else batch.num_clips
    assert out.logits.shape == (rows, 2)

    # 2. every parameter is trained
    torch.nn.functional.cross_entropy(out.logits, torch.arange(rows) % 2).backward()
    dead = [n for n, p in model.named_parameters() if p.grad is None or not torch.any(p.grad != 0)]
    assert not dead

    # 3. a batch of clips equals each clip alone (eval mode)
    model.eval()
    with torch.no_grad():
        together = model(*batch.args()).logits
        alone = torch.cat([model(*collate([c]).args()).logits for c in clips])
    torch.testing.assert_close(together, alone, atol=1e-5, rtol=1e-4)

    # 4. node order does not matter
    perm = torch.cat([(batch.batch == g).nonzero().view(-1).flip(0) for g in range(batch.frame_clip.numel())])
    inverse = torch.empty_like(perm)
    inverse[perm] = torch.arange(perm.numel())
    with torch.no_grad():
        permuted = model(
            batch.x[perm],
            inverse[batch.edge_index],
            batch.edge_type,
            batch.batch[perm],
            batch.frame_clip,
            batch.num_clips,
        ).logits
    torch.testing.assert_close(permuted, together, atol=1e-5, rtol=1e-4)

    # 5. weights round trip
    path = save_weights(model, tmp_path / "model.safetensors")
    torch.manual_seed(1)
    copy = load_weights(build_model(name, **kwargs).eval(), path)
    with torch.no_grad():
        assert torch.equal(copy(*batch.args()).logits, together)

    # 6. streaming equals the batch path for causal heads, and is refused otherwise
    assert isinstance(model, SpatioTemporalModel)
    if model.temporal.causal:
        predictor = StreamingPredictor(model)
        probs = together.softmax(-1)[:, 1].tolist()
        streamed = []
        for clip in clips:
            predictor.reset()
            streamed += [predictor.step(*frame) for frame in clip]
        assert streamed == pytest.approx(probs, abs=1e-6)
    else:
        with pytest.raises(ValidationError, match="causal"):
            StreamingPredictor(model)


def test_doc_models_are_registered_and_validate_arguments(doc_models):
    assert set(DOC_MODELS) <= set(available_models())
    with pytest.raises(ValidationError, match="num_layers: expected an integer >= 1, found 0"):
        build_model("relation_gine", num_node_features=3, num_relations=2, num_layers=0)
    with pytest.raises(ValidationError, match="hidden_dim: expected an integer >= 1, found -1"):
        build_model("mean_node_mlp", num_node_features=3, num_relations=2, hidden_dim=-1)
