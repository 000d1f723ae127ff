"""Long jobs with the process's heap arranged for them: older objects left out of the cyclic
garbage collector's walks, and freed memory kept for reuse instead of handed back at once.

**Frozen objects.** A full collection walks every tracked object. In a process that has just
imported numpy, pyarrow, pydantic and this package, that is about 45,000 objects, none of them
garbage: one full collection during the ingest of 100 clips took 27-36 ms of 0.4 s
(2026-12-25). Inside :func:`frozen_heap` the objects alive when it started are frozen
(``gc.freeze``): collections still run, over what the job allocates, and nothing is lost; the
frozen objects are handed back (``gc.unfreeze``) when the outermost job ends, so a cycle that
became garbage meanwhile is collected then. The block also raises the collector's first
threshold to at least :data:`JOB_GC_THRESHOLD` allocations (Python's default is 700) and puts
the thresholds back at its end: a first ingest makes many young objects and little cyclic
garbage (100 highway clips: 0.336 s with the default threshold, 0.303 s with this one, medians
of 8 fresh processes alternated, 2026-12-25; the re-extraction, which makes few objects,
unchanged). The command line runs with that threshold throughout (:mod:`roadscene2vec.cli`).

**Kept memory.** Extraction makes many numpy temporaries of about a megabyte (one value per
entity slot of 10,000 frames). glibc's allocator gives such blocks back to the kernel when
they are freed (``munmap``, or trimming the top of the heap), so the next temporary of that size
page-faults its memory in again, zero-filled. The re-extraction of 100 highway clips (2026-12-25)
run after a first ingest in the same process: 10,000-12,000 page faults, 2,000 with the memory
kept; in a process of its own (as ``rs2v extract --from-store``): 23,400 against 14,600, the
rest being first touches. Each costs about 2.3 us on the project's VM. Inside :func:`kept_memory` blocks up
to :data:`HEAP_BLOCK_LIMIT_BYTES` come from the heap and the heap is not trimmed; when the
outermost job ends, the heap trims again as glibc's adaptive rule does at its ceiling (trim
threshold twice the mmap threshold): the next free that leaves more than 64 MB unused at the
top hands it back. (``malloc_trim`` at the end would hand it back at once, but took 10 ms, and
the next job faulted all of it in again.) Only the glibc allocator is tuned (Linux); elsewhere
the block changes nothing. :func:`job_heap` is both. A training run keeps memory too
(``train.runtime.run_settings``): each step frees and allocates again tensors of megabytes.

**Huge pages.** Memory a job touches for the first time still faults in page by page: the
re-extraction of 100 highway clips in a process of its own faulted 9,900 pages of 4 KB, about
a quarter of its time (84-106 ms cold against 60-80 ms for the same job run again in the
process, 2026-12-25). On entry, :func:`kept_memory` therefore grows the heap by
:data:`HUGE_HEAP_BYTES` without touching it, asks the kernel for transparent huge pages over
that range (``madvise(MADV_HUGEPAGE)``; most systems give them only on request) and hands it to
the allocator, which keeps it: the job's first touches then fault in 2 MB at a time. Measured
(medians of fresh processes alternated with the code before, one core, 2026-12-25): that
re-extraction 94 → 80 ms (9,700 → 1,500 faults, 12 pairs), the first ingest of the same
clips 277 → 241 ms (18,600 → 7,900 faults, 10 pairs); the re-extraction of 1043 clips
(0.7-0.9 s, nine parts that reuse the first one's memory) no different beyond the noise (faster
in 11 of 26 pairs). On this project's VM a huge page is sometimes slow to come (the
first ingest's kernel time then rises instead of falling), so single runs spread more.
The range is one heap block since the 7c4eee0 session: a block header inside it had cost a 2 MB
range its huge page (the re-extraction's faults 1,650 → 580, its median 71.3 → 68.8 ms in 20
alternated pairs; the first ingest's faults 7,600 → 6,200, its time no different beyond the noise).
Where the kernel gives no huge pages (``never``), or gives them anyway (``always``), the
advice changes nothing; where it is short of free 2 MB blocks it may compact memory at the
fault or fall back to small pages (its ``defrag`` setting). At most the range itself is held
as huge pages that the job touched in part.
"""

from __future__ import annotations

import ctypes
import gc
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache

__all__ = ["HEAP_BLOCK_LIMIT_BYTES", "HUGE_HEAP_BYTES", "JOB_GC_THRESHOLD", "frozen_heap", "job_heap", "keep_memory_in_worker", "kept_memory"]

_lock = threading.Lock()
_depth = 0
_thresholds: tuple[int, ...] | None = None  # the collector's thresholds before the outermost job
_kept_depth = 0
#: The range the latest job advised for huge pages, ``(address, bytes)`` (``None``: none or refused).
_advised: tuple[int, int] | None = None

#: Least first-generation threshold of the collector inside :func:`frozen_heap` and in a
#: command's process (allocations between collections of the young objects).
JOB_GC_THRESHOLD = 50_000

#: Blocks up to this size [bytes] come from the heap inside :func:`kept_memory` (larger ones are
#: mapped on their own): glibc's largest adaptive mmap threshold on 64-bit systems.
HEAP_BLOCK_LIMIT_BYTES = 32 * 2**20
#: Free memory at the top of the heap kept inside :func:`kept_memory` before it is trimmed [bytes].
_KEPT_BYTES = 2**30
#: Heap grown and advised for transparent huge pages when a job starts [bytes]. A part of 128
#: highway clips peaks at about 35 MB of numpy arrays. Larger ranges do not stay: when a job
#: ends, more than 64 MB free at the top is trimmed, and the next job in the process faulted
#: the range in again (with 64 or 128 MB, 700-960 faults a job after the first, against 6-13).
HUGE_HEAP_BYTES = 48 * 2**20
#: The size of a transparent huge page on x86-64 and most arm64 kernels [bytes]: advice is given
#: on whole, aligned pages of this size.
_HUGE_PAGE_BYTES = 2 * 2**20
# mallopt(3) parameter numbers (malloc.h); madvise(2)'s MADV_HUGEPAGE (linux/mman.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD, _M_MMAP_MAX = -1, -3, -4
_DEFAULT_MMAP_MAX = 65536  # glibc's DEFAULT_MMAP_MAX
_MADV_HUGEPAGE = 14


