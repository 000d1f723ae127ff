"""Reading a group of clip folders with the whole-array checks once for all = reading them one by one."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures import original_strategies as strategies
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.limits import ReadLimits, check_columns, within_limits
from roadscene2vec.sources.original import write_clip
from roadscene2vec.sources.original.columnar import read_clip_columns, read_clips_columns
from roadscene2vec.types.columns import ARRAY_FIELDS, FrameColumns, concat_columns


def _same(a, b) -> None:
    assert (a.clip_id, a.frame_period_s, a.labels, a.metadata, a.ignored) == (
        b.clip_id, b.frame_period_s, b.labels, b.metadata, b.ignored)  # fmt: skip
    for name in ARRAY_FIELDS:
        x, y = getattr(a.columns, name), getattr(b.columns, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tolist() == y.tolist() if x.dtype == object else np.array_equal(x, y, equal_nan=x.dtype.kind == "f")


def _unique(clips):
    seen, out = set(), []
    for clip in clips:
        if clip.clip_id not in seen:
            seen.add(clip.clip_id)
            out.append(clip)
    return out


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=4))
def test_a_group_reads_as_its_folders_one_by_one(tmp_path, clips):
    root = tmp_path / "data"
    folders = [write_clip(clip, root, replace=True) for clip in _unique(clips)]
    one_by_one = [read_clip_columns(folder) for folder in folders]
    group = read_clips_columns(folders)
    if not all(_passes(clip.columns, ReadLimits(), folder) for clip, folder in zip(one_by_one, folders, strict=True)):
        assert group is None  # a clip check_columns refuses: the one-by-one path reports it
        return
    assert group is not None
    for clip, expected in zip(group, one_by_one, strict=True):
        _same(clip, expected)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=2))
def test_a_group_with_a_folder_out_of_the_common_case_is_left_to_the_one_by_one_path(tmp_path, clips):
    root = tmp_path / "data"
    folders = [write_clip(clip, root, replace=True) for clip in _unique(clips)]
    assert read_clips_columns([*folders, tmp_path / "missing"]) is None
    tight = ReadLimits(max_size_m=0.001)  # the strategy's bodies are 0.01 m or more: check_columns raises
    assert read_clips_columns(folders, tight) is None
    with pytest.raises(SourceFormatError):
        check_columns(read_clip_columns(folders[0]).columns, folders[0], tight)


def _limits(scale: float) -> ReadLimits:
    return ReadLimits(max_abs_coordinate_m=60 * scale, max_abs_speed_mps=20 * scale,
                      max_size_m=5 * scale, max_abs_angle_rad=3.5 * scale, max_abs_lane_index=3,
                      max_actors_per_frame=6, max_frames=4)  # fmt: skip


def _passes(columns: FrameColumns, limits: ReadLimits, where: Path) -> bool:
    try:
        check_columns(columns, where, limits)
    except SourceFormatError:
        return False
    return True


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clips=st.lists(strategies.clips(), min_size=1, max_size=4), scale=st.sampled_from([0.5, 1.0, 4.0, 1e9]))
def test_within_limits_is_every_clip_passing_check_columns(tmp_path, clips, scale):
    limits = _limits(scale)
    parts = [FrameColumns.from_frames(clip.frames) for clip in clips]
    expected = all(_passes(p, limits, tmp_path / "clip") for p in parts)
    assert within_limits(concat_columns(parts), [p.num_frames for p in parts], limits) == expected


@settings(max_examples=30, deadline=None)
@given(clip=strategies.clips())
def test_timestamps_may_restart_at_a_clip_boundary_but_not_inside_a_clip(clip):
    columns = FrameColumns.from_frames(clip.frames)
    both = concat_columns([columns, columns])  # the second clip's times start again from 0
    assert within_limits(both, [columns.num_frames] * 2) == within_limits(columns, [columns.num_frames])
    if columns.num_frames > 1:
        backwards = dataclasses.replace(columns, timestamp_s=columns.timestamp_s[::-1].copy())
        if (np.diff(backwards.timestamp_s) < 0).any():
            assert not within_limits(backwards, [columns.num_frames])
