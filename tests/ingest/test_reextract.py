"""``rs2v extract --from-store``: re-extraction from the raw-frames tables equals extraction from JSON."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml
from typer.testing import CliRunner

from fixtures import original_builders as builders
from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.cli.main import app
from roadscene2vec.sources import write_clip
from roadscene2vec.store import SceneGraphStore

runner = CliRunner()
_SAME = {"clips": ["clip_id", "num_frames", "risk_mean", "risky", "collision", "source_path", "metadata_json"],
         "frames": None, "nodes": None, "edges": None}  # fmt: skip


def _extract(*args: object) -> None:
    result = runner.invoke(app, ["extract", *map(str, args)], catch_exceptions=False)
    assert result.exit_code == 0, result.output


@pytest.fixture
def dataset(tmp_path) -> Path:
    root = tmp_path / "data"
    for i in range(5):
        write_clip(synthetic_scene_clip(i, num_frames=7, num_cars=4), root)
    builders.write_newer_clip(root, "40_lanechange")  # original records (no rs2v), trucks, bikes, signs
    return root


def _table(store: Path, name: str, columns) -> list[dict]:
    table = pq.read_table(sorted((store / name).glob("part-*.parquet")), columns=columns)
    return [{k: repr(v) if isinstance(v, float) else v for k, v in row.items()} for row in table.to_pylist()]  # NaN == NaN


@pytest.mark.parametrize("target", ["default", "compat", {"units": "metres"}, {"frames_limit": 3}])
def test_reextraction_equals_extraction_from_json_edge_for_edge(tmp_path, dataset, target):
    if isinstance(target, dict):
        config = tmp_path / "other.yaml"
        config.write_text(yaml.safe_dump(target))
        flags = ["--config", config]
    else:
        flags = ["--rules", target]
    first = tmp_path / "first"
    _extract("--input", dataset, "--output", first, "--chunk-clips", 4)
    again = tmp_path / "again"
    _extract("--from-store", first, "--output", again, *flags)
    direct = tmp_path / "direct"
    _extract("--input", dataset, "--output", direct, *flags)
    for name, columns in _SAME.items():
        assert _table(again, name, columns) == _table(direct, name, columns), name
    store = SceneGraphStore.open(again)
    assert store.extraction.sha256 == SceneGraphStore.open(direct).extraction.sha256
    for clip_id in store.clip_ids:
        assert store.graphs(clip_id).edge_index.tolist() == SceneGraphStore.open(direct).graphs(clip_id).edge_index.tolist()


def test_reextracted_store_can_be_reextracted_and_resumes(tmp_path, dataset):
    first, second, third = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    _extract("--input", dataset, "--output", first)
    _extract("--from-store", first, "--output", second, "--rules", "compat")
    _extract("--from-store", second, "--output", third)
    _extract("--from-store", second, "--output", third)  # resumed: nothing to do
    assert _table(third, "edges", None) == _table(first, "edges", None)


def test_from_store_needs_raw_tables_and_exactly_one_source(tmp_path, dataset):
    result = runner.invoke(app, ["extract", "--output", str(tmp_path / "x")])
    assert result.exit_code == 2 and "exactly one of --input" in result.output
    first = tmp_path / "a"
    _extract("--input", dataset, "--output", first)
    for path in (first / "raw_actors").glob("*.parquet"):
        path.unlink()
    result = runner.invoke(app, ["extract", "--from-store", str(first), "--output", str(tmp_path / "b")])
    assert result.exit_code != 0


def _raw_rows(store: Path) -> dict[str, list[dict]]:
    from roadscene2vec.store.raw import RAW_TABLES

    return {name: _table(store, name, None) for name in RAW_TABLES}


def test_whole_parts_copy_their_raw_tables_and_partial_ones_convert_them(tmp_path, dataset, monkeypatch):
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import ExtractionOutcome, ExtractOptions, reextract
    from roadscene2vec.store.records import SkipRecord

    first, out = tmp_path / "a", tmp_path / "b"
    _extract("--input", dataset, "--output", first, "--chunk-clips", 4)
    dropped = SceneGraphStore.open(first).manifest.parts[0].clip_ids[1]
    real = reextract._extract

    def failing(clip, path, config, options):  # one clip of the first part fails: that part is converted
        return ExtractionOutcome(path, skip=SkipRecord(clip.clip_id, path, "x")) if clip.clip_id == dropped else real(
            clip, path, config, options)

    monkeypatch.setattr(reextract, "_extract", failing)
    # A part is extracted in one pass unless that fails; fail both one-pass paths (the whole part
    # from its raw tables, the part's clips together) so the clip-by-clip path runs.
    monkeypatch.setattr(reextract, "extract_whole_part", lambda *args, **kwargs: None)
    monkeypatch.setattr(reextract, "extract_columnar_many", lambda *args, **kwargs: None)
    report = reextract.reextract_store(first, out, load_extraction_config(), ExtractOptions(on_error="skip"))
    assert report.written == 5 and [s.clip_id for s in report.skipped] == [dropped]
    kept = {name: [r for r in rows if r["clip_id"] != dropped] for name, rows in _raw_rows(first).items()}
    assert _raw_rows(out) == kept
    copied, source = (sorted((s / "raw_actors").glob("part-*.parquet"))[-1] for s in (out, first))
    assert copied.read_bytes() == source.read_bytes()  # the second part, whole: copied as it is
    assert all(p.raw for p in SceneGraphStore.open(out).manifest.parts)
    assert _table(out, "edges", None) == [r for r in _table(first, "edges", None) if r["clip_id"] != dropped]


def test_ingest_and_reextraction_do_not_import_pandas(tmp_path):
    # pyarrow's pa.array imports pandas on first use (~0.4 s, more than re-extracting 100 clips takes).
    import subprocess
    import sys

    code = ("import sys\nfrom pathlib import Path\n"
            "from fixtures.store_synthetic import synthetic_scene_clip\n"
            "from roadscene2vec.sources import write_clip\n"
            "from roadscene2vec.extract import load_extraction_config\n"
            "from roadscene2vec.ingest import ExtractOptions, extract_dataset\n"
            "from roadscene2vec.ingest.reextract import reextract_store\n"
            "root = Path(sys.argv[1])\n"
            "for i in range(3):\n    write_clip(synthetic_scene_clip(i, num_frames=5, num_cars=3), root / 'data')\n"
            "extract_dataset(root / 'data', root / 'a', load_extraction_config())\n"
            "report = reextract_store(root / 'a', root / 'b', load_extraction_config(preset='metres'))\n"
            "print(report.written, 'pandas' in sys.modules)\n")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, check=True,
                          cwd=str(Path(__file__).parents[1]))  # fmt: skip
    assert done.stdout.strip() == "3 False"


@pytest.mark.parametrize("links", [True, False])
def test_whole_parts_share_their_raw_files_with_the_source(tmp_path, dataset, monkeypatch, links):
    """A whole part's raw tables are hard links of the source's (copies where links fail), with the
    source manifest's digests; the new store stays whole and verified when the source is deleted."""
    import os
    import shutil

    from roadscene2vec.store import writer as store_writer

    first, out = tmp_path / "a", tmp_path / "b"
    _extract("--input", dataset, "--output", first)
    if not links:
        def no_link(*args, **kwargs):
            raise OSError(18, "Invalid cross-device link")

        monkeypatch.setattr(store_writer.os, "link", no_link)
    _extract("--from-store", first, "--output", out, "--preset", "metres")
    source, new = SceneGraphStore.open(first), SceneGraphStore.open(out)
    for a, b in zip(source.manifest.parts, new.manifest.parts, strict=True):
        for table in ("raw_frames", "raw_actors", "raw_lights", "raw_signs", "raw_waypoints"):
            shared, own = first / table / f"part-{a.part:06d}.parquet", out / table / f"part-{b.part:06d}.parquet"
            assert os.path.samefile(shared, own) == links, table
            assert own.read_bytes() == shared.read_bytes()
            assert b.sha256[table] == a.sha256[table]
    shutil.rmtree(first)  # the new store owns its links
    again = SceneGraphStore.open(out)
    assert again.verify() == []
    assert again.graphs(again.clip_ids[0]).num_frames > 0


