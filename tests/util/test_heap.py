"""util.heap.frozen_heap: the objects alive at entry frozen while a job runs, handed back after."""

from __future__ import annotations

import gc
import threading

import pytest

from roadscene2vec.util.heap import frozen_heap


def test_frozen_while_inside_and_handed_back_after_errors_too():
    before = gc.get_freeze_count()
    with frozen_heap():
        assert gc.get_freeze_count() > before
    assert gc.get_freeze_count() == before
    with pytest.raises(RuntimeError), frozen_heap():
        raise RuntimeError("a failed job")
    assert gc.get_freeze_count() == before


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
