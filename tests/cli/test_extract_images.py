"""``rs2v extract --source images`` end to end on tiny generated clips with camera renders.

The clips carry both ground-truth scenes and images, so the same clips give a ``--source scenes``
store and a ``--source images --detector oracle`` store to compare: same vocabularies, and with the
oracle (ground-truth boxes) the image graphs put the visible road users in the same lanes,
relative to the ego, as the ground truth.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixtures.images_synthetic import traffic_frames, write_generated_clip
from roadscene2vec.cli.main import app
from roadscene2vec.errors import ConfigError
from roadscene2vec.store import FeatureSpec, SceneGraphStore, StoreWriter
from roadscene2vec.store.manifest import read_manifest, write_manifest

runner = CliRunner()
CLIPS = ((1, 11, 6), (2, 12, 5), (3, 13, 6))  # (clip number, seed, vehicles)
FRAMES = 4


def _run(*args):
    return runner.invoke(app, ["extract", *map(str, args)], catch_exceptions=False)


def _text(result) -> str:
    """Output with Rich's boxes removed and whitespace collapsed (long messages wrap)."""
    return " ".join(result.output.replace("│", " ").replace("┃", " ").split())


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """``(dataset, scenes store, images store)`` of three generated clips."""
    base = tmp_path_factory.mktemp("extract_images")
    data = base / "data"
    for number, seed, vehicles in CLIPS:
        write_generated_clip(data, number, traffic_frames(num_frames=FRAMES, seed=seed, num_vehicles=vehicles))
    scenes, images = base / "scenes", base / "images"
    result = _run("--input", data, "--output", scenes)
    assert result.exit_code == 0, result.output
    result = _run("--input", data, "--output", images, "--source", "images", "--detector", "oracle")
    assert result.exit_code == 0, result.output
    return data, scenes, images


def _lanes_by_actor(graph, relations, node_kinds) -> dict[str, frozenset[int]]:
    """Actor node -> offsets of its lanes from the ego's lane (from the ``isIn`` edges)."""
    is_in = relations.index("isIn")
    lane_kind = node_kinds.index("lane")
    lanes: dict[str, set[int]] = {}
    for (s, t), r in zip(graph.edge_index.T.tolist(), graph.edge_type.tolist(), strict=True):
        if r == is_in and graph.node_kind[t] == lane_kind and graph.node_kind[s] != lane_kind:
            lanes.setdefault(graph.node_ids[s], set()).add(int(graph.node_ids[t].rsplit("_", 1)[1]))
    ego = min(lanes.pop("ego"))
    return {node: frozenset(k - ego for k in found) for node, found in lanes.items()}


def _visible(data: Path, clip_id: str, frame: int) -> set[str]:
    """Node names of the actors whose ground-truth box is less than half hidden (what the oracle sees)."""
    boxes = json.loads((data / clip_id / "rs2v" / "boxes.json").read_text())["frames"][str(frame)]
    return {f"{b['kind']}_{b['actor_id']}" for b in boxes if b["occlusion"] < 0.5}


def test_images_store_reads_like_a_scenes_store(stores):
    from roadscene2vec.tensorize import SceneGraphDataset

    _, scenes, images = stores
    truth, found = SceneGraphStore(scenes), SceneGraphStore(images)
    assert found.relations == truth.relations and found.node_kinds == truth.node_kinds
    assert found.clip_ids == truth.clip_ids == [f"{n}_highway" for n, _, _ in CLIPS]
    for clip_id in truth.clip_ids:
        assert found.graphs(clip_id).frame_index.tolist() == truth.graphs(clip_id).frame_index.tolist()
        assert found.labels(clip_id) == truth.labels(clip_id)
    assert found.verify() == []
    dataset = SceneGraphDataset(found)
    assert len(dataset) == len(CLIPS)
    item = dataset[0]
    assert item.clip_id == truth.clip_ids[0] and len(item.frame_index) == FRAMES
    assert item.x.shape[0] == int(item.node_ptr[-1]) and item.edge_index.shape[1] == int(item.edge_ptr[-1]) > 0
    (source,) = found.manifest.sources
    assert source["kind"] == "images" and source["detector"] == "oracle" and source["bev"] is None
    assert source["score_threshold"] is None and source["lanes"] == "auto"
    assert [s["kind"] for s in truth.manifest.sources] == ["scenes"]


