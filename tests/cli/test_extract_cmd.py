"""``rs2v extract`` end to end: generated and original-layout clips -> store -> PyG dataset."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

import roadscene2vec.ingest.pipeline as pipeline
from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.cli.main import app
from roadscene2vec.sources import write_clip
from roadscene2vec.store import SceneGraphStore

runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, ["extract", *map(str, args)], catch_exceptions=False)


@pytest.fixture
def generated(tmp_path) -> Path:
    root = tmp_path / "generated"
    for i in range(6):
        write_clip(synthetic_scene_clip(i, num_frames=5, num_cars=3, ignored=(i == 4)), root)
    return root


def _vehicle(location, velocity, lane_idx, **extra):
    return {
        "velocity_abs": int(3.6 * abs(velocity[1])), "velocity": velocity, "location": location,
        "rotation": [90, 0, 0], "ang_velocity": [0, 0, 0], "name": "Tesla Model3",
        "left_blinker_on": True, "right_blinker_on": False, "brake_light_on": True,
        "lane_id": -1 - lane_idx, "road_id": 10, "lane_idx": lane_idx, **extra,
    }  # fmt: skip


def _waypoint(x, y, lane_idx):
    return {
        "location_x": x, "location_y": y, "location_z": 0.0, "lane_id": -1 - lane_idx, "road_id": 10,
        "lane_type": "Driving", "lane_width": 3.5, "right_lane_marking_type": "Broken",
        "left_lane_marking_type": "Broken", "lane_change": "Both", "is_junction": False,
    }  # fmt: skip


def write_original_clip(root: Path, name: str, label: str) -> Path:
    """A clip folder as the original CARLA recorder writes it (no rs2v/ sidecar)."""
    folder = root / name
    (folder / "scene_raw").mkdir(parents=True)
    frames = {}
    for step in range(4):
        y = 50 + 1 * step
        frames[str(2000 + step)] = {
            "ego": _vehicle([100, y, 0], [0, 20, 0], 1, orig_lane_idx=1),
            "actors": {
                "31": _vehicle([96, y + 12, 0], [0, 18, 0], 0, relative_position="curr"),
                "32": _vehicle([100, y - 8, 0], [0, 22, 0], 1, relative_position="curr"),
            },
            "pedestrians": {}, "trafficlights": {}, "signs": {},
            "lane": {"lanes": [{"curr": [_waypoint(96.5, y, 0)], "next": [], "prev": []},
                               {"curr": [_waypoint(100.0, y, 1)], "next": [], "prev": []}],
                     "ego_lane_idx": 1},
        }  # fmt: skip
    (folder / "scene_raw" / "2000-2003.json").write_text(json.dumps(frames))
    (folder / "label.txt").write_text(label)
    (folder / "metadata.txt").write_text(json.dumps({"lane_change_direction": "left", "wetness": 0.0}))
    return folder


def test_generated_dataset_to_pyg(generated, tmp_path):
    result = _run("--input", generated, "--output", tmp_path / "s", "--chunk-clips", "2")
    assert result.exit_code == 0, result.output
    assert "clips written" in result.output and "skipped ignored: 1 (4_lanechange)" in result.output
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == ["0_lanechange", "1_lanechange", "2_lanechange", "3_lanechange", "5_lanechange"]
    assert store.extraction.rules == "default" and store.manifest.counts()["frames"] == 25

    from roadscene2vec.tensorize import SceneGraphDataset, collate_clips

    dataset = SceneGraphDataset(tmp_path / "s")
    batch = collate_clips([dataset[i] for i in range(len(dataset))])
    assert batch.num_clips == 5 and batch.num_graphs == 25
    assert batch.x.shape[1] == len(store.node_kinds) and int(batch.edge_type.max()) < dataset.num_relations
    assert batch.y_clip.tolist() == [1, 0, 1, 0, 0]  # even clip numbers are rated risky
    batch.graphs.validate()


def test_original_layout_with_compat_rules(tmp_path):
    root = tmp_path / "original"
    write_original_clip(root, "3_lanechange", "0.5, 2")
    write_original_clip(root, "8_lanechange", "-1.0, 1")
    result = _run("--input", root, "--output", tmp_path / "s", "--rules", "compat")
    assert result.exit_code == 0, result.output
    store = SceneGraphStore(tmp_path / "s")
    assert store.extraction.rules == "compat" and store.clip_ids == ["3_lanechange", "8_lanechange"]
    assert [store.labels(c).risky for c in store.clip_ids] == [True, False]
    graphs = store.graphs("3_lanechange")
    assert graphs.frame_index.tolist() == [2000, 2001, 2002, 2003]
    kinds = {store.node_kinds[k] for k in graphs.node_kind.tolist()}
    assert {"road", "lane"} <= kinds and len(kinds) >= 4
    from roadscene2vec.tensorize import SceneGraphDataset

    item = SceneGraphDataset(tmp_path / "s")[0]
    item.validate()
    assert item.num_frames == 4 and item.num_edges > 0


def test_limit_then_resume(generated, tmp_path):
    assert _run("--input", generated, "--output", tmp_path / "s", "--limit", "2").exit_code == 0
    assert SceneGraphStore(tmp_path / "s").clip_ids == ["0_lanechange", "1_lanechange"]
    result = _run("--input", generated, "--output", tmp_path / "s")
    assert result.exit_code == 0
    assert re.search(r"already stored \(resumed\)\s*│\s*2\s*│", result.output), result.output
    assert re.search(r"clips written\s*│\s*3\s*│", result.output), result.output
    assert len(SceneGraphStore(tmp_path / "s")) == 5


def test_interrupt_and_rerun(generated, tmp_path, monkeypatch):
    real = pipeline.process_folders
    calls = []

    def flaky(folders, *args, **kwargs):
        calls.append(folders)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(folders, *args, **kwargs)

    monkeypatch.setattr(pipeline, "process_folders", flaky)
    # --chunk-clips 1: one folder per work item, so the third item is the third clip
    result = _run("--input", generated, "--output", tmp_path / "s", "--chunk-clips", "1")
    assert result.exit_code == 130
    assert "interrupted" in result.output and "2 clips are committed" in result.output
    monkeypatch.undo()
    assert _run("--input", generated, "--output", tmp_path / "s", "--chunk-clips", "1").exit_code == 0
    store = SceneGraphStore(tmp_path / "s")
    assert len(store) == 5 and store.verify() == []


def _break(root: Path, name: str) -> None:
    next((root / name / "scene_raw").glob("*.json")).write_text("[1, 2")


def test_on_error_policies(generated, tmp_path):
    _break(generated, "2_lanechange")
    result = _run("--input", generated, "--out", tmp_path / "s", "--on-error", "raise")
    assert result.exit_code == 1
    assert "2_lanechange" in result.output and "--on-error skip" in result.output
    assert len(SceneGraphStore(tmp_path / "s")) == 2  # clips before the bad one are kept
    result = _run("-i", generated, "-o", tmp_path / "s")  # skip is the default
    assert result.exit_code == 0 and "skipped SourceFormatError: 1 (2_lanechange)" in result.output
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert {s["clip_id"]: s["reason"].split(":")[0] for s in manifest["skipped"]} == {
        "2_lanechange": "SourceFormatError", "4_lanechange": "ignored",
    }  # fmt: skip


def test_include_ignored_and_kinematic_features(generated, tmp_path):
    result = _run("--input", generated, "--output", tmp_path / "s", "--include-ignored", "--kinematic-features")
    assert result.exit_code == 0
    store = SceneGraphStore(tmp_path / "s")
    assert len(store) == 6 and store.select(ignored=True) == ["4_lanechange"]
    assert store.feature_spec.num_features == len(store.node_kinds) + 7


def test_preset_risk_adds_the_timing_relations(generated, tmp_path):
    result = _run("--input", generated, "--output", tmp_path / "s", "--preset", "risk")
    assert result.exit_code == 0, result.output
    store = SceneGraphStore(tmp_path / "s")
    assert "TTC_Critical" in store.relations and store.extraction.config["units"] == "metres"
    bad = runner.invoke(app, ["extract", "--input", str(generated), "--output", str(tmp_path / "t"), "--preset", "fast"])
    assert bad.exit_code == 2 and "preset" in bad.output


def test_config_mismatch_and_bad_options(generated, tmp_path):
    assert _run("--input", generated, "--output", tmp_path / "s", "--limit", "1").exit_code == 0
    result = _run("--input", generated, "--output", tmp_path / "s", "--rules", "compat")
    assert result.exit_code == 2 and "another --output, or --overwrite" in result.output.replace("\n", " ")
    assert _run("--input", generated, "--output", tmp_path / "s", "--rules", "compat", "--overwrite").exit_code == 0
    result = _run("--input", tmp_path / "missing", "--output", tmp_path / "t")
    assert result.exit_code == 2 and "does not exist" in result.output
    result = _run("--input", generated, "--output", tmp_path / "t", "--on-error", "ignore")
    assert result.exit_code == 2 and "--on-error" in result.output and "'ignore' is not one of" in result.output


def test_worker_processes(generated, tmp_path):
    result = _run("--input", generated, "--output", tmp_path / "s", "--workers", "2")
    assert result.exit_code == 0, result.output
    assert SceneGraphStore(tmp_path / "s").clip_ids[-1] == "5_lanechange"


def test_dask_scheduler(generated, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        result = _run("--input", generated, "--output", tmp_path / "s", "--scheduler", cluster.scheduler_address)
    assert result.exit_code == 0, result.output
    assert len(SceneGraphStore(tmp_path / "s")) == 5