def _part_files(store: Path, table: str) -> list[Path]:
    return sorted((store / table).glob("part-*.parquet"))


_RELATIONS_ONLY = {"proximity": [{"relation": "Near_Collision", "max_distance": 5}, {"relation": "Super_Near", "max_distance": 8},
                                 {"relation": "Very_Near", "max_distance": 12}, {"relation": "Near", "max_distance": 20},
                                 {"relation": "Visible", "max_distance": 30}]}  # fmt: skip


@pytest.mark.parametrize("target", [_RELATIONS_ONLY, {"frames_limit": 3}, {"actor_kinds": {"car": "truck", "truck": "truck"}}])
def test_graph_tables_that_come_out_the_same_are_links_of_the_sources_files(tmp_path, dataset, target):
    """A table is a link of the source part's file exactly when its content is the source's, bit
    for bit; either way the store equals the one extracted from the clip folders with that config."""
    import os

    from roadscene2vec.store.arrow_arrays import identical_tables

    config = tmp_path / "other.yaml"
    config.write_text(yaml.safe_dump(target))
    first, again, direct = tmp_path / "first", tmp_path / "again", tmp_path / "direct"
    _extract("--input", dataset, "--output", first, "--chunk-clips", 4)
    _extract("--from-store", first, "--output", again, "--config", config)
    _extract("--input", dataset, "--output", direct, "--config", config)
    shared = set()
    for table in ("clips", "frames", "nodes", "edges"):
        for source, own in zip(_part_files(first, table), _part_files(again, table), strict=True):
            same = identical_tables(pq.read_table(source), pq.read_table(own))
            assert os.path.samefile(source, own) == same, (table, source.name)
            if same:
                shared.add(table)
    # Distance bins change the edges (and the frames' edge counts) only; fewer frames change
    # every table; other node kinds change the nodes (the edges of a part may stay: kinds of one
    # group relate alike).
    if target is _RELATIONS_ONLY:
        assert shared == {"clips", "nodes"}
    elif "frames_limit" in target:
        assert shared == set()
    else:
        assert "clips" in shared and "nodes" not in shared
    for name, columns in _SAME.items():
        assert _table(again, name, columns) == _table(direct, name, columns), name
    new = SceneGraphStore.open(again)
    assert new.verify() == []
    for a, b in zip(SceneGraphStore.open(first).manifest.parts, new.manifest.parts, strict=True):
        assert all(b.sha256[t] == a.sha256[t] for t in shared)  # the source's digests, as for raw tables


