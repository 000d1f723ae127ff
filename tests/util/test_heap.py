"""util.heap: the objects alive at entry frozen while a job runs, handed back after; freed memory
kept for reuse inside a job (glibc), the adaptive trimming back after."""

from __future__ import annotations

import gc
import os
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
    """mallopt, malloc, free and madvise recorded; blocks are handed out one after the other,
    a 16-byte chunk header apart, from an address that is not huge-page aligned."""

    def __init__(self, refuse_after: int | None = None, refuse_advice: bool = False) -> None:
        self.calls: list[tuple[int, int]] = []
        self.advised: list[tuple[int, int, int]] = []
        self.live: set[int] = set()
        self.freed: list[int] = []
        self.mallocs: list[tuple[int, int | None]] = []  # (size, M_MMAP_MAX when it was asked)
        self._next = 0x7F0000000000 + 3 * 4096
        self._left = refuse_after
        self._refuse_advice = refuse_advice

    def mallopt(self, param: int, value: int) -> int:
        self.calls.append((param, value))
        return 1

    def mmap_max(self) -> int | None:
        values = [v for p, v in self.calls if p == heap._M_MMAP_MAX]
        return values[-1] if values else None

    def malloc(self, size: int) -> int | None:
        self.mallocs.append((size, self.mmap_max()))
        if self._left is not None:
            if self._left == 0:
                return None  # refused (NULL)
            self._left -= 1
        address, self._next = self._next, self._next + size + 16
        self.live.add(address)
        return address

    def free(self, address: int) -> None:
        self.live.remove(address)
        self.freed.append(address)

    def madvise(self, address: int, length: int, advice: int) -> int:
        self.advised.append((address, length, advice))
        return -1 if self._refuse_advice else 0


def test_kept_memory_tunes_once_for_nested_jobs_and_restores_after_errors_too(monkeypatch):
    fake = _FakeLibc()
    monkeypatch.setattr(heap, "_glibc", lambda: fake)
    mmap, trim, most = heap._M_MMAP_THRESHOLD, heap._M_TRIM_THRESHOLD, heap._M_MMAP_MAX
    with pytest.raises(RuntimeError), kept_memory():
        with kept_memory():
            pass
        # Tuned, then mapped blocks off for the one allocation of the advised range, then on again.
        assert fake.calls == [(mmap, 32 * 2**20), (trim, 2**30), (most, 0), (most, 65536)]  # the inner block changed nothing
        raise RuntimeError("a failed job")
    # glibc's adaptive ceiling again: blocks up to 32 MB from the heap, trimmed past 64 MB free.
    assert fake.calls[4:] == [(mmap, 32 * 2**20), (trim, 64 * 2**20)]
    assert heap._kept_depth == 0


def test_a_job_advises_huge_pages_over_one_heap_block_and_frees_it(monkeypatch):
    fake = _FakeLibc()
    monkeypatch.setattr(heap, "_glibc", lambda: fake)
    with kept_memory():
        assert not fake.live  # the block handed back to the allocator (which keeps it)
        with kept_memory():  # a nested job advises nothing more
            pass
    page = 2 * 2**20
    # One block, asked for while glibc maps no block on its own (so that the heap serves it: it is
    # larger than the mmap threshold), with room for the range's whole aligned pages.
    ((size, mapped_at_most),) = fake.mallocs
    assert mapped_at_most == 0 and size == heap.HUGE_HEAP_BYTES + page
    assert fake.mmap_max() == 65536  # glibc's default again
    ((block,),) = [fake.freed]
    ((address, length, advice),) = fake.advised
    assert advice == 14 and address % page == 0 and length == heap.HUGE_HEAP_BYTES
    # Strictly inside the block: its header (16 bytes before it) and the next chunk's (just past
    # its end) lie outside the advised pages, which the allocator thus never touched.
    assert block < address and address + length <= block + size
    assert heap._advised == (address, length)


def test_the_mmap_limit_is_put_back_as_the_environment_set_it(monkeypatch):
    monkeypatch.setenv("GLIBC_TUNABLES", "glibc.malloc.check=0:glibc.malloc.mmap_max=12")
    assert heap._mmap_max() == 12
    monkeypatch.delenv("GLIBC_TUNABLES")
    monkeypatch.setenv("MALLOC_MMAP_MAX_", "7")
    assert heap._mmap_max() == 7
    monkeypatch.setenv("MALLOC_MMAP_MAX_", "lots")
    assert heap._mmap_max() == 65536
    fake = _FakeLibc()
    monkeypatch.setattr(heap, "_glibc", lambda: fake)
    monkeypatch.setenv("MALLOC_MMAP_MAX_", "7")
    with kept_memory():
        pass
    assert fake.mmap_max() == 7


