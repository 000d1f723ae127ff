"""Stores of another schema version are refused with a SchemaVersionError saying what to do."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

from fixtures.store_synthetic import synthetic_clips
from roadscene2vec.errors import SchemaVersionError, SourceFormatError
from roadscene2vec.store import SCHEMA_VERSION, SceneGraphStore


@pytest.fixture
def store_root(tmp_path, open_writer):
    with open_writer(tmp_path / "s") as writer:
        writer.write(synthetic_clips(2, num_frames=2, num_cars=1))
    return tmp_path / "s"


def _set_version(root, version):
    path = root / "manifest.json"
    data = json.loads(path.read_text())
    data["schema_version"] = version
    path.write_text(json.dumps(data))


def test_future_version_says_upgrade(store_root, open_writer):
    _set_version(store_root, SCHEMA_VERSION + 1)
    with pytest.raises(SchemaVersionError, match="newer release.*upgrade roadscene2vec"):
        SceneGraphStore(store_root)
    with pytest.raises(SchemaVersionError):
        open_writer(store_root)  # appending is refused too


def test_stale_version_says_re_extract(store_root):
    _set_version(store_root, 0)
    with pytest.raises(SchemaVersionError, match=r"older release.*rs2v extract --input"):
        SceneGraphStore(store_root)


def test_part_file_of_another_version_is_refused(store_root):
    path = store_root / "nodes" / "part-000001.parquet"
    table = pq.read_table(path)
    pq.write_table(table.replace_schema_metadata({b"roadscene2vec.schema_version": b"99"}), path)
    store = SceneGraphStore(store_root)
    with pytest.raises(SchemaVersionError, match="99"):
        store.clip(store.clip_ids[0])


def test_not_a_store(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a scene-graph store"):
        SceneGraphStore(tmp_path)
    (tmp_path / "manifest.json").write_text('{"format": "something-else"}')
    with pytest.raises(SourceFormatError, match="format"):
        SceneGraphStore(tmp_path)
