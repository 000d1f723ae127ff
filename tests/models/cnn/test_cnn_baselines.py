"""The image baselines: shapes, heads, weights files, and training through the project's trainer."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from roadscene2vec.errors import ConfigError, ValidationError
from roadscene2vec.models import build_model
from roadscene2vec.models.cnn import CNNLSTM, ResNet50Baseline, load_backbone_weights

pytestmark = pytest.mark.torch


def _batch(lengths, size=(24, 40), channels=3, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(len(lengths), max(lengths), channels, *size, generator=g), torch.tensor(lengths)


def test_registered_and_built_with_the_trainer_arguments():
    model = build_model("cnn_lstm", num_node_features=11, num_relations=16, num_classes=2, temporal="lstm_attn")
    assert isinstance(model, CNNLSTM)
    with pytest.raises(ConfigError, match="accepted arguments"):
        build_model("cnn_lstm", hidden_dims=[64])


@pytest.mark.parametrize("temporal, per_frame", [("lstm_last", False), ("lstm_seq", True), ("mean", False), ("none", True)])
def test_cnn_lstm_heads(temporal, per_frame):
    x, lengths = _batch([4, 2, 3])
    out = CNNLSTM(temporal=temporal).eval()(x, lengths=lengths)
    assert out.per_frame is per_frame
    assert out.logits.shape == ((9, 2) if per_frame else (3, 2))
    assert out.frame_embeddings.shape == (9, 50)


def test_the_trainer_call_signature_and_padding_do_not_leak():
    torch.manual_seed(0)
    model = CNNLSTM(temporal="lstm_seq").eval()
    x, lengths = _batch([3, 2])
    frame_clip = torch.tensor([0, 0, 0, 1, 1])
    a = model(x, None, None, None, frame_clip, 2)
    x2 = x.clone()
    x2[1, 2] = 1e3  # garbage in the padding of clip 1
    b = model(x2, lengths=lengths)
    assert torch.allclose(a.logits, b.logits, atol=1e-6)
    # causal: frame 0 of clip 0 does not depend on later frames
    x3 = x.clone()
    x3[0, 2] += 5.0
    c = model(x3, lengths=lengths)
    assert torch.allclose(a.logits[:2], c.logits[:2], atol=1e-6) and not torch.allclose(a.logits[2], c.logits[2])
    with pytest.raises(ValidationError, match="lengths"):
        model(x, lengths=torch.tensor([4, 1]))


def test_resnet50_features_grey_input_and_frozen_backbone():
    model = ResNet50Baseline(temporal="lstm_last", in_channels=1, freeze_backbone=True, lstm_input_dim=64,
                             lstm_hidden_dim=16).eval()
    x, lengths = _batch([2, 1], size=(32, 32), channels=1)
    out = model(x, lengths=lengths)
    assert out.logits.shape == (2, 2) and out.frame_embeddings.shape == (3, 64)
    assert not any(p.requires_grad for p in model.backbone.parameters())


def test_resnet50_loads_a_local_weights_file(tmp_path):
    from torchvision.models import resnet50

    source = resnet50(weights=None)
    path = tmp_path / "resnet50-imagenet.pth"
    torch.save(source.state_dict(), path)
    model = ResNet50Baseline(weights_path=str(path))
    assert torch.equal(model.backbone.conv1.weight, source.conv1.weight)
    torch.save(torch.nn.Linear(2, 2), tmp_path / "module.pth")  # a pickled module, not a state dict
    with pytest.raises(ValidationError, match="weights_only"):
        load_backbone_weights(resnet50(weights=None), tmp_path / "module.pth")
    with pytest.raises(ValidationError, match="no such"):
        ResNet50Baseline(weights_path=str(tmp_path / "none.pth"))


def test_cnn_lstm_learns_a_tiny_task():
    torch.manual_seed(0)
    # clips whose frames are bright (label 1) or dark (label 0)
    labels = torch.tensor([0, 1] * 4)
    x = torch.randn(8, 2, 3, 12, 20) * 0.3 + (labels.float() * 2 - 1).view(-1, 1, 1, 1, 1)
    lengths = torch.full((8,), 2)
    model = CNNLSTM(temporal="lstm_last", dropout=0.0)
    opt = torch.optim.Adam(model.parameters(), lr=5e-3)
    losses = []
    for _ in range(15):
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(model(x, lengths=lengths).logits, labels)
        loss.backward()
        opt.step()
        losses.append(float(loss))
    assert np.mean(losses[-3:]) < 0.5 * np.mean(losses[:3])
    model.eval()
    assert (model(x, lengths=lengths).logits.argmax(1) == labels).all()


def test_cnn_lstm_deep_encoder_shapes_hparams_and_errors():
    torch.manual_seed(0)
    model = CNNLSTM(encoder="deep", temporal="lstm_max", lstm_input_dim=64, lstm_hidden_dim=32).eval()
    x, lengths = _batch([4, 2, 3], size=(40, 96))
    out = model(x, lengths=lengths)
    assert out.logits.shape == (3, 2) and out.frame_embeddings.shape == (9, 64)
    assert isinstance(model.frame_proj, torch.nn.Identity)  # 64 -> 64: the vectors go to the LSTM as they are
    assert CNNLSTM(encoder="deep")(x, lengths=lengths).frame_embeddings.shape == (9, 50)  # projected
    assert model.hparams["encoder"] == "deep"
    assert "encoder" not in CNNLSTM().hparams  # earlier checkpoints' hyper-parameters are unchanged
    assert sum(p.numel() for p in model.encoder.parameters()) < 100_000
    # the global max over the image: moving a blob by the pooling stride (16 px) away from the
    # borders leaves the frame vector as it was, removing it does not
    frame = torch.zeros(1, 3, 128, 128)
    left, right = frame.clone(), frame.clone()
    left[..., 48:52, 48:52], right[..., 64:68, 80:84] = 5.0, 5.0
    with torch.no_grad():
        a, b, c = (model.encoder(f) for f in (left, right, frame))
    assert torch.allclose(a, b, atol=1e-4) and not torch.allclose(a, c, atol=1e-2)
    with pytest.raises(ValidationError, match=r"encoder: expected one of \['original', 'deep'\], found 'vgg'"):
        CNNLSTM(encoder="vgg")


def test_clip_augmentation_mirrors_and_shifts_whole_clips_only_in_training():
    from roadscene2vec.models.cnn.base import SHIFT_PX, augment_clips

    frames = torch.rand(16, 3, 2, 12, 20)
    gen = torch.Generator().manual_seed(1)
    flipped = augment_clips(frames, ("hflip",), gen)
    kinds = [(torch.equal(flipped[k], frames[k]), torch.equal(flipped[k], frames[k].flip(-1))) for k in range(16)]
    assert all(same != mirrored for same, mirrored in kinds)  # each clip whole: as it was or mirrored
    assert 0 < sum(m for _, m in kinds) < 16
    shifted = augment_clips(frames, ("shift",), torch.Generator().manual_seed(2))
    assert shifted.shape == frames.shape
    for k in range(16):  # some window of the edge-padded clip, the same for all its frames
        padded = torch.nn.functional.pad(frames[k], (SHIFT_PX,) * 4, mode="replicate")
        hits = [(dy, dx) for dy in range(2 * SHIFT_PX + 1) for dx in range(2 * SHIFT_PX + 1)
                if torch.equal(padded[..., dy:dy + 12, dx:dx + 20], shifted[k])]
        assert hits
    assert augment_clips(frames, ()) is frames
    model = CNNLSTM(encoder="deep", temporal="lstm_max", lstm_input_dim=64, lstm_hidden_dim=8, augment=["hflip", "shift"])
    assert model.hparams["augment"] == ["hflip", "shift"]
    assert "augment" not in CNNLSTM(encoder="deep").hparams  # earlier checkpoints' hparams unchanged
    model.eval()
    x, lengths = torch.rand(2, 3, 3, 24, 32), torch.tensor([3, 2])
    assert torch.equal(model(x, lengths=lengths).logits, model(x, lengths=lengths).logits)
    with pytest.raises(ValidationError, match="augment"):
        CNNLSTM(augment=["rotate"])
