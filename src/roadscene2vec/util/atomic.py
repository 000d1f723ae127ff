"""Atomic file and folder writes: write to a temporary sibling, then rename into place.

A reader never sees a half-written file, and an interrupted writer leaves only a temporary
``.<name>.tmp-*`` entry that the next run can remove (see :func:`remove_stale_temporaries`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

TMP_MARKER = ".tmp-"


def _read_umask() -> int:
    mask = os.umask(0o022)  # the only portable way to read it; set back at once (at import, one thread)
    os.umask(mask)
    return mask


_UMASK = _read_umask()
#: Modes of the final files and folders: what ``open``/``mkdir`` would give (``mkstemp`` and
#: ``mkdtemp`` make private 0600/0700 entries, which would hide outputs from other users).
FILE_MODE = 0o666 & ~_UMASK
DIR_MODE = 0o777 & ~_UMASK


def _tmp_sibling(path: Path, *, directory: bool) -> Path:
    prefix = f".{path.name}{TMP_MARKER}"
    if directory:
        folder = Path(tempfile.mkdtemp(prefix=prefix, dir=path.parent))
        os.chmod(folder, DIR_MODE)
        return folder
    fd, name = tempfile.mkstemp(prefix=prefix, dir=path.parent)
    os.fchmod(fd, FILE_MODE)
    os.close(fd)
    return Path(name)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (parent folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_sibling(path, directory=False)
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, value: Any, *, indent: int | None = 2) -> None:
    """Write ``value`` as JSON atomically. NaN/inf are refused (they are not JSON)."""
    write_bytes(path, json_bytes(value, indent=indent))


def json_bytes(value: Any, *, indent: int | None = 2) -> bytes:
    """The bytes of ``json.dumps(value, indent=indent, allow_nan=False)`` and a newline.

    With an indent, the C encoder writes compact JSON and msgspec indents it, which gives the same
    text: ``json.dumps`` with an indent runs its pure-Python encoder, 2.6 times as long for a
    store's manifest (52 KB for 1,043 clips: 0.65 against 0.25 ms, 2026-12-25), and every part
    written rewrites the manifest as its commit point.
    """
    if indent is None or indent <= 0:  # one line, or json's newlines without indentation (no msgspec form)
        return json.dumps(value, indent=indent, allow_nan=False).encode() + b"\n"
    import msgspec  # on first use: many importers of this module write no JSON

    compact = json.dumps(value, allow_nan=False, separators=(",", ":"))
    return msgspec.json.format(compact.encode(), indent=indent) + b"\n"


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary file path; on success it is renamed to ``path``, on error removed.

    Use it for writers that want a file name (``pyarrow.parquet.write_table``, ``cv2.imwrite``).
    The temporary name keeps the suffix of ``path`` so format detection by extension works.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}{TMP_MARKER}", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if tmp.exists():  # after the writer: some replace the file instead of writing into it
            os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def atomic_dir(path: str | Path, *, replace: bool = False) -> Iterator[Path]:
    """Yield a temporary folder; on success it is renamed to ``path`` (a whole clip appears at once).

    Args:
        path: Final folder.
        replace: Replace an existing folder at ``path``; otherwise an existing one is an error.

    Raises:
        FileExistsError: ``path`` exists and ``replace`` is false.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() and not replace:
        raise FileExistsError(f"{path}: already exists")
    tmp = _tmp_sibling(path, directory=True)
    try:
        yield tmp
        if path.exists():
            old = _tmp_sibling(path, directory=True)
            os.rmdir(old)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Delete leftovers of interrupted atomic writes directly inside ``folder``; return them."""
    folder = Path(folder)
    removed: list[Path] = []
    if not folder.is_dir():
        return removed
    for entry in folder.iterdir():
        if entry.name.startswith(".") and TMP_MARKER in entry.name:
            if entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)
            removed.append(entry)
    return removed


def is_temporary(path: str | Path) -> bool:
    """True for names made by this module's temporary writers."""
    name = Path(path).name
    return name.startswith(".") and TMP_MARKER in name


def file_sha256(path: str | Path) -> str:
    """SHA-256 hex digest of a file's content (read in 1 MiB blocks)."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