def test_oracle_image_graphs_agree_with_ground_truth_lanes(stores):
    data, scenes, images = stores
    truth, found = SceneGraphStore(scenes), SceneGraphStore(images)
    pairs = agree = visible = seen = 0
    for clip_id in truth.clip_ids:
        t_graphs, f_graphs = truth.graphs(clip_id), found.graphs(clip_id)
        for position in range(t_graphs.num_frames):
            tg, fg = t_graphs.frame(position), f_graphs.frame(position)
            t_lanes = _lanes_by_actor(tg, truth.relations, truth.node_kinds)
            f_lanes = _lanes_by_actor(fg, found.relations, found.node_kinds)
            # no invented road users: every image node is a ground-truth actor of the frame
            assert set(f_lanes) <= set(t_lanes), (clip_id, position, set(f_lanes) - set(t_lanes))
            wanted = _visible(data, clip_id, tg.frame_index)
            visible += len(wanted)
            seen += len(wanted & set(f_lanes))
            for node in set(t_lanes) & set(f_lanes):
                pairs += 1
                agree += t_lanes[node] == f_lanes[node]
    assert visible >= 20 and seen / visible >= 0.9, (seen, visible)
    assert pairs >= 20, pairs
    assert agree / pairs >= 0.9, (agree, pairs)


def test_rerun_adds_nothing_and_other_sources_are_refused(stores, tmp_path):
    data, scenes, images = stores
    store = shutil.copytree(images, tmp_path / "images")
    before = read_manifest(store).to_json()
    again = _run("--input", data, "--output", store, "--source", "images", "--detector", "oracle")
    assert again.exit_code == 0, again.output
    assert "already stored (resumed) 3" in _text(again) and "clips written 0" in _text(again)
    assert read_manifest(store).parts == SceneGraphStore(images).manifest.parts
    as_scenes = _run("--input", data, "--output", store)
    assert as_scenes.exit_code == 2 and "extracted from images" in _text(as_scenes)
    other_lanes = _run("--input", data, "--output", store, "--source", "images", "--detector", "oracle", "--lanes", "offsets")
    assert other_lanes.exit_code == 2 and "lanes: store 'auto', this run 'offsets'" in _text(other_lanes)
    assert read_manifest(store).to_json()["parts"] == before["parts"]
    assert read_manifest(store).sources == read_manifest(images).sources


def test_appending_images_to_a_scenes_store_is_refused(stores, tmp_path):
    data, scenes, _ = stores
    store = shutil.copytree(scenes, tmp_path / "scenes")
    result = _run("--input", data, "--output", store, "--source", "images", "--detector", "oracle")
    assert result.exit_code == 2
    assert "extracted from scenes" in _text(result) and "this run extracts from images" in _text(result)
    assert read_manifest(store).counts() == read_manifest(scenes).counts()
    assert [s["kind"] for s in read_manifest(store).sources] == ["scenes"]


def test_a_store_from_before_source_kinds_counts_as_scenes(tmp_path, stores):
    _, scenes, _ = stores
    store = shutil.copytree(scenes, tmp_path / "old")
    manifest = read_manifest(store)
    old = [{k: v for k, v in s.items() if k != "kind"} for s in manifest.sources]
    write_manifest(store, manifest.touched(sources=tuple(old)))
    kwargs = {"extraction": manifest.extraction, "feature_spec": FeatureSpec.one_hot(manifest.extraction.node_kinds)}
    with StoreWriter.open(store, source={**old[0], "kind": "scenes"}, **kwargs):
        pass
    assert len(read_manifest(store).sources) == 1  # the same source, not a second entry
    with pytest.raises(ConfigError, match="extracted from scenes"):
        StoreWriter.open(store, source={**old[0], "kind": "images", "detector": "oracle"}, **kwargs)


