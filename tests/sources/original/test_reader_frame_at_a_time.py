"""The one-frame-at-a-time decoding of a clip's .json: same frames and same errors as decoding it whole."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures import original_builders as builders
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original import _json, read_clip
from roadscene2vec.sources.original import reader as reader_module
from roadscene2vec.sources.original.legacy import frames_of_file
from roadscene2vec.sources.original.reader import _JsonFrames

SCENE = "scene_raw/1000-1002.json"


def outcome(folder: Path, *, whole: bool, monkeypatch: pytest.MonkeyPatch):
    """``read_clip``'s clip, or its error's type, message, file, frame and key."""
    with monkeypatch.context() as patch:
        patch.setattr(reader_module, "STREAM_MIN_BYTES", 0)  # the fixture clips are small
        if whole:
            patch.setattr(_JsonFrames, "scan", staticmethod(lambda path: None))
        try:
            return read_clip(folder)
        except SourceFormatError as exc:
            return type(exc), str(exc), exc.path, exc.frame, exc.key


def test_good_clip_is_read_lazily_and_equals_the_whole_file(tmp_path, monkeypatch):
    folder = builders.write_newer_clip(tmp_path)
    path = folder / SCENE
    lazy = _JsonFrames.scan(path)
    assert lazy is not None
    whole = frames_of_file(path)
    assert sorted(lazy) == sorted(whole)
    for number in whole:
        assert _json.plain(lazy[number][0]) == _json.plain(whole[number][0])
        assert lazy[number][1] == whole[number][1]
    assert outcome(folder, whole=False, monkeypatch=monkeypatch) == outcome(folder, whole=True, monkeypatch=monkeypatch)


def test_frames_are_decoded_one_at_a_time(tmp_path, monkeypatch):
    folder = builders.write_newer_clip(tmp_path)
    live: list[int] = []
    original = reader_module.decode_frame

    def counting(where, number, value, stamp):
        live.append(number)
        return original(where, number, value, stamp)

    monkeypatch.setattr(reader_module, "decode_frame", counting)
    monkeypatch.setattr(reader_module, "STREAM_MIN_BYTES", 0)
    calls = []
    getitem = _JsonFrames.__getitem__
    monkeypatch.setattr(_JsonFrames, "__getitem__", lambda self, n: calls.append(n) or getitem(self, n))
    read_clip(folder)
    assert calls == sorted(calls) == live  # each frame parsed right before it is converted


def _text(folder: Path) -> str:
    return (folder / SCENE).read_text()


EDITS = {
    "trailing comma": lambda t: t[: t.rindex("}")] + ",}",
    "missing colon": lambda t: t.replace('"1000":', '"1000"', 1),
    "missing comma": lambda t: t.replace(', "1001"', ' "1001"', 1),
    "extra data": lambda t: t + " {}",
    "extra brace": lambda t: t + "}",
    "duplicate frame": lambda t: t[:-1] + ', "1000": {}}',
    "frame written twice": lambda t: t[:-1] + ', "01000": {}}',
    "non-canonical key": lambda t: t.replace('"1001"', '"1001\\n"', 1),
    "arabic digits": lambda t: t.replace('"1001"', '"\\u0661\\u0660\\u0660\\u0661"', 1),
    "empty object": lambda t: "{}",
    "list at the top": lambda t: "[" + t + "]",
    "bom": lambda t: "\ufeff" + t,
    "truncated": lambda t: t[: len(t) // 2],
    "frame not an object": lambda t: t[:-1] + ', "2000": [1, 2]}',
    "control character in a key": lambda t: t.replace('"1001"', '"10\x0101"', 1),
    "unterminated key": lambda t: t[:-1] + ', "20',
    "huge integer": lambda t: t[:-1] + ', "2000": ' + "9" * 5000 + "}",
    "deep nesting": lambda t: t[:-1] + ', "2000": ' + "[" * 100_000 + "]" * 100_000 + "}",
    "whitespace everywhere": lambda t: " \n\t" + t.replace(":", " \r:\n ").replace(",", "\t,\n") + "\n ",
    "nan": lambda t: t.replace('"velocity_abs": 0', '"velocity_abs": NaN', 1),
}


@pytest.mark.parametrize("name", sorted(EDITS))
def test_edited_files_give_the_whole_file_error(name, tmp_path, monkeypatch):
    folder = builders.write_newer_clip(tmp_path)
    (folder / SCENE).write_text(EDITS[name](_text(folder)), encoding="utf-8")
    assert outcome(folder, whole=False, monkeypatch=monkeypatch) == outcome(folder, whole=True, monkeypatch=monkeypatch)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 10**6), insert=st.sampled_from(["", " ", ",", ":", "{", "}", '"', "]", "\\", "0", "\n"]),
       drop=st.integers(0, 3))
def test_random_splices_give_the_whole_file_outcome(cut, insert, drop, tmp_path_factory, monkeypatch):
    folder = builders.write_newer_clip(tmp_path_factory.mktemp("clip"))
    text = _text(folder)
    at = cut % (len(text) + 1)
    (folder / SCENE).write_text(text[:at] + insert + text[at + drop:], encoding="utf-8")
    assert outcome(folder, whole=False, monkeypatch=monkeypatch) == outcome(folder, whole=True, monkeypatch=monkeypatch)


def test_a_frame_dict_is_not_kept_between_frames(tmp_path):
    folder = builders.write_newer_clip(tmp_path)
    lazy = _JsonFrames.scan(folder / SCENE)
    assert lazy is not None
    first, second = lazy[1000][0], lazy[1000][0]
    assert first == second and first is not second  # decoded afresh on each lookup, never cached
    assert json.loads(_text(folder))["1000"] == _json.plain(first)


def test_small_files_are_decoded_whole(tmp_path, monkeypatch):
    folder = builders.write_newer_clip(tmp_path)
    monkeypatch.setattr(_JsonFrames, "scan", staticmethod(lambda path: pytest.fail("scanned a small file")))
    read_clip(folder)
