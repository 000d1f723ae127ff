"""util.heap: the objects alive at entry frozen while a job runs, handed back after; freed memory
kept for reuse inside a job (glibc), the adaptive trimming back after."""

from __future__ import annotations

import gc
import resource
import subprocess
import sys
import threading

import numpy as np
import pytest

from roadscene2vec.util import heap
from roadscene2vec.util.heap import frozen_heap, job_heap, kept_memory


def test_frozen_while_inside_and_handed_back_after_errors_too():
    before = gc.get_freeze_count()
    with frozen_heap():
        assert gc.get_freeze_count() > before
    assert gc.get_freeze_count() == before
    with pytest.raises(RuntimeError), frozen_heap():
        raise RuntimeError("a failed job")
    assert gc.get_freeze_count() == before


def test_young_objects_collected_less_often_inside_and_thresholds_put_back():
    before = gc.get_threshold()
    gc.set_threshold(700, *before[1:])  # Python's default (the CLI package raises it when imported)
    try:
        with frozen_heap():
            assert gc.get_threshold() == (heap.JOB_GC_THRESHOLD, *before[1:])
            with frozen_heap():  # a nested job leaves the outer one's setting alone
                pass
            assert gc.get_threshold()[0] == heap.JOB_GC_THRESHOLD
        assert gc.get_threshold() == (700, *before[1:])
        gc.set_threshold(10 * heap.JOB_GC_THRESHOLD, *before[1:])  # never lowered
        with pytest.raises(RuntimeError), frozen_heap():
            assert gc.get_threshold()[0] == 10 * heap.JOB_GC_THRESHOLD
            raise RuntimeError("a failed job")
        assert gc.get_threshold()[0] == 10 * heap.JOB_GC_THRESHOLD
    finally:
        gc.set_threshold(*before)


def test_nested_and_concurrent_jobs_unfreeze_when_the_last_ends():
    inside, release = threading.Event(), threading.Event()
    before = gc.get_freeze_count()

    def other_job():
        with frozen_heap():
            inside.set()
            release.wait(10)

    with frozen_heap():
        with frozen_heap():
            pass
        assert gc.get_freeze_count() > before  # the inner block did not unfreeze the outer one's
        worker = threading.Thread(target=other_job)
        worker.start()
        assert inside.wait(10)
    assert gc.get_freeze_count() > before  # the other thread's job still runs
    release.set()
    worker.join(10)
    assert gc.get_freeze_count() == before


def test_garbage_cycles_made_inside_are_collected():
    class Node:
        pass

    with frozen_heap():
        a, b = Node(), Node()
        a.other, b.other = b, a
        del a, b
        assert gc.collect() >= 2  # objects made after the freeze are collected as usual


class _FakeLibc:
    def __init__(self) -> None:
        self.calls: list[tuple[int, int]] = []

    def mallopt(self, param: int, value: int) -> int:
        self.calls.append((param, value))
        return 1


def test_kept_memory_tunes_once_for_nested_jobs_and_restores_after_errors_too(monkeypatch):
    fake = _FakeLibc()
    monkeypatch.setattr(heap, "_glibc", lambda: fake)
    mmap, trim = heap._M_MMAP_THRESHOLD, heap._M_TRIM_THRESHOLD
    with pytest.raises(RuntimeError), kept_memory():
        with kept_memory():
            pass
        assert fake.calls == [(mmap, 32 * 2**20), (trim, 2**30)]  # the inner block changed nothing
        raise RuntimeError("a failed job")
    # glibc's adaptive ceiling again: blocks up to 32 MB from the heap, trimmed past 64 MB free.
    assert fake.calls[2:] == [(mmap, 32 * 2**20), (trim, 64 * 2**20)]
    assert heap._kept_depth == 0


def test_kept_memory_is_a_no_op_without_glibc(monkeypatch):
    monkeypatch.setattr(heap, "_glibc", lambda: None)
    with job_heap():
        assert heap._kept_depth == 1
    assert heap._kept_depth == 0


@pytest.mark.skipif(heap._glibc() is None, reason="the allocator tuned is glibc's")
def test_freed_blocks_are_reused_without_page_faults_inside_a_job():
    # A job's pattern: several megabyte temporaries alive at once, then all freed. By default
    # glibc trims the freed top of the heap, and the next round faults every page in again
    # (40,339 of 40,960 pages, measured outside a job).
    size, alive, rounds = 2**20, 8, 20

    def one_round() -> int:
        blocks = [np.ones(size, dtype=np.uint8) for _ in range(alive)]  # each written in full
        return sum(int(b[-1]) for b in blocks)

    with kept_memory():
        one_round()  # the heap grows once
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(rounds):
            one_round()
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    assert faults < rounds * alive * (size // 4096) // 20


def test_the_command_line_package_raises_the_threshold_and_the_library_does_not():
    code = "import gc, sys; import {} as m; print(gc.get_threshold()[0])"
    library, command = (subprocess.run([sys.executable, "-c", code.format(module)], capture_output=True, text=True,
                                       check=True).stdout for module in ("roadscene2vec.store", "roadscene2vec.cli.main"))
    assert int(library) == 700 and int(command) == heap.JOB_GC_THRESHOLD