def test_a_source_file_of_another_schema_version_is_not_linked(tmp_path, dataset, monkeypatch):
    import os

    from roadscene2vec.ingest import reextract

    first, again = tmp_path / "first", tmp_path / "again"
    _extract("--input", dataset, "--output", first)
    monkeypatch.setattr(reextract, "SCHEMA_VERSION", reextract.SCHEMA_VERSION + 1)  # the source: an older version
    config = tmp_path / "other.yaml"
    config.write_text(yaml.safe_dump(_RELATIONS_ONLY))
    _extract("--from-store", first, "--output", again, "--config", config)
    for table in ("clips", "nodes"):
        assert not any(os.path.samefile(a, b) for a, b in zip(_part_files(first, table), _part_files(again, table), strict=True))


def test_the_writer_links_only_graph_tables_it_is_given(tmp_path, dataset):
    from roadscene2vec.errors import ValidationError
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.whole_part import extract_whole_part
    from roadscene2vec.ingest.work import graph_extractor
    from roadscene2vec.store.manifest import ExtractionInfo
    from roadscene2vec.store.writer import StoreWriter

    first = tmp_path / "first"
    _extract("--input", dataset, "--output", first)
    source = SceneGraphStore.open(first).manifest
    part = source.parts[0]
    config = load_extraction_config()
    prepared = extract_whole_part(first, part.part, list(part.clip_ids), config, graph_extractor(config))
    assert prepared is not None
    with StoreWriter.open(tmp_path / "out", extraction=ExtractionInfo.from_config(config), feature_spec=source.feature_spec) as writer:
        nodes = first / "nodes" / f"part-{part.part:06d}.parquet"
        with pytest.raises(ValidationError, match="graph_files: expected graph tables"):
            writer.write(prepared, graph_files={"raw_actors": (nodes, part.sha256["nodes"])})
        assert not writer.manifest.parts  # nothing committed
        record = writer.write(prepared, graph_files={"nodes": (nodes, "a digest")})
    assert record is not None and record.sha256["nodes"] == "a digest"  # recorded as given, not read again
    assert (tmp_path / "out" / "nodes" / f"part-{record.part:06d}.parquet").samefile(nodes)


def test_the_report_counts_the_tables_taken_from_the_source(tmp_path, dataset):
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.reextract import reextract_store

    first = tmp_path / "first"
    _extract("--input", dataset, "--output", first, "--chunk-clips", 4)
    config = tmp_path / "other.yaml"
    config.write_text(yaml.safe_dump(_RELATIONS_ONLY))
    report = reextract_store(first, tmp_path / "again", load_extraction_config(config))
    parts = len(SceneGraphStore.open(first).manifest.parts)
    assert parts == 2 and report.unchanged_tables == {"clips": parts, "nodes": parts}
    # The original's rules make other nodes (its three relative lanes); the clips stay.
    assert reextract_store(first, tmp_path / "other", load_extraction_config(preset="compat")).unchanged_tables == {"clips": parts}