@pytest.mark.parametrize("refused", ["block", "advice"])
def test_a_refused_block_or_advice_leaves_the_job_as_it_was(monkeypatch, refused):
    fake = _FakeLibc(refuse_after=0 if refused == "block" else None, refuse_advice=refused == "advice")
    monkeypatch.setattr(heap, "_glibc", lambda: fake)
    heap.keep_memory_in_worker()  # a pool worker's initializer: tuned and advised for its life
    assert fake.calls[:2] == [(heap._M_MMAP_THRESHOLD, 32 * 2**20), (heap._M_TRIM_THRESHOLD, 2**30)]
    assert fake.mmap_max() == 65536 and not fake.live  # mapped blocks on again, nothing held
    assert len(fake.advised) == (refused == "advice") and heap._advised is None


def _huge_advised_bytes() -> int:
    """Bytes of this process's mappings advised for transparent huge pages (``hg`` in smaps' VmFlags)."""
    total = size = 0
    with open("/proc/self/smaps", encoding="ascii", errors="replace") as smaps:
        for line in smaps:
            if line.startswith("Size:"):
                size = int(line.split()[1]) * 1024
            elif line.startswith("VmFlags:") and "hg" in line.split()[1:]:
                total += size
    return total


@pytest.mark.skipif(heap._glibc() is None or not os.path.isdir("/sys/kernel/mm/transparent_hugepage"),
                    reason="glibc's heap on a Linux kernel with transparent huge pages")
def test_a_job_heap_is_advised_for_huge_pages_by_the_kernel():
    # What the kernel records (the advice, not whether it grants huge pages: that depends on the
    # system's setting and its free memory). The test runs in a process of its own, so that the
    # heap is the main thread's own and no earlier job has advised it.
    code = (
        f"import sys; sys.path[:0] = {sys.path!r}; from tests.util.test_heap import _huge_advised_bytes as h;"
        "from roadscene2vec.util.heap import kept_memory, HUGE_HEAP_BYTES as n\n"
        "before = h()\nwith kept_memory(): inside = h()\nprint(before, inside, n)"
    )
    before, inside, size = map(int, subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                                   check=True).stdout.split())
    assert inside - before >= size - 4 * 2**20


def _pages_in_memory(address: int, length: int) -> np.ndarray:
    """int ``[regions]``: 4 KB pages in memory (or swapped) in each 2 MB region of this process's
    range ``[address, address + length)`` (``/proc/self/pagemap``: bits 63 and 62 of each page's
    entry, readable without privileges)."""
    page = os.sysconf("SC_PAGE_SIZE")
    with open("/proc/self/pagemap", "rb") as pagemap:
        pagemap.seek(address // page * 8)
        entries = np.frombuffer(pagemap.read(length // page * 8), dtype=np.uint64)
    return np.count_nonzero((entries >> np.uint64(62)).reshape(-1, 2 * 2**20 // page), axis=1)


@pytest.mark.skipif(heap._glibc() is None or not os.path.exists("/proc/self/pagemap")
                    or os.sysconf("SC_PAGE_SIZE") != 4096, reason="glibc's heap on Linux with 4 KB pages")
def test_no_page_of_the_advised_range_is_touched_before_the_job_runs():
    # The kernel gives a huge page only to a 2 MB range of which no page is in memory: a block
    # header written inside the range (three blocks of 16 MB did that, 2 pages) costs that range
    # its huge page, and 512 faults of 4 KB instead of one. In a process of its own (a fresh
    # heap), the ranges wholly above the heap's top at entry (memory the process never had):
    # each untouched, or wholly in memory where the kernel's background collapse made it a
    # huge page already (it may, for a range next to pages in memory).
    code = (
        f"import sys; sys.path[:0] = {sys.path!r}; from tests.util.test_heap import _pages_in_memory as n\n"
        "import ctypes; from roadscene2vec.util import heap\n"
        "libc = ctypes.CDLL(None); libc.sbrk.restype = ctypes.c_void_p; libc.sbrk.argtypes = [ctypes.c_ssize_t]\n"
        "top = libc.sbrk(0)\n"
        "with heap.kept_memory():\n"
        "    address, length = heap._advised; skip = -(-max(top - address, 0) // 2**21)\n"
        "    print(length, *n(address, length)[skip:].tolist())"
    )
    length, *pages = map(int, subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                             check=True).stdout.split())
    assert length == heap.HUGE_HEAP_BYTES and len(pages) >= length // 2**21 - 2
    assert all(n in (0, 512) for n in pages), pages


@pytest.mark.skipif(heap._glibc() is None, reason="the allocator tuned is glibc's")
def test_the_next_job_in_the_process_reuses_the_advised_heap():
    # The advised range must not be trimmed when a job ends (glibc trims more than 64 MB free
    # at the top): a job after the first touches memory already faulted in.
    code = (
        "import resource, numpy as np; from roadscene2vec.util.heap import kept_memory\n"
        "def job():\n"
        "    with kept_memory():\n"
        "        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt\n"
        "        blocks = [np.ones(2**20, dtype=np.uint8) for _ in range(24)]\n"
        "        result = blocks.pop()  # what a job returns, freed after it ended\n"
        "        del blocks\n"
        "        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, result\n"
        "_, result = job()\ndel result\nprint(job()[0])"
    )
    faults = int(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert faults < 24 * 256 // 20  # of 6,144 pages of 4 KB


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
