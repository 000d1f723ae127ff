"""How part files are written: statistics on the frame numbers only (what queries filter on)."""

from __future__ import annotations

import pyarrow as pa
import pyarrow.parquet as pq

from fixtures.store_synthetic import synthetic_clips
from roadscene2vec.store import writer as store_writer
from roadscene2vec.store.writer import STATISTICS_COLUMNS
from roadscene2vec.util.atomic import file_sha256


def test_part_files_keep_statistics_of_the_frame_numbers_only(tmp_path, open_writer):
    clips = synthetic_clips(3, num_frames=4, num_cars=2)
    with open_writer(tmp_path / "s") as writer:
        writer.write(clips)
    for table in ("frames", "nodes", "edges", "clips"):
        meta = pq.ParquetFile(next((tmp_path / "s" / table).glob("part-*.parquet"))).metadata
        group = meta.row_group(0)
        with_stats = {group.column(i).path_in_schema for i in range(group.num_columns)
                      if group.column(i).is_stats_set and group.column(i).statistics.has_min_max}  # fmt: skip
        names = {group.column(i).path_in_schema for i in range(group.num_columns)}
        assert with_stats == set(STATISTICS_COLUMNS) & names, table
    path = next((tmp_path / "s" / "frames").glob("part-*.parquet"))
    group = pq.ParquetFile(path).metadata.row_group(0)
    index = [group.column(i) for i in range(group.num_columns) if group.column(i).path_in_schema == "frame_index"][0]
    numbers = pq.ParquetFile(path).read(columns=["frame_index"])["frame_index"].to_pylist()
    assert (index.statistics.min, index.statistics.max) == (min(numbers), max(numbers))


def test_part_files_encoded_in_memory_equal_those_written_to_disk(tmp_path, open_writer, monkeypatch):
    clips = synthetic_clips(3, num_frames=4, num_cars=2)
    with open_writer(tmp_path / "memory") as writer:
        memory = writer.write(clips)
    monkeypatch.setattr(store_writer, "IN_MEMORY_TABLE_BYTES", -1)  # every table through the file writer
    with open_writer(tmp_path / "disk") as writer:
        disk = writer.write(clips)
    assert memory.sha256 == disk.sha256  # the same bytes, hashed in memory or from the file
    for table, digest in memory.sha256.items():
        (path,) = (tmp_path / "memory" / table).glob("part-*.parquet")
        assert file_sha256(path) == digest, table
        (other,) = (tmp_path / "disk" / table).glob("part-*.parquet")
        assert path.read_bytes() == other.read_bytes(), table


def test_part_files_encode_wide_ints_as_deltas_and_strings_with_dictionaries(tmp_path, open_writer):
    clips = synthetic_clips(3, num_frames=4, num_cars=2)
    with open_writer(tmp_path / "s") as writer:
        writer.write(clips)
    for table in ("frames", "nodes", "edges", "clips"):
        path = next((tmp_path / "s" / table).glob("part-*.parquet"))
        schema = pq.read_schema(path)
        group = pq.ParquetFile(path).metadata.row_group(0)
        for i in range(group.num_columns):
            column = group.column(i)
            kind = schema.field(column.path_in_schema).type
            if pa.types.is_integer(kind):
                # int64 (frame numbers) as deltas; narrower ints (rows, indices) plain.
                delta = "DELTA_BINARY_PACKED" in column.encodings
                assert delta == (kind.bit_width == 64), (table, column.path_in_schema, column.encodings)
                assert column.dictionary_page_offset is None, (table, column.path_in_schema)
            elif pa.types.is_dictionary(kind) or pa.types.is_string(kind):
                assert column.has_dictionary_page, (table, column.path_in_schema)
            elif pa.types.is_floating(kind):
                assert not column.has_dictionary_page, (table, column.path_in_schema)
