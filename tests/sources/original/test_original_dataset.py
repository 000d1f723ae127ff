"""load_dataset: ordering, the on_error policy, skipped clips with reasons, the summary counts."""

from __future__ import annotations

import json

import pytest

from fixtures import original_builders as builders
from roadscene2vec.errors import SourceFormatError, ValidationError
from roadscene2vec.sources import dataset_summary, iter_clip_folders, load_dataset, write_clip
from roadscene2vec.sources.original import read_clip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels


def _dataset(root):
    builders.write_newer_clip(root, "22_lanechange")
    builders.write_oldest_clip(root, "5")
    builders.write_intermediate_clip(root, "7_lanechange")
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    bike = Actor("b", ActorKind.BICYCLE, (5.0, 0.0, 0.0), 0.0)
    frames = tuple(Frame(i, 0.1 * i, ego, (bike,) if i else ()) for i in range(4))
    write_clip(Clip("100_ours", frames, 0.1, Labels(1.5, 2, collision=True, collision_frame=3)), root)
    bad = builders.write_newer_clip(root, "30_broken")
    (bad / "scene_raw" / "1000-1002.json").write_text("{oops")
    (root / "README.txt").write_text("not a clip")
    (root / ".30_tmp.tmp-xyz").mkdir()  # leftover of an interrupted atomic write
    (root / ".git").mkdir()
    (root / "notes").mkdir()


def test_iter_clip_folders_sorted_by_integer_prefix(tmp_path):
    _dataset(tmp_path)
    assert [p.name for p in iter_clip_folders(tmp_path)] == [
        "5",
        "7_lanechange",
        "22_lanechange",
        "30_broken",
        "100_ours",
    ]


def test_skip_policy_reports_every_left_out_folder(tmp_path):
    _dataset(tmp_path)
    load = load_dataset(tmp_path, on_error="skip")
    assert [c.clip_id for c in load.clips] == ["5", "7_lanechange", "22_lanechange", "100_ours"]
    reasons = {s.clip_id: s.reason for s in load.skipped}
    assert set(reasons) == {"30_broken", "notes"}
    assert "malformed JSON" in reasons["30_broken"] and "1000-1002.json" in reasons["30_broken"]
    assert "not a clip folder" in reasons["notes"]
    assert load.layouts == {"5": "txt", "7_lanechange": "txt", "22_lanechange": "json", "100_ours": "rs2v"}


def test_raise_policy_stops_at_the_first_problem(tmp_path):
    _dataset(tmp_path)
    with pytest.raises(SourceFormatError, match="not a clip folder"):
        load_dataset(tmp_path)
    (tmp_path / "notes").rmdir()
    with pytest.raises(SourceFormatError, match="malformed JSON") as info:
        load_dataset(tmp_path, on_error="raise")
    assert info.value.path.name == "1000-1002.json"


def test_bad_arguments(tmp_path):
    with pytest.raises(ValidationError, match="on_error"):
        load_dataset(tmp_path, on_error="ignore")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_dataset(tmp_path / "missing")
    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError):
        load_dataset(tmp_path / "file")


def test_summary_counts(tmp_path):
    _dataset(tmp_path)
    summary = dataset_summary(load_dataset(tmp_path, on_error="skip"))
    assert summary["clips"] == 4
    assert summary["frames"] == 3 + 4 + 4 + 4
    assert summary["frames_per_clip"] == {"min": 3.0, "mean": 15 / 4, "max": 4.0}
    assert summary["frame_rate_hz"] == {"10": 1, "20": 3}
    assert summary["layouts"] == {"json": 1, "rs2v": 1, "txt": 2}
    per_frame = summary["actors_per_frame"]
    # newer: 1 truck, 1 motorcycle, 1 pedestrian in each of 3 frames; oldest: 1 car x 4;
    # intermediate: 1 car + 1 bicycle x 4; ours: a bicycle in 3 of 4 frames.
    assert per_frame["truck"] == {"mean": 3 / 15, "max": 1}
    assert per_frame["car"] == {"mean": 8 / 15, "max": 1}
    assert per_frame["bicycle"] == {"mean": 7 / 15, "max": 1}
    assert per_frame["all"] == {"mean": (9 + 4 + 8 + 3) / 15, "max": 3}
    assert per_frame["bus"] == {"mean": 0.0, "max": 0}
    assert summary["lights_per_frame"]["max"] == 1
    # labels: newer 2.5 safe, oldest 4.0 risky, intermediate 3.0 risky (neutral), ours 1.5 safe.
    assert (
        summary["labels"]["risky"] == 2
        and summary["labels"]["safe"] == 2
        and summary["labels"]["unrated"] == 0
    )
    assert summary["collisions"] == {"yes": 1, "no": 0, "unknown": 3}
    assert summary["ignored"] == {"count": 1, "clips": ["7_lanechange"]}
    assert [s["clip_id"] for s in summary["skipped"]] == ["notes", "30_broken"]
    json.dumps(summary, allow_nan=False)


def test_stray_images_are_reported_not_dropped_silently(tmp_path):
    folder = builders.write_newer_clip(tmp_path)
    (folder / "raw_images" / "00000999.jpg").write_bytes(builders.JPEG_BYTES)
    load = load_dataset(tmp_path)
    assert sorted(load.clips[0].image_paths) == [1000, 1001, 1002]
    assert "no frame in scene_raw" in load.notes["22_lanechange"][0]


def test_relabelled_clip_prefers_label_txt(tmp_path):
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    folder = write_clip(Clip("1", (Frame(0, 0.0, ego),), 0.1, Labels(2.0, 1)), tmp_path)
    (folder / "label.txt").write_text("0.5, 2")  # the original annotator added a rating of 5
    load = load_dataset(tmp_path)
    assert load.clips[0].labels.risk_mean == 3.5 and load.clips[0].labels.risk_count == 2
    assert "differs" in load.notes["1"][0]
    assert read_clip(folder, risky_threshold=4.0).labels.risky is False


def test_progress_bar_option(tmp_path):
    builders.write_oldest_clip(tmp_path)
    assert len(load_dataset(tmp_path, progress=True).clips) == 1
