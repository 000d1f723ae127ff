"""collate_clips: equals PyG's own batching, keeps clip bookkeeping, works in a DataLoader."""

from __future__ import annotations

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from torch.utils.data import DataLoader
from torch_geometric.data import Batch

from fixtures.store_synthetic import synthetic_clip
from roadscene2vec.errors import ValidationError
from roadscene2vec.tensorize import SceneGraphDataset, collate_clips


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from fixtures.store_synthetic import NODE_KINDS, RELATIONS
    from roadscene2vec.store import ExtractionInfo, FeatureSpec, StoreWriter

    root = tmp_path_factory.mktemp("c") / "s"
    clips = [synthetic_clip(i, num_frames=1 + i % 5, num_cars=i % 4) for i in range(12)]
    info = ExtractionInfo({}, "d" * 64, "default", NODE_KINDS, RELATIONS)
    with StoreWriter.open(root, extraction=info, feature_spec=FeatureSpec.with_kinematics(NODE_KINDS)) as w:
        w.write(clips[:5])
        w.write(clips[5:])
    return SceneGraphDataset(root, unrated="safe")


def test_bookkeeping_known_answer(dataset):
    items = [dataset[0], dataset[1], dataset[2]]  # 1, 2 and 3 frames
    batch = collate_clips(items)
    assert batch.num_clips == 3 and batch.num_graphs == 6
    assert batch.clip_ptr.tolist() == [0, 1, 3, 6]
    assert batch.frame_clip.tolist() == [0, 1, 1, 2, 2, 2]
    assert batch.frame_index.tolist() == [100, 100, 102, 100, 102, 104]
    assert batch.clip_ids == [i.clip_id for i in items]
    assert batch.y_clip.tolist() == [i.y_clip for i in items]
    assert batch.y_frame.tolist() == [i.y_clip for i in items for _ in range(i.num_frames)]
    assert batch.batch.tolist() == torch.repeat_interleave(torch.arange(6), batch.ptr.diff()).tolist()
    assert batch.graphs.num_graphs == 6


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.integers(0, 11), min_size=1, max_size=8))
def test_equals_pyg_from_data_list(dataset, picks):
    items = [dataset[i] for i in picks]
    batch = collate_clips(items)
    ref = Batch.from_data_list([d for item in items for d in item.to_data_list()])
    for name in ("x", "edge_index", "edge_type", "pos", "pos_mask", "batch", "ptr", "y"):
        assert torch.equal(getattr(batch.graphs, name), getattr(ref, name)), name
    assert torch.equal(batch.edge_index, ref.edge_index) and torch.equal(batch.y_frame, ref.y)
    back = batch.graphs.to_data_list()
    assert len(back) == batch.num_graphs
    flat = [d for item in items for d in item.to_data_list()]
    for a, b in zip(back, flat, strict=True):
        assert torch.equal(a.edge_index, b.edge_index) and torch.equal(a.x, b.x)


def test_to_padded_regroups_frames(dataset):
    batch = collate_clips([dataset[3], dataset[0], dataset[4]])  # 4, 1, 5 frames
    values = torch.arange(batch.num_graphs, dtype=torch.float32).unsqueeze(1)
    padded, mask = batch.to_padded(values, fill=-1)
    assert padded.shape == (3, 5, 1)
    assert mask.sum(1).tolist() == [4, 1, 5]
    assert padded[1, :, 0].tolist() == [4, -1, -1, -1, -1]
    assert padded[2, :, 0].tolist() == [5, 6, 7, 8, 9]


def test_to_device_does_not_touch_the_original(dataset):
    batch = collate_clips([dataset[1]])
    moved = batch.to("cpu")
    moved.graphs.x.add_(0)  # same device: tensors may be shared, but the Batch shells differ
    assert moved.graphs is not batch.graphs and moved.clip_ids == batch.clip_ids
    assert moved.x is moved.graphs.x


def test_data_loader_batches(dataset):
    loader = DataLoader(dataset, batch_size=5, shuffle=False, collate_fn=collate_clips)
    batches = list(loader)
    assert [b.num_clips for b in batches] == [5, 5, 2]
    assert sum(b.num_graphs for b in batches) == sum(dataset[i].num_frames for i in range(len(dataset)))


def test_errors(dataset):
    with pytest.raises(ValidationError, match="at least one"):
        collate_clips([])
    narrow = dataset[1].with_features(dataset[1].x[:, :3])
    with pytest.raises(ValidationError, match="different feature dimensions"):
        collate_clips([dataset[0], narrow])


def test_private_pyg_bookkeeping_matches_from_data_list(dataset):
    """Pins the PyG internals ``collate_clips`` writes by hand (``_num_graphs``, ``_slice_dict``,
    ``_inc_dict``; see ``tensorize/collate.py``). ``Batch.from_data_list`` is the public way but
    8x slower (3 ms vs 26 ms for 32 clips of 20 frames, measured on 2 cores), so the collate
    mirrors what it sets. If a PyG upgrade renames or extends this bookkeeping, this test fails:
    update ``collate_clips`` to write what ``from_data_list`` now writes.
    """
    items = [dataset[i] for i in (0, 3, 4, 7)]
    ours = collate_clips(items).graphs
    ref = Batch.from_data_list([d for item in items for d in item.to_data_list()])
    private = ("_num_graphs", "_slice_dict", "_inc_dict")
    missing = [name for name in private if not hasattr(ref, name)]
    assert not missing, f"PyG's Batch no longer has {missing}: rewrite collate_clips' bookkeeping"
    assert ours._num_graphs == ref._num_graphs
    for name in ("_slice_dict", "_inc_dict"):
        mine, theirs = getattr(ours, name), getattr(ref, name)
        assert set(mine) == set(theirs), f"{name}: PyG now keeps keys {sorted(theirs)}, collate_clips {sorted(mine)}"
        for key in theirs:
            assert torch.equal(torch.as_tensor(mine[key]), torch.as_tensor(theirs[key])), f"{name}[{key!r}] differs"
    for i in range(ours.num_graphs):
        a, b = ours.get_example(i), ref.get_example(i)
        assert torch.equal(a.edge_index, b.edge_index) and torch.equal(a.x, b.x) and torch.equal(a.y, b.y)
