"""A run's process settings (train.runtime.run_settings): what is set inside, and restored after."""

from __future__ import annotations

import pytest
import torch

from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.runtime import run_settings
from roadscene2vec.util import heap


def test_a_run_keeps_freed_memory_and_restores_threads_afterwards(monkeypatch):
    calls: list[tuple[int, int]] = []

    class FakeLibc:
        def mallopt(self, param: int, value: int) -> int:
            calls.append((param, value))
            return 1

        def malloc(self, size: int) -> None:
            return None  # refused: the heap is not grown for huge pages (util.heap tests that part)

    monkeypatch.setattr(heap, "_glibc", lambda: FakeLibc())
    config = load_train_config(None, ["training.num_threads=1"]).config
    threads = torch.get_num_threads()
    with pytest.raises(RuntimeError), run_settings(config):
        assert heap._kept_depth == 1  # the steps' freed tensors stay in the heap for the next step
        # (the mapped-block limit is switched off and on around the refused huge-page block)
        assert [c for c in calls if c[0] != heap._M_MMAP_MAX][-1] == (heap._M_TRIM_THRESHOLD, 2**30)
        assert torch.get_num_threads() == 1
        raise RuntimeError("a failed run")
    assert heap._kept_depth == 0
    assert calls[-1] == (heap._M_TRIM_THRESHOLD, 2 * heap.HEAP_BLOCK_LIMIT_BYTES)
    assert torch.get_num_threads() == threads
