"""End-to-end: ``rs2v inspect`` on datasets of both original layouts and of ours."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from fixtures import original_builders as builders
from roadscene2vec.cli.main import app
from roadscene2vec.sources import write_clip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels

runner = CliRunner()


def _invoke(*args: str):
    return runner.invoke(app, ["inspect", *map(str, args)])


def _summary(*args):
    result = _invoke(*args, "--json")
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_newer_layout_dataset(tmp_path):
    builders.write_newer_clip(tmp_path, "1_lanechange")
    builders.write_newer_clip(tmp_path, "2_lanechange", label=None)
    s = _summary(tmp_path)
    assert (s["clips"], s["frames"], s["layouts"]) == (2, 6, {"json": 2})
    assert s["frame_rate_hz"] == {"20": 2}
    assert s["actors_per_frame"]["pedestrian"] == {"mean": 1.0, "max": 1}
    assert s["labels"] == {"risky": 0, "safe": 1, "unrated": 1, "risky_thresholds": [3.0]}


def test_older_layouts_dataset(tmp_path):
    builders.write_oldest_clip(tmp_path, "3")
    builders.write_intermediate_clip(tmp_path, "4_lanechange")
    s = _summary(tmp_path)
    assert (s["clips"], s["frames"], s["layouts"]) == (2, 8, {"txt": 2})
    assert s["actors_per_frame"]["all"] == {"mean": 1.5, "max": 2}
    assert s["ignored"] == {"count": 1, "clips": ["4_lanechange"]}
    assert s["labels"]["risky"] == 2


def test_our_dataset_and_threshold_option(tmp_path):
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    bus = Actor("9", ActorKind.BUS, (20.0, 0.0, 0.0), 0.0)
    for number, mean in ((1, 2.0), (2, 3.0), (3, 4.5)):
        frames = tuple(Frame(i, 0.1 * i, ego, (bus,) * (i % 2)) for i in range(10))
        write_clip(Clip(f"{number}_gen", frames, 0.1, Labels(mean, 1, collision=False)), tmp_path)
    s = _summary(tmp_path)
    assert (s["clips"], s["frames"], s["frame_rate_hz"], s["layouts"]) == (3, 30, {"10": 3}, {"rs2v": 3})
    assert s["actors_per_frame"]["bus"] == {"mean": 0.5, "max": 1}
    assert (s["labels"]["risky"], s["labels"]["safe"]) == (2, 1)
    assert s["collisions"] == {"yes": 0, "no": 3, "unknown": 0}
    strict = _summary(tmp_path, "--risky-threshold", "4.0")
    assert (strict["labels"]["risky"], strict["labels"]["safe"], strict["labels"]["risky_thresholds"]) == (
        1,
        2,
        [4.0],
    )


def test_table_output_lists_skipped_clips_with_reasons(tmp_path):
    builders.write_newer_clip(tmp_path, "1_ok")
    bad = builders.write_newer_clip(tmp_path, "2_bad")
    (bad / "label.txt").write_text("9, 1")
    result = _invoke(tmp_path)
    assert result.exit_code == 0, result.output
    for text in ("clips", "frame rate [Hz]", "pedestrian", "Skipped clips", "2_bad", "-2..2"):
        assert text in result.stdout, text


def test_on_error_raise_fails_with_the_reason(tmp_path):
    bad = builders.write_newer_clip(tmp_path, "2_bad")
    (bad / "ignore.txt").write_text("maybe")
    result = _invoke(tmp_path, "--on-error", "raise")
    assert result.exit_code == 1
    assert "ignore.txt" in result.stderr and "expected an integer" in result.stderr


@pytest.mark.parametrize(
    "make", [lambda p: p / "missing", lambda p: (p / "f.txt", (p / "f.txt").write_text("x"))[0]]
)
def test_missing_dataset_folder(tmp_path, make):
    result = _invoke(make(tmp_path))
    assert result.exit_code == 2 and "error: dataset folder" in result.stderr


def test_bad_on_error_value(tmp_path):
    result = _invoke(tmp_path, "--on-error", "ignore")
    assert result.exit_code == 2 and "--on-error" in result.stderr


def test_label_balance_by_action_counts_near_misses_and_collisions(tmp_path):
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    frames = tuple(Frame(i, 0.1 * i, ego) for i in range(3))
    cases = [("1_highway", 1.0, False), ("2_highway", 4.0, False), ("3_urban", 5.0, True), ("4_urban", 3.0, False),
             ("5_urban", 2.0, False), ("6", None, None)]
    for clip_id, score, collided in cases:
        labels = Labels(score, 0 if score is None else 1, collision=collided,
                        collision_frame=2 if collided else None)
        write_clip(Clip(clip_id, frames, 0.1, labels), tmp_path)
    s = _summary(tmp_path)
    zero = dict.fromkeys(("safe", "risky", "near_miss", "collision", "unrated"), 0)
    assert s["outcomes"] == {
        "all": {**zero, "safe": 2, "risky": 1, "near_miss": 1, "collision": 1, "unrated": 1},
        "-": {**zero, "unrated": 1},
        "highway": {**zero, "safe": 1, "near_miss": 1},
        "urban": {**zero, "safe": 1, "risky": 1, "collision": 1},
    }
    table = _invoke(tmp_path)
    assert table.exit_code == 0 and "Label balance by action" in table.stdout and "near miss" in table.stdout


def test_folder_without_clips_is_an_error(tmp_path):
    (tmp_path / "notes.txt").write_text("no clips here")
    for args in ((tmp_path,), (tmp_path, "--json")):
        result = _invoke(*args)
        assert result.exit_code == 1 and "no clip folders found" in result.stderr and result.stdout == ""
