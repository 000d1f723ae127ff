"""The per-process data cache of experiment workers: runs that load differently get their own data."""

from __future__ import annotations

from fixtures.train_synthetic import write_store
from roadscene2vec.experiment import execute
from roadscene2vec.train.config import load_train_config


def test_runs_with_another_frame_stride_do_not_reuse_cached_data(tmp_path):
    store = write_store(tmp_path / "store")
    source = {"kind": "store", "path": str(store)}
    every = load_train_config(None, []).config
    thinned = load_train_config(None, ["data.frame_stride=2"]).config
    try:
        full = execute._load(source, every)
        half = execute._load(source, thinned)
        assert half is not full
        assert sum(item.num_frames for item in half.items) < sum(item.num_frames for item in full.items)
        assert execute._load(source, thinned) is half  # the same settings hit the cache
    finally:
        execute.clear_cache()