def test_an_explicit_camera_bev_is_recorded_and_gives_the_same_graphs(stores, tmp_path):
    data, _, images = stores
    bev = tmp_path / "camera.json"
    shutil.copy(data / "1_highway" / "rs2v" / "camera.json", bev)
    out = tmp_path / "s"
    result = _run("--input", data, "--output", out, "--source", "images", "--detector", "oracle", "--bev", bev,
                  "--score-threshold", "0.3")
    assert result.exit_code == 0, result.output
    (source,) = read_manifest(out).sources
    assert source["bev"] == str(bev.resolve()) and len(source["bev_sha256"]) == 64 and source["score_threshold"] == 0.3
    mine, reference = SceneGraphStore(out), SceneGraphStore(images)
    for clip_id in reference.clip_ids:
        a, b = mine.graphs(clip_id), reference.graphs(clip_id)
        assert a.node_ids == b.node_ids and np.array_equal(a.edge_index, b.edge_index)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--source", "images"], "--source images needs --detector"),
        (["--source", "pictures", "--detector", "oracle"], "'pictures' is not one of 'scenes', 'images'"),
        (["--detector", "oracle"], "--detector: only used with --source images"),
        (["--source", "images", "--detector", "no/such/detector"], "--detector no/such/detector"),
        (["--source", "images", "--detector", "oracle", "--lanes", "sideways"], "'sideways' is not one of 'auto'"),
    ],
)
def test_bad_options_exit_2(stores, tmp_path, args, expected):
    data, _, _ = stores
    result = _run("-i", data, "-o", tmp_path / "s", *args)
    assert result.exit_code == 2 and expected in _text(result), _text(result)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("content", ['{"width": 640}', "not json", None])
def test_a_bad_bev_file_exits_2_naming_it(stores, tmp_path, content):
    data, _, _ = stores
    bev = tmp_path / "my_bev.json"
    if content is not None:
        bev.write_text(content)
    result = _run("--input", data, "--output", tmp_path / "s", "--source", "images", "--detector", "oracle", "--bev", bev)
    assert result.exit_code == 2 and "--bev" in _text(result) and "my_bev.json" in _text(result), _text(result)
    assert not (tmp_path / "s").exists()


def test_two_worker_processes_give_the_same_store(stores, tmp_path):
    data, _, images = stores
    out = tmp_path / "s"
    result = _run("--input", data, "--output", out, "--source", "images", "--detector", "oracle", "--workers", "2",
                  "--chunk-clips", "2")
    assert result.exit_code == 0, result.output
    mine, reference = SceneGraphStore(out), SceneGraphStore(images)
    assert mine.clip_ids == reference.clip_ids and len(mine.manifest.parts) == 2
    assert mine.manifest.sources[0]["kind"] == "images"
    for clip_id in reference.clip_ids:
        a, b = mine.graphs(clip_id), reference.graphs(clip_id)
        assert a.node_ids == b.node_ids and np.array_equal(a.edge_type, b.edge_type)


def test_detector_provenance_changes_with_its_weights(tmp_path):
    from roadscene2vec.images.pipeline import ImageSource

    folder = tmp_path / "det"
    folder.mkdir()
    (folder / "detector.json").write_text('{"format": "roadscene2vec.detector"}')
    (folder / "detector.safetensors").write_bytes(b"weights one")
    first = ImageSource(str(folder)).provenance()["detector_sha256"]
    (folder / "detector.safetensors").write_bytes(b"weights two")
    second = ImageSource(str(folder)).provenance()["detector_sha256"]
    assert first is not None and len(first) == 64 and first != second
    assert ImageSource("oracle").provenance()["detector_sha256"] is None


def test_worker_processes_share_the_cores_out():
    # Each spawned worker would otherwise run torch with one thread per core: 2 workers x 2
    # threads on 2 cores ran 6x slower than 2 x 1 (measured on the trained detector).
    import os

    import torch

    from roadscene2vec.cli.extract_cmd import _threads_per_worker
    from roadscene2vec.images import pipeline
    from roadscene2vec.images.pipeline import ImageSource

    cores = len(os.sched_getaffinity(0))
    assert _threads_per_worker(1) is None
    assert _threads_per_worker(2) == max(1, cores // 2) and _threads_per_worker(64) == 1
    before = torch.get_num_threads()
    try:
        pipeline.detector_for(ImageSource("oracle", threads=1))
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)
        pipeline._DETECTORS.clear()
    with pytest.raises(ConfigError, match="threads"):
        ImageSource("oracle", threads=0)
