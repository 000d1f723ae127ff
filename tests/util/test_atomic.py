"""Atomic writes never leave partial files behind."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.util import atomic


def test_write_json_replaces_whole_file(tmp_path):
    target = tmp_path / "sub" / "value.json"
    atomic.write_json(target, {"a": 1})
    atomic.write_json(target, {"a": 2, "b": [1, 2]})
    assert json.loads(target.read_text()) == {"a": 2, "b": [1, 2]}
    assert [p.name for p in target.parent.iterdir()] == ["value.json"]


def test_write_json_refuses_nan_and_keeps_old_content(tmp_path):
    target = tmp_path / "value.json"
    atomic.write_json(target, {"a": 1})
    with pytest.raises(ValueError):
        atomic.write_json(target, {"a": float("nan")})
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["value.json"]


def test_atomic_path_removes_temporary_on_error(tmp_path):
    target = tmp_path / "table.parquet"
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            assert tmp.suffix == ".parquet"
            tmp.write_bytes(b"half")
            raise RuntimeError("writer crashed")
    assert list(tmp_path.iterdir()) == []


def test_atomic_dir_appears_whole_or_not_at_all(tmp_path):
    final = tmp_path / "7_clip"
    with pytest.raises(KeyboardInterrupt):
        with atomic.atomic_dir(final) as tmp:
            (tmp / "a.txt").write_text("x")
            raise KeyboardInterrupt
    assert not final.exists() and list(tmp_path.iterdir()) == []
    with atomic.atomic_dir(final) as tmp:
        (tmp / "a.txt").write_text("x")
    assert (final / "a.txt").read_text() == "x"
    with pytest.raises(FileExistsError):
        with atomic.atomic_dir(final):
            pass
    with atomic.atomic_dir(final, replace=True) as tmp:
        (tmp / "b.txt").write_text("y")
    assert sorted(p.name for p in final.iterdir()) == ["b.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["7_clip"]


def test_remove_stale_temporaries(tmp_path):
    stale_dir = tmp_path / f".3_clip{atomic.TMP_MARKER}abc"
    stale_dir.mkdir()
    stale_file = tmp_path / f".label.txt{atomic.TMP_MARKER}xyz"
    stale_file.write_text("half")
    keep = tmp_path / "3_clip"
    keep.mkdir()
    removed = atomic.remove_stale_temporaries(tmp_path)
    assert sorted(p.name for p in removed) == sorted([stale_dir.name, stale_file.name])
    assert [p.name for p in tmp_path.iterdir()] == ["3_clip"]
    assert atomic.is_temporary(stale_dir) and not atomic.is_temporary(keep)


def test_outputs_get_the_modes_open_and_mkdir_would_give(tmp_path):
    # mkstemp/mkdtemp create private entries; outputs must follow the umask like any other file.
    import os
    import stat

    from roadscene2vec.util.atomic import DIR_MODE, FILE_MODE, atomic_dir, atomic_path, write_text

    mask = os.umask(0)
    os.umask(mask)
    assert FILE_MODE == 0o666 & ~mask and DIR_MODE == 0o777 & ~mask
    write_text(tmp_path / "a.txt", "x")
    with atomic_path(tmp_path / "b.bin") as tmp:
        tmp.write_bytes(b"y")
    with atomic_dir(tmp_path / "clip") as folder:
        (folder / "f").write_text("z")
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == FILE_MODE
    assert stat.S_IMODE((tmp_path / "b.bin").stat().st_mode) == FILE_MODE
    assert stat.S_IMODE((tmp_path / "clip").stat().st_mode) == DIR_MODE


_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4),
    max_leaves=25,
)  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(value=_JSON, indent=st.sampled_from([None, 0, 1, 2, 4]))
def test_json_bytes_are_json_dumps_bytes(value, indent):
    # The indented form is compact JSON indented by msgspec: the very bytes json.dumps writes.
    assert (
        atomic.json_bytes(value, indent=indent)
        == (json.dumps(value, indent=indent, allow_nan=False) + "\n").encode()
    )


@pytest.mark.parametrize("indent", [None, 2])
def test_json_bytes_refuse_infinity(indent):
    with pytest.raises(ValueError):
        atomic.json_bytes({"a": [1.0, float("inf")]}, indent=indent)
