"""`BATCH_FIELDS` is all the batch reads: the other FrameColumns fields filled with garbage change nothing.

Re-extraction converts only those fields of the raw tables (the rest are placeholders), so a field
the batch or the rules read without being listed would silently be extracted from placeholders.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.columnar import BATCH_FIELDS, batch_from_columns, unread_components
from roadscene2vec.ingest.whole_part import EXTRACTION_FIELDS
from roadscene2vec.store.raw import part_columns, raw_columns, raw_tables
from roadscene2vec.types.columns import ARRAY_FIELDS, FrameColumns

#: Every preset: their rules between them read every field a rule reads.
CONFIGS = [load_extraction_config(preset=name) for name in ("default", "compat", "metres", "risk")]
EXTRACTORS = [GraphExtractor(config) for config in CONFIGS]


def _garbage(array: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """An array of ``array``'s shape and dtype holding values unrelated to it."""
    if array.dtype == object:
        return np.asarray([f"junk{rng.integers(1000)}" for _ in range(array.size)], dtype=object).reshape(array.shape)
    if array.dtype == bool:
        return rng.random(array.shape) < 0.5
    if array.dtype.kind == "f":
        return rng.normal(0.0, 1e3, array.shape).astype(array.dtype)
    info = np.iinfo(array.dtype)
    return rng.integers(info.min, info.max, array.shape, dtype=array.dtype, endpoint=True)


def _same(a, b, path: str) -> None:
    if dataclasses.is_dataclass(a):
        for field in dataclasses.fields(a):
            _same(getattr(a, field.name), getattr(b, field.name), f"{path}.{field.name}")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            _same(a[key], b[key], f"{path}[{key!r}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), path
    else:
        assert a == b, (path, a, b)


def _assert_same_outcome(columns: FrameColumns, spoiled: FrameColumns, config, extractor) -> None:
    """``spoiled`` gives ``columns``' batch and graphs (or the same error)."""
    expected, found = _outcome(columns, config, extractor), _outcome(spoiled, config, extractor)
    if isinstance(expected, str):
        assert found == expected
    else:
        assert not isinstance(found, str), found
        _same(expected[0], found[0], "batch")
        _same(expected[1], found[1], "graphs")


def _outcome(columns: FrameColumns, config, extractor):
    """(batch, graphs) of ``columns``, or the message of the ``SceneGraphError`` it raises."""
    try:
        batch = batch_from_columns(columns, config, clip_id="clip")
        return batch, extractor.extract_batch(batch)
    except SceneGraphError as exc:
        return str(exc)


def test_batch_fields_are_frame_columns_fields():
    assert BATCH_FIELDS <= set(ARRAY_FIELDS)
    assert EXTRACTION_FIELDS == BATCH_FIELDS | {"timestamp_s"}


@settings(max_examples=100, deadline=None)
@given(clip=strategies.clips(), seed=st.integers(0, 2**32 - 1))
def test_fields_outside_batch_fields_do_not_change_batch_or_graphs(clip, seed):
    columns = FrameColumns.from_frames(clip.frames)
    rng = np.random.default_rng(seed)
    junk = {name: _garbage(getattr(columns, name), rng) for name in ARRAY_FIELDS if name not in BATCH_FIELDS}
    spoiled = dataclasses.replace(columns, **junk)
    for config, extractor in zip(CONFIGS, EXTRACTORS, strict=True):
        _assert_same_outcome(columns, spoiled, config, extractor)


@settings(max_examples=40, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=3))
def test_pruned_part_columns_keep_the_fields_asked_for(clips):
    ids = [f"{k}_{clip.clip_id}" for k, clip in enumerate(clips)]
    tables = raw_tables([(cid, FrameColumns.from_frames(c.frames)) for cid, c in zip(ids, clips, strict=True)])
    wanted = raw_columns(EXTRACTION_FIELDS)
    pruned = {name: table.select(wanted[name]) for name, table in tables.items()}
    full, frames = part_columns(tables, ids)
    found, found_frames = part_columns(pruned, ids, fields=EXTRACTION_FIELDS)
    assert found_frames.tolist() == frames.tolist()
    for name in ARRAY_FIELDS:
        mine, theirs = getattr(found, name), getattr(full, name)
        assert mine.shape == theirs.shape and mine.dtype == theirs.dtype, name
        if name in EXTRACTION_FIELDS or name.endswith("_ptr"):
            assert np.array_equal(mine, theirs, equal_nan=mine.dtype.kind == "f"), name
        else:
            assert not mine.flags.writeable, name  # a placeholder, not the values


def test_raw_columns_of_every_field_are_the_tables_columns():
    tables = raw_tables([])
    for name, columns in raw_columns(ARRAY_FIELDS).items():
        # everything but a row's position in its frame, which the offsets do not need
        assert sorted(columns) == sorted(c for c in tables[name].column_names if c != "row"), name


@settings(max_examples=100, deadline=None)
@given(clip=strategies.clips(), seed=st.integers(0, 2**32 - 1))
def test_unread_components_do_not_change_batch_or_graphs(clip, seed):
    columns = FrameColumns.from_frames(clip.frames)
    rng = np.random.default_rng(seed)
    for config, extractor in zip(CONFIGS, EXTRACTORS, strict=True):
        junk = {}
        for name, components in unread_components(config).items():
            assert name in BATCH_FIELDS, name
            values = np.array(getattr(columns, name))
            values[:, list(components)] = _garbage(values[:, list(components)], rng)
            junk[name] = values
        _assert_same_outcome(columns, dataclasses.replace(columns, **junk), config, extractor)


@settings(max_examples=30, deadline=None)
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=3))
def test_unread_components_are_not_read_and_hold_placeholders(clips):
    ids = [f"{k}_{clip.clip_id}" for k, clip in enumerate(clips)]
    tables = raw_tables([(cid, FrameColumns.from_frames(c.frames)) for cid, c in zip(ids, clips, strict=True)])
    full, _ = part_columns(tables, ids)
    for config in CONFIGS:
        unread = unread_components(config)
        wanted = raw_columns(EXTRACTION_FIELDS, unread)
        assert "vz_mps" not in wanted["raw_actors"] and ("z_m" in wanted["raw_actors"]) == (config.rules == "compat")
        found, _ = part_columns({name: table.select(wanted[name]) for name, table in tables.items()}, ids,
                                fields=EXTRACTION_FIELDS, unread=unread)  # fmt: skip
        for name in EXTRACTION_FIELDS:
            mine, theirs = getattr(found, name), getattr(full, name)
            assert mine.shape == theirs.shape and mine.dtype == theirs.dtype, name
            skipped = list(unread.get(name, ()))
            if not skipped:
                assert np.array_equal(mine, theirs, equal_nan=mine.dtype.kind == "f"), name
                continue
            kept = [k for k in range(mine.shape[1]) if k not in skipped]
            assert np.array_equal(mine[:, kept], theirs[:, kept], equal_nan=mine.dtype.kind == "f"), name
            placeholder = np.nan if mine.dtype.kind == "f" else -1  # (signals: unknown)
            assert np.array_equal(mine[:, skipped], np.full((mine.shape[0], len(skipped)), placeholder, mine.dtype),
                                  equal_nan=mine.dtype.kind == "f"), name  # fmt: skip
