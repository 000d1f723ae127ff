"""``rs2v/frames.safetensors``: sidecar path == JSON path == object reader; a changed JSON is never shadowed."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import msgspec
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from safetensors.numpy import load, save

from fixtures import original_strategies as strategies
from roadscene2vec.sources.original import exact_sidecar as sidecar
from roadscene2vec.sources.original import read_clip, write_clip
from roadscene2vec.sources.original.columnar import _fast, read_clip_columns
from roadscene2vec.types import Actor, Clip, Frame, Labels
from roadscene2vec.types.columns import ARRAY_FIELDS, FrameColumns


def _same_columns(a: FrameColumns, b: FrameColumns) -> None:
    for name in ARRAY_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        if x.dtype == object:
            assert x.tolist() == y.tolist(), name
        else:
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


def _scene(folder: Path) -> Path:
    (scene,) = (folder / "scene_raw").glob("*.json")
    return scene


def _sidecar_used(folder: Path) -> bool:
    scene = _scene(folder)
    return sidecar.read_exact_sidecar(folder, scene.relative_to(folder).as_posix(), scene.read_bytes()) is not None


def _json_path(folder: Path, tmp: Path):
    """The fast path reading the JSON: the same folder without its sidecar."""
    other = tmp / "json-only" / folder.name
    shutil.rmtree(other, ignore_errors=True)
    shutil.copytree(folder, other)
    (other / "rs2v" / sidecar.EXACT_SIDECAR).unlink()
    return _fast(other, None)


def test_layout_covers_every_column():
    assert set(sidecar._SCHEMA) | {"timestamp_s"} == set(ARRAY_FIELDS)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clip=strategies.clips())
def test_sidecar_json_and_object_readers_agree(tmp_path, clip):
    folder = write_clip(clip, tmp_path / "data", replace=True)
    assert _sidecar_used(folder)
    expected = read_clip(folder)
    fast = _fast(folder, None)
    _same_columns(fast.columns, _json_path(folder, tmp_path).columns)
    _same_columns(fast.columns, FrameColumns.from_frames(expected.frames))
    assert fast.columns.to_frames() == expected.frames == clip.frames
    assert (fast.clip_id, fast.frame_period_s, fast.labels, fast.metadata, fast.ignored) == (
        expected.clip_id, expected.frame_period_s, expected.labels, expected.metadata, expected.ignored)  # fmt: skip


def _clip() -> Clip:
    frames = tuple(
        Frame(frame_index=10 + i, timestamp_s=0.1 * i,
              ego=Actor("ego", "car", (1.25 * i, 0.5, 0.0), 0.1, velocity_mps=(12.5, 0.0, 0.0)),
              actors=(Actor("7", "truck", (20.0 + i, 3.5, 0.0), 0.0, velocity_mps=(10.0, 0.0, 0.0), name="Truck"),))
        for i in range(3)
    )  # fmt: skip
    return Clip("4_highway", frames, 0.1, Labels(None, 0, 3.0, None, None))


@pytest.fixture
def written(tmp_path) -> Path:
    folder = write_clip(_clip(), tmp_path)
    assert _sidecar_used(folder)
    return folder


def _agrees_with_object_reader(folder: Path) -> FrameColumns:
    columns = read_clip_columns(folder).columns
    _same_columns(columns, FrameColumns.from_frames(read_clip(folder).frames))
    return columns


def test_edited_json_is_read_not_the_sidecar(written):
    scene = _scene(written)
    frames = json.loads(scene.read_text())
    frames["11"]["actors"]["7"]["rs2v"]["position_m"][0] = 99.0  # a hand edit of the exact value
    scene.write_text(json.dumps(frames))
    assert not _sidecar_used(written)
    assert _agrees_with_object_reader(written).position_m[3, 0] == 99.0


def test_edit_of_the_same_size_is_found(written):
    scene = _scene(written)
    text = scene.read_text()
    edited = text.replace('"position_m": [21.0,', '"position_m": [29.0,', 1)
    assert edited != text and len(edited) == len(text)
    scene.write_text(edited)
    assert not _sidecar_used(written)
    assert _agrees_with_object_reader(written).position_m[3, 0] == 29.0


def test_renamed_json_is_not_bound(written):
    scene = _scene(written)
    scene.rename(scene.with_name("10-13.json"))
    assert not _sidecar_used(written)
    _agrees_with_object_reader(written)


def _rewrite(folder: Path, change) -> None:
    """Rewrite the sidecar with ``change(tensors, metadata)`` applied, keeping its binding."""
    path = folder / "rs2v" / sidecar.EXACT_SIDECAR
    header, tensors = sidecar._load(path.read_bytes())
    meta = msgspec.structs.asdict(header)
    change(tensors, meta)
    path.write_bytes(save(tensors, metadata={sidecar._META_KEY: json.dumps(meta)}))


@pytest.mark.parametrize(
    "change",
    [
        lambda t, m: m.update(schema_version=sidecar.EXACT_VERSION + 1),
        lambda t, m: m.update(format="something.else"),
        lambda t, m: m.update(strings="not a mapping"),
        lambda t, m: m["strings"].pop("kind"),
        lambda t, m: t.pop("kind"),
        lambda t, m: t.update(position_m=t["position_m"][:-1]),
        lambda t, m: t.update(actor_ptr=t["actor_ptr"][::-1].copy()),
        lambda t, m: t.update(heading_rad=t["heading_rad"].astype(np.float32)),
        lambda t, m: t.update(kind=t["kind"] + 5),
        lambda t, m: t["position_m"].__setitem__((0, 0), np.nan),
        lambda t, m: t["size_m"].__setitem__((1, 1), -1.0),
        lambda t, m: t["acceleration_mps2"].__setitem__((0, 0), 1.0),  # partly unknown vector
        lambda t, m: t.update(frame_index=t["frame_index"][::-1].copy()),
        lambda t, m: t["wp_role"].__setitem__(slice(None), 1) if t["wp_role"].size else t.pop("wp_role"),
    ],
)
def test_bad_sidecar_falls_back_to_the_json(written, change):
    _rewrite(written, change)
    _agrees_with_object_reader(written)


@pytest.mark.parametrize("content", [b"", b"garbage", b"\xff" * 8 + b"{}", b"\x02\x00\x00\x00\x00\x00\x00\x00{}"])
def test_unreadable_sidecar_falls_back_to_the_json(written, content):
    (written / "rs2v" / sidecar.EXACT_SIDECAR).write_bytes(content)
    assert not _sidecar_used(written)
    _agrees_with_object_reader(written)


def test_timestamps_follow_clip_json(written):
    record_path = written / "rs2v" / "clip.json"
    record = json.loads(record_path.read_text())
    record["timestamps_s"] = {"10": 0.0, "11": 0.25, "12": 0.5}
    record_path.write_text(json.dumps(record))
    assert _sidecar_used(written)
    assert _agrees_with_object_reader(written).timestamp_s.tolist() == [0.0, 0.25, 0.5]


def test_unchanged_rewrite_is_still_used(written):
    _rewrite(written, lambda t, m: None)
    assert _sidecar_used(written)


def test_sidecar_bytes_are_reproducible(tmp_path):
    first = (write_clip(_clip(), tmp_path / "a") / "rs2v" / sidecar.EXACT_SIDECAR).read_bytes()
    assert all((write_clip(_clip(), tmp_path / f"b{i}") / "rs2v" / sidecar.EXACT_SIDECAR).read_bytes() == first
               for i in range(5))  # fmt: skip


def test_sidecar_holds_every_column_in_its_dtype(written):
    tensors = load((written / "rs2v" / sidecar.EXACT_SIDECAR).read_bytes())
    assert set(tensors) == set(sidecar._SCHEMA)
    assert tensors["kind"].dtype == np.int32 and tensors["position_m"].dtype == np.float64


def test_sidecar_of_an_earlier_release_with_a_sha256_is_still_bound(written):
    import hashlib

    scene = _scene(written)
    digest = hashlib.sha256(scene.read_bytes()).hexdigest()
    _rewrite(written, lambda t, m: m.update(scene_xxh3_128="", scene_sha256=digest))
    assert _sidecar_used(written)
    _rewrite(written, lambda t, m: m.update(scene_sha256="0" * 64))
    assert not _sidecar_used(written)
    _rewrite(written, lambda t, m: m.update(scene_sha256=""))  # no digest at all: not bound
    assert not _sidecar_used(written)


def _with_header(entries: dict, body: bytes) -> bytes:
    text = json.dumps({"__metadata__": {sidecar._META_KEY: '{"format": "f", "schema_version": 1}'}, **entries})
    raw = text.encode() + b" " * (-len(text) % 8)
    return len(raw).to_bytes(8, "little") + raw + body


@pytest.mark.parametrize(
    ("entries", "body"),
    [
        ({"a": {"dtype": "I64", "shape": [2], "data_offsets": [0, 8]}}, bytes(8)),  # shape needs 16 bytes
        ({"a": {"dtype": "I64", "shape": [1], "data_offsets": [8, 16]}}, bytes(16)),  # a gap before it
        ({"a": {"dtype": "I64", "shape": [1], "data_offsets": [0, 8]}}, bytes(16)),  # bytes after the last
        ({"a": {"dtype": "I64", "shape": [2], "data_offsets": [0, 16]},
          "b": {"dtype": "I64", "shape": [1], "data_offsets": [8, 16]}}, bytes(16)),  # overlap
        ({"a": {"dtype": "I64", "shape": [-1], "data_offsets": [0, 0]}}, b""),
        ({"a": {"dtype": "I64", "shape": [1]}}, bytes(8)),
    ],
)
def test_malformed_tensor_tables_are_refused(entries, body):
    with pytest.raises((ValueError, KeyError, msgspec.MsgspecError)):
        sidecar._load(_with_header(entries, body))


def test_header_longer_than_the_file_is_refused():
    with pytest.raises(ValueError):
        sidecar._load((1000).to_bytes(8, "little") + b"{}")


def test_names_equal_to_the_counted_keys_do_not_refuse_the_fast_path(tmp_path):
    # Found by hypothesis: an ego named "velocity_abs" made the record count one too many, so the
    # JSON fast path refused a good file (the counted keys now include their colon).
    frames = (Frame(frame_index=0, timestamp_s=0.0, ego=Actor("0", "car", (0.0, 0.0, 0.0), 0.0, name="velocity_abs"),
                    actors=(Actor("7", "truck", (20.0, 3.5, 0.0), 0.0, name="rs2v"),)),)
    folder = write_clip(Clip("0", frames, 1.0, Labels(None, 0, 1.0, None, None)), tmp_path / "data", replace=True)
    columns = _json_path(folder, tmp_path).columns
    assert columns.to_frames() == read_clip(folder).frames == frames


def test_stamped_sidecar_is_taken_without_reading_the_json(written, monkeypatch):
    scene = _scene(written)
    path = written / "rs2v" / sidecar.EXACT_SIDECAR
    assert path.stat().st_mtime_ns == scene.stat().st_mtime_ns  # the writer's stamp
    digests = []
    monkeypatch.setattr(sidecar, "_digest_matches", lambda meta, data: digests.append(1) or True)
    arrays, data = sidecar.bind_exact_sidecar(written, scene.relative_to(written).as_posix())
    assert arrays is not None and data is None and not digests
    _agrees_with_object_reader(written)
    assert not digests


def test_copy_without_modification_times_is_bound_by_its_digest(written, tmp_path):
    other = tmp_path / "copied" / written.name
    shutil.copytree(written, other, copy_function=shutil.copyfile)  # new modification times
    scene = _scene(other)
    os.utime(scene, ns=(scene.stat().st_atime_ns, scene.stat().st_mtime_ns + 1_000_000))
    arrays, data = sidecar.bind_exact_sidecar(other, scene.relative_to(other).as_posix())
    assert arrays is not None and data == scene.read_bytes()  # read, and its digest matched
    _agrees_with_object_reader(other)


def test_edit_keeping_the_size_and_a_later_time_is_read(written):
    scene = _scene(written)
    before = scene.stat().st_mtime_ns
    text = scene.read_text()
    edited = text.replace('"position_m": [21.0,', '"position_m": [23.0,', 1)
    scene.write_text(edited)
    os.utime(scene, ns=(before, before + 1))  # one nanosecond later than the stamp is enough
    arrays, data = sidecar.bind_exact_sidecar(written, scene.relative_to(written).as_posix())
    assert arrays is None and data == edited.encode()
    assert _agrees_with_object_reader(written).position_m[3, 0] == 23.0


def test_sidecar_rewritten_after_the_json_is_checked_by_digest(written):
    scene = _scene(written)
    _rewrite(written, lambda t, m: m.update(scene_xxh3_128="0" * 32))
    path = written / "rs2v" / sidecar.EXACT_SIDECAR
    os.utime(path, ns=(path.stat().st_atime_ns, scene.stat().st_mtime_ns + 1))
    assert sidecar.bind_exact_sidecar(written, scene.relative_to(written).as_posix())[0] is None
    _agrees_with_object_reader(written)


def test_missing_json_or_sidecar_binds_nothing(written):
    scene = _scene(written)
    relative = scene.relative_to(written).as_posix()
    assert sidecar.bind_exact_sidecar(written, "scene_raw/0-1.json") == (None, None)
    (written / "rs2v" / sidecar.EXACT_SIDECAR).unlink()
    assert sidecar.bind_exact_sidecar(written, relative) == (None, None)


def test_a_file_system_refusing_modification_times_still_writes_the_clip(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise PermissionError("utime not permitted here")

    monkeypatch.setattr(sidecar.os, "utime", refuse)
    folder = write_clip(_clip(), tmp_path)
    scene = _scene(folder)
    arrays, data = sidecar.bind_exact_sidecar(folder, scene.relative_to(folder).as_posix())
    assert arrays is not None  # bound by its digest then
    _agrees_with_object_reader(folder)


def test_a_stamped_sidecar_without_a_digest_is_not_bound(written):
    scene = _scene(written)
    _rewrite(written, lambda t, m: m.update(scene_xxh3_128="", scene_sha256=""))
    sidecar.stamp_exact_sidecar(written, scene.relative_to(written).as_posix())
    assert sidecar.bind_exact_sidecar(written, scene.relative_to(written).as_posix())[0] is None
    _agrees_with_object_reader(written)
