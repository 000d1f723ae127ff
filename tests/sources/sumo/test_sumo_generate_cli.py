"""``rs2v generate`` with SUMO end to end: folder layout, foundation readers, determinism, resume."""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.sources.dataset import load_dataset

pytestmark = pytest.mark.sumo
RS2V = str(Path(sys.executable).with_name("rs2v"))  # the console script of this environment


def _args(out: Path, cache: Path, *extra: str) -> list[str]:
    return ["generate", "--out", str(out), "--simulator", "sumo", "--scenario", "highway-lanechange,urban",
            "--seed", "11", "--cache-dir", str(cache), *extra]


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != "rs2v-generate.json"}


def test_tiny_mixed_run_in_the_original_layout(tmp_path: Path, sumo_cache):
    out = tmp_path / "ds"
    result = CliRunner().invoke(app, _args(out, sumo_cache, "--clips", "4", "--seconds", "2",
                                           "--image-size", "160x90", "--json"))
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout[result.stdout.index("{"):])
    assert report["written"] == 4 and report["failed"] == 0
    assert set(report["label_balance"]) == {"all", "highway-lanechange", "urban"}
    loaded = load_dataset(out, on_error="raise")
    assert [c.clip_id for c in loaded.clips] == ["0_highway-lanechange", "1_urban", "2_highway-lanechange", "3_urban"]
    for clip in loaded.clips:
        folder = out / clip.clip_id
        assert len(clip.frames) == 20 and clip.labels.is_rated and clip.labels.collision is not None
        assert len(list((folder / "raw_images").glob("*.jpg"))) == 20
        assert len(list((folder / "topdown_images").iterdir())) == 20
        mean, count = (float(x) for x in (folder / "label.txt").read_text().split(","))
        assert mean == clip.labels.risk_mean - 3.0 and count == 1.0
        metadata = ast.literal_eval((folder / "metadata.txt").read_text())  # as the original reads it
        assert metadata["simulator"] == "sumo" and metadata["scenario"] == clip.action
        for name in ("boxes", "camera", "scenario", "safety"):
            assert (folder / "rs2v" / f"{name}.json").is_file()
        scenario = json.loads((folder / "rs2v" / "scenario.json").read_text())
        assert scenario["scenario"] == clip.action and scenario["severity"] == metadata["severity"]
        boxes = json.loads((folder / "rs2v" / "boxes.json").read_text())["frames"]
        assert set(boxes) == {str(f.frame_index) for f in clip.frames}


def test_no_images_run_and_rerun_is_a_no_op(tmp_path: Path, sumo_cache):
    out = tmp_path / "ds"
    runner = CliRunner()
    first = runner.invoke(app, _args(out, sumo_cache, "--clips", "2", "--seconds", "1", "--no-images"))
    assert first.exit_code == 0, first.output
    assert not (out / "0_highway-lanechange" / "raw_images").exists() or not any(
        (out / "0_highway-lanechange" / "raw_images").iterdir())
    before = _files(out)
    again = runner.invoke(app, _args(out, sumo_cache, "--clips", "2", "--seconds", "1", "--no-images"))
    assert again.exit_code == 0 and "already there 2" in again.output
    assert _files(out) == before
    refused = runner.invoke(app, _args(out, sumo_cache, "--clips", "2", "--seconds", "3", "--no-images"))
    assert refused.exit_code == 2 and "duration_s" in refused.output


@pytest.mark.slow
def test_same_seed_same_files_for_any_worker_count(tmp_path: Path, sumo_cache):
    runner = CliRunner()
    common = ("--clips", "4", "--seconds", "2", "--image-size", "96x54")
    one = runner.invoke(app, _args(tmp_path / "one", sumo_cache, *common, "--workers", "1"))
    two = runner.invoke(app, _args(tmp_path / "two", sumo_cache, *common, "--workers", "2"))
    assert one.exit_code == 0 and two.exit_code == 0, (one.output, two.output)
    files_one, files_two = _files(tmp_path / "one"), _files(tmp_path / "two")
    assert files_one.keys() == files_two.keys() and len(files_one) > 4 * 40
    assert files_one == files_two


@pytest.mark.slow
def test_killed_run_resumes_without_duplicates(tmp_path: Path, sumo_cache):
    out, clean = tmp_path / "killed", tmp_path / "clean"
    extra = ("--clips", "6", "--seconds", "4", "--image-size", "320x180")
    command = [RS2V, *_args(out, sumo_cache, *extra)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            done = [p for p in out.glob("*_*") if p.is_dir() and not p.name.startswith(".")] if out.exists() else []
            if len(done) >= 2 or process.poll() is not None:
                break
            time.sleep(0.05)
        assert process.poll() is None, "the run finished before it could be interrupted"
        os.kill(process.pid, signal.SIGKILL)  # no chance to clean up
    finally:
        process.wait(timeout=30)
    interrupted = load_dataset(out, on_error="raise")  # every clip folder present is complete
    assert 2 <= len(interrupted.clips) < 6
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    names = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert names == sorted(f"{n}_{s}" for n, s in zip(range(6), ["highway-lanechange", "urban"] * 3, strict=True))
    assert CliRunner().invoke(app, _args(clean, sumo_cache, *extra)).exit_code == 0
    assert _files(out) == _files(clean)


def test_console_script_has_the_command():
    result = subprocess.run([RS2V, "generate", "--help"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and "--scenario" in result.stdout
