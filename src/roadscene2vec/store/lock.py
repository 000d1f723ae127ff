"""The store's writer lock: an ``flock`` on ``.writer.lock``, so taking it is one atomic step.

The kernel releases an ``flock`` when its holder dies (even by ``kill -9``), so there is no stale
lock to take over and no takeover race (the former pid-file protocol let two writers both
delete a stale file and create their own). The file also holds ``"<host> <pid>"`` of the holder
for messages. After locking, the path must still name the locked file: a holder that released
and unlinked it in between would otherwise leave two writers on two files.
"""

from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path


class StoreLock:
    """A held writer lock; :meth:`release` (idempotent) unlocks and removes the file."""

    def __init__(self, path: Path, fd: int) -> None:
        self.path, self._fd = path, fd

    def unlink(self, missing_ok: bool = True) -> None:
        """Remove the lock file but keep the descriptor: what a holder that died leaves (tests)."""
        self.path.unlink(missing_ok=missing_ok)

    def release(self) -> None:
        """Remove the lock file, then unlock (in this order, so no one locks a file being removed)."""
        if self._fd < 0:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)  # closing drops the flock
            self._fd = -1


def acquire(path: Path) -> StoreLock | str:
    """Take the lock at ``path``, or return the holder's description (``"<host> <pid>"``) when held."""
    for _ in range(100):
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 200).decode("utf-8", "replace").strip()
            os.close(fd)
            return owner or "unknown"
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{socket.gethostname()} {os.getpid()}".encode())
            return StoreLock(path, fd)
        os.close(fd)  # the holder released and removed it meanwhile: lock the new file instead
    return "unknown (the lock file keeps changing)"
