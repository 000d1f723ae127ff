"""Appending and crash recovery: no clip is lost or duplicated, half-written parts vanish."""

from __future__ import annotations

import json
import os

import pandas as pd
import pytest

import roadscene2vec.store.writer as writer_module
from fixtures.store_synthetic import NODE_KINDS, synthetic_clips
from roadscene2vec.errors import ConfigError, ValidationError
from roadscene2vec.store import FeatureSpec, SceneGraphStore, SkipRecord, StoreLockedError


def _ids(clips):
    return [c.clip_id for c in clips]


def test_append_in_a_second_session(tmp_path, open_writer):
    clips = synthetic_clips(6, num_frames=3, num_cars=2)
    with open_writer(tmp_path / "s") as writer:
        writer.write(clips[:3])
    with open_writer(tmp_path / "s") as writer:
        assert writer.clip_ids == frozenset(_ids(clips[:3]))
        assert writer.source_path(clips[0].clip_id) == clips[0].record.source_path
        writer.write(clips[3:])
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == _ids(clips)
    nodes = pd.read_parquet(tmp_path / "s" / "nodes")
    assert nodes.groupby("clip_id", observed=True).size().to_dict() == {
        c.clip_id: int(c.graphs.node_ptr[-1]) for c in clips
    }


def test_duplicates_are_refused(tmp_path, open_writer):
    clips = synthetic_clips(2, num_frames=2, num_cars=1)
    with open_writer(tmp_path / "s") as writer:
        writer.write(clips)
        with pytest.raises(ValidationError, match="already in the store"):
            writer.write(clips[1:])
        with pytest.raises(ValidationError, match="repeated"):
            writer.write(synthetic_clips(1, start=5) * 2)
    assert SceneGraphStore(tmp_path / "s").clip_ids == _ids(clips)


def test_crash_before_commit_leaves_no_trace(tmp_path, open_writer, monkeypatch):
    clips = synthetic_clips(4, num_frames=3, num_cars=2)
    root = tmp_path / "s"
    with open_writer(root) as writer:
        writer.write(clips[:2])

    def crash(*args, **kwargs):
        raise KeyboardInterrupt

    writer = open_writer(root)
    monkeypatch.setattr(writer_module, "write_manifest", crash)
    with pytest.raises(KeyboardInterrupt):
        writer.write(clips[2:])
    monkeypatch.undo()
    writer._lock.unlink()  # the process "died" without releasing its lock
    hidden = sorted(p.name for p in (root / "nodes").iterdir())
    assert hidden == ["_part-000002.parquet", "part-000001.parquet"]
    # Readers see only committed clips, even before recovery (pandas skips "_" files).
    assert SceneGraphStore(root).clip_ids == _ids(clips[:2])
    assert set(pd.read_parquet(root / "clips")["clip_id"]) == set(_ids(clips[:2]))

    with open_writer(root) as writer:
        assert writer.recovered and all("removed uncommitted" in r for r in writer.recovered)
        assert writer.clip_ids == frozenset(_ids(clips[:2]))
        writer.write([c for c in clips if not writer.has_clip(c.clip_id)])
    store = SceneGraphStore(root)
    assert store.clip_ids == _ids(clips)
    assert store.verify() == []
    assert len(pd.read_parquet(root / "clips")) == 4


def test_crash_after_commit_is_rolled_forward(tmp_path, open_writer, monkeypatch):
    clips = synthetic_clips(3, num_frames=2, num_cars=1)
    root = tmp_path / "s"
    real_replace = os.replace

    def replace(src, dst):
        if os.path.basename(src).startswith("_part-"):
            raise KeyboardInterrupt
        return real_replace(src, dst)

    writer = open_writer(root)
    monkeypatch.setattr(writer_module.os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        writer.write(clips)
    monkeypatch.undo()
    writer._lock.unlink()
    assert SceneGraphStore(root).clip_ids == _ids(clips)  # committed: readable under the hidden name
    with open_writer(root) as writer:
        assert any(r.startswith("completed") for r in writer.recovered)
    assert sorted(p.name for p in (root / "edges").iterdir()) == ["part-000001.parquet"]
    assert SceneGraphStore(root).verify() == []


def test_skips_are_recorded_and_cleared_when_written(tmp_path, open_writer):
    clips = synthetic_clips(2, num_frames=2, num_cars=1)
    root = tmp_path / "s"
    with open_writer(root) as writer:
        writer.record_skipped([SkipRecord(clips[0].clip_id, "/x", "ValueError: bad"), SkipRecord("9_a", "/y", "ignored")])
    manifest = json.loads((root / "manifest.json").read_text())
    assert [s["clip_id"] for s in manifest["skipped"]] == [clips[0].clip_id, "9_a"]
    assert manifest["counts"]["skipped"] == 2
    with open_writer(root) as writer:
        writer.write(clips)
    store = SceneGraphStore(root)
    assert [s.clip_id for s in store.manifest.skipped] == ["9_a"]
    assert store.manifest.skip_reasons() == {"ignored": 1}


def test_other_config_or_spec_is_refused(tmp_path, open_writer):
    root = tmp_path / "s"
    with open_writer(root) as writer:
        writer.write(synthetic_clips(1))
    with pytest.raises(ConfigError, match="extracted with config aaaaaaaaaaaa"):
        open_writer(root, sha="b" * 64)
    with pytest.raises(ConfigError, match="kinematic columns"):
        open_writer(root, spec=FeatureSpec.with_kinematics(NODE_KINDS))
    with open_writer(root, sha="b" * 64, overwrite=True) as writer:
        assert writer.clip_ids == frozenset()


def test_lock_keeps_a_second_writer_out(tmp_path, open_writer):
    root = tmp_path / "s"
    with open_writer(root):
        with pytest.raises(StoreLockedError, match="another writer"):
            open_writer(root)
    with open_writer(root):  # released on close
        pass


def test_non_store_folder_is_refused(tmp_path, open_writer):
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a store"):
        open_writer(tmp_path / "d", overwrite=True)
    assert (tmp_path / "d" / "notes.txt").exists()