@contextmanager
def frozen_heap() -> Iterator[None]:
    """Freeze the objects alive now and collect young objects less often for the duration of
    the block (nested and concurrent blocks: the first to enter tunes, the last to leave restores)."""
    global _depth, _thresholds
    with _lock:
        if _depth == 0:
            gc.freeze()
            _thresholds = gc.get_threshold()
            gc.set_threshold(max(_thresholds[0], JOB_GC_THRESHOLD), *_thresholds[1:])
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                gc.unfreeze()
                if _thresholds is not None:
                    gc.set_threshold(*_thresholds)
                    _thresholds = None


@cache
def _glibc() -> ctypes.CDLL | None:
    """The process's C library when it is glibc (its allocator is the one tuned), else ``None``."""
    try:
        lib = ctypes.CDLL(None)
        lib.gnu_get_libc_version  # noqa: B018 (only glibc has it; musl and macOS raise here)
        lib.mallopt.argtypes, lib.mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
        lib.malloc.argtypes, lib.malloc.restype = [ctypes.c_size_t], ctypes.c_void_p
        lib.free.argtypes, lib.free.restype = [ctypes.c_void_p], None
        lib.madvise.argtypes, lib.madvise.restype = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int], ctypes.c_int
    except (OSError, AttributeError):
        return None
    return lib


def _tune(lib: ctypes.CDLL, trim_threshold: int) -> None:
    lib.mallopt(_M_MMAP_THRESHOLD, HEAP_BLOCK_LIMIT_BYTES)
    lib.mallopt(_M_TRIM_THRESHOLD, trim_threshold)


def _mmap_max() -> int:
    """glibc's limit on blocks mapped on their own (``M_MMAP_MAX``) as this process started with it:
    its tunable or environment variable if set, else glibc's default (there is no call to read it)."""
    for item in os.environ.get("GLIBC_TUNABLES", "").replace(":", " ").split():
        name, _, value = item.partition("=")
        if name == "glibc.malloc.mmap_max" and value.isdigit():
            return int(value)
    value = os.environ.get("MALLOC_MMAP_MAX_", "")
    return int(value) if value.isdigit() else _DEFAULT_MMAP_MAX


def _advise_huge_pages(lib: ctypes.CDLL) -> tuple[int, int] | None:
    """Grow the heap by :data:`HUGE_HEAP_BYTES` of whole huge pages (untouched), advise huge pages
    over them and free them (call with the trim threshold raised, so that the allocator keeps them;
    see the module docstring). Returns the advised ``(address, bytes)``, or ``None`` when the
    allocation or the advice was refused (the job then runs as it would have).

    One block, taken from the heap with mapped blocks switched off for that one call (it is larger
    than the mmap threshold): blocks the heap serves carry their headers (written when they are
    handed out), and with several blocks (3 of 16 MB before the 7c4eee0 session) each header
    inside the range was a touched 4 KB page. A huge page is only given to a 2 MB range of which
    no page is in memory yet, so each header cost its range's huge page: 500-1,000 of the
    re-extraction's 1,400-1,800 page faults (100 highway clips, depending on where the heap lay).
    With one block its header lies below the advised range, and the next free chunk's above it.
    """
    page = _HUGE_PAGE_BYTES
    size = HUGE_HEAP_BYTES + page  # room to cut HUGE_HEAP_BYTES of aligned pages out of it
    lib.mallopt(_M_MMAP_MAX, 0)
    try:
        block = lib.malloc(size)
    finally:
        lib.mallopt(_M_MMAP_MAX, _mmap_max())
    if not block:
        return None
    try:
        first = -(-block // page) * page  # less than a page past the block's start
        if lib.madvise(first, HUGE_HEAP_BYTES, _MADV_HUGEPAGE) != 0:
            return None
        return first, HUGE_HEAP_BYTES
    finally:
        lib.free(block)


@contextmanager
def kept_memory() -> Iterator[None]:
    """Keep freed memory in the process for the duration of the block (see the module docstring;
    nested and concurrent blocks: the first to enter tunes, the last to leave lets the heap trim)."""
    global _kept_depth, _advised
    lib = _glibc()
    with _lock:
        if _kept_depth == 0 and lib is not None:
            _tune(lib, _KEPT_BYTES)
            _advised = _advise_huge_pages(lib)
        _kept_depth += 1
    try:
        yield
    finally:
        with _lock:
            _kept_depth -= 1
            if _kept_depth == 0 and lib is not None:
                _tune(lib, 2 * HEAP_BLOCK_LIMIT_BYTES)


@contextmanager
def job_heap() -> Iterator[None]:
    """:func:`frozen_heap` and :func:`kept_memory` together: what an ingest or re-extraction runs in."""
    with frozen_heap(), kept_memory():
        yield


def keep_memory_in_worker() -> None:
    """:func:`kept_memory` for the rest of a worker process's life (a process pool's initializer:
    the workers of one ingest live as long as the job)."""
    global _advised
    lib = _glibc()
    if lib is not None:
        _tune(lib, _KEPT_BYTES)
        _advised = _advise_huge_pages(lib)
