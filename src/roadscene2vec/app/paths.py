"""Path checks: only files under the dataset root, the store and the app's assets are served.

A request path is refused before it touches the file system when it is empty, absolute, has a
``..``, ``.`` or hidden component, a backslash, a NUL byte or a ``%`` left after URL decoding
(a double-encoded ``%2e%2e``), and after resolution when it lands outside its root (a symlink
out of the root) or is not a regular file with an allowed suffix.
"""

from __future__ import annotations

from pathlib import Path

from roadscene2vec.types import CLIP_ID_PATTERN

#: Suffixes of files the app serves from the dataset and the store.
DATA_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".json", ".txt"})
#: Suffixes of the app's own assets.
ASSET_SUFFIXES = frozenset({".html", ".js", ".css", ".svg", ".png"})


class PathRefused(Exception):
    """A requested path is not served; ``status`` is 400 (malformed) or 404 (not there)."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


def _check_text(relative: str) -> list[str]:
    if not isinstance(relative, str) or not relative:
        raise PathRefused(400, "path: expected a relative file path, found an empty one")
    if "\x00" in relative or "\\" in relative or "%" in relative:
        raise PathRefused(400, f"path: expected plain characters, found a NUL, backslash or '%' in {relative!r}")
    if relative.startswith("/") or (len(relative) > 1 and relative[1] == ":"):
        raise PathRefused(400, f"path: expected a relative path, found the absolute {relative!r}")
    parts = relative.split("/")
    for part in parts:
        if part in ("", ".", "..") or part.startswith("."):
            raise PathRefused(400, f"path: expected no empty, '.', '..' or hidden components, found {relative!r}")
    return parts


def resolve_file(root: Path, relative: str, suffixes: frozenset[str] = DATA_SUFFIXES) -> Path:
    """The regular file ``root/relative``, checked to stay under ``root``.

    Raises:
        PathRefused: See the module docstring.
    """
    parts = _check_text(relative)
    base = Path(root).resolve()
    try:
        target = base.joinpath(*parts).resolve(strict=True)
    except (OSError, RuntimeError):
        raise PathRefused(404, f"{relative}: no such file") from None
    if not target.is_relative_to(base) or not target.is_file():
        raise PathRefused(404, f"{relative}: no such file")
    if target.suffix.lower() not in suffixes:
        raise PathRefused(404, f"{relative}: not served (expected one of {sorted(suffixes)})")
    return target


def clip_folder(root: Path, clip_id: str) -> Path:
    """The folder of clip ``clip_id``: a direct sub-folder of ``root`` named ``<integer>[_<suffix>]``.

    Raises:
        PathRefused: 404 for anything else (including a symlink that leads out of ``root``).
    """
    if not isinstance(clip_id, str) or CLIP_ID_PATTERN.match(clip_id) is None or "%" in clip_id \
            or "\x00" in clip_id or clip_id.startswith("."):
        raise PathRefused(404, f"clip {clip_id!r}: no such clip (expected '<integer>' or '<integer>_<suffix>')")
    base = Path(root).resolve()
    try:
        folder = (base / clip_id).resolve(strict=True)
    except (OSError, RuntimeError):
        raise PathRefused(404, f"clip {clip_id!r}: no such clip") from None
    if folder.parent != base or not folder.is_dir():
        raise PathRefused(404, f"clip {clip_id!r}: no such clip")
    return folder


def list_clip_ids(root: Path) -> list[str]:
    """Clip folders of the dataset, sorted by their integer (the original's order), then name."""
    base = Path(root).resolve()
    ids = []
    for entry in base.iterdir():
        if CLIP_ID_PATTERN.match(entry.name) is None:
            continue
        try:
            clip_folder(base, entry.name)
        except PathRefused:
            continue
        ids.append(entry.name)
    return sorted(ids, key=lambda name: (_clip_number(name), name))


def _clip_number(name: str) -> int:
    """The sequence number of a clip id already matched by :data:`CLIP_ID_PATTERN`."""
    match = CLIP_ID_PATTERN.match(name)
    assert match is not None  # only matching names are listed
    return int(match.group("number"))
