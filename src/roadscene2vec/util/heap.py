"""Long jobs with the process's older objects left out of the cyclic garbage collector's walks.

A full collection walks every tracked object. In a process that has just imported numpy,
pyarrow, pydantic and this package, that is about 45,000 objects, none of them garbage: one
full collection during the ingest of 100 clips took 27-36 ms of 0.4 s (2026-12-25). Inside
:func:`frozen_heap` the objects alive when it started are frozen (``gc.freeze``): collections
still run, over what the job allocates, and nothing is lost; the frozen objects are handed
back (``gc.unfreeze``) when the outermost job ends, so a cycle that became garbage meanwhile is
collected then.
"""

from __future__ import annotations

import gc
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_lock = threading.Lock()
_depth = 0


@contextmanager
def frozen_heap() -> Iterator[None]:
    """Freeze the objects alive now for the duration of the block (nested and concurrent blocks:
    the first to enter freezes, the last to leave unfreezes)."""
    global _depth
    with _lock:
        if _depth == 0:
            gc.freeze()
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                gc.unfreeze()
