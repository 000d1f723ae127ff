"""``rs2v/frames.safetensors``: a clip's exact frame columns, bound to the scene JSON they came from.

Our writer stores, next to ``scene_raw/<first>-<last>.json``, the same frames as
:class:`~roadscene2vec.types.columns.FrameColumns` arrays in one safetensors file (a JSON header
and raw little-endian arrays; no code is ever unpickled). Reading it costs a fraction of parsing
the 1 MB of JSON; the columnar reader (:mod:`.columnar`) tries it first.

The JSON stays the authority. The file's header records the scene file's relative path, size
[bytes] and a digest of its bytes, and the sidecar is used only when all three match the JSON as
it is now, so a hand-edited, replaced or truncated JSON is never shadowed: the reader falls back
to the JSON. The digest is XXH3-128 (``scene_xxh3_128``): it detects any edit, and it costs
nothing beside reading the file (over 10 GB/s here against 1.6 GB/s for SHA-256, which took
about 40 % of the sidecar read on a loaded machine); it is
not a defence against a forged pair of files (whoever can write the JSON can also write the
sidecar, and both are validated the same way). Sidecars written before carry ``scene_sha256``,
which is still checked. A
missing, unreadable, newer-format or malformed sidecar is ignored the same way (it is a cache).

**Unchanged files are not read again.** Checking the digest means reading the whole JSON: 89 MB
for 100 highway clips, about a fifth of their first ingest (2026-12-25). So the writer gives the
sidecar file the JSON's modification time (:func:`stamp_exact_sidecar`; file metadata, so the
sidecar's bytes stay reproducible), and :func:`bind_exact_sidecar` takes the sidecar without
reading the JSON while the JSON still has that modification time (to the nanosecond) and the
recorded size; otherwise (the JSON or the sidecar written since, a copy that did not keep
modification times) it reads the JSON and the digest decides, as before. This is how Python
validates its bytecode caches (source mtime and size). What it cannot see: an edit of the same
size that also sets the JSON's modification time back to exactly the old one (``touch -d``), or,
on a file system with coarse timestamps, an edit within the same clock tick as the write. Delete
``rs2v/frames.safetensors`` (or touch the JSON) to have the JSON read.
``timestamp_s`` is not stored; the reader derives it from ``rs2v/clip.json`` as for the JSON.

Layout: one tensor per column of ``FrameColumns`` except ``timestamp_s``, with its dtype; string
columns as int32 codes into a vocabulary. The safetensors metadata has one entry,
``"roadscene2vec"``, a JSON object: ``format`` (``roadscene2vec.frames``), ``schema_version``,
``scene_file``, ``scene_bytes``, ``scene_xxh3_128`` (hex; older files: ``scene_sha256``) and
``strings`` (column -> list of values).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import xxhash

from roadscene2vec.types.columns import ROLE_BEHIND, ROLE_CURRENT, FrameColumns
from roadscene2vec.util.codes import StringCodes

#: File name inside ``<clip>/rs2v/``.
EXACT_SIDECAR = "frames.safetensors"
EXACT_FORMAT = "roadscene2vec.frames"
#: Version of the sidecar layout; a newer one is ignored (the JSON is read instead).
EXACT_VERSION = 1

# Column -> (dtype, row count, width): "F" frames, "F1" frames + 1, "A" road-user rows, "T"
# lights, "S" signs, "N1" lanes + 1, "W" waypoints; width 0 for 1-D arrays.
_I8, _I64, _F64, _B, _STR = "int8", "int64", "float64", "bool", "str"
_SCHEMA: dict[str, tuple[str, str, int]] = {
    "frame_index": (_I64, "F", 0), "orig_lane": (_I64, "F", 0), "invading_lane": (_I64, "F", 0),
    "actor_ptr": (_I64, "F1", 0), "actor_id": (_STR, "A", 0), "kind": (_STR, "A", 0), "name": (_STR, "A", 0),
    "position_m": (_F64, "A", 3), "heading_rad": (_F64, "A", 0), "velocity_mps": (_F64, "A", 3),
    "size_m": (_F64, "A", 3), "acceleration_mps2": (_F64, "A", 3), "pitch_rad": (_F64, "A", 0),
    "roll_rad": (_F64, "A", 0), "angular_velocity_radps": (_F64, "A", 3), "lane_index": (_I64, "A", 0),
    "lane_id": (_I64, "A", 0), "road_id": (_I64, "A", 0), "signals": (_I8, "A", 3),
    "light_ptr": (_I64, "F1", 0), "light_id": (_STR, "T", 0), "light_name": (_STR, "T", 0),
    "light_state": (_STR, "T", 0), "light_position_m": (_F64, "T", 3), "light_heading_rad": (_F64, "T", 0),
    "sign_ptr": (_I64, "F1", 0), "sign_id": (_STR, "S", 0), "sign_name": (_STR, "S", 0), "sign_kind": (_STR, "S", 0),
    "sign_position_m": (_F64, "S", 3), "sign_heading_rad": (_F64, "S", 0), "sign_value": (_F64, "S", 0),
    "has_layout": (_B, "F", 0), "ego_lane_index": (_I64, "F", 0), "lane_ptr": (_I64, "F1", 0),
    "waypoint_ptr": (_I64, "N1", 0), "wp_role": (_I8, "W", 0), "wp_position_m": (_F64, "W", 3),
    "wp_width_m": (_F64, "W", 0), "wp_lane_id": (_I64, "W", 0), "wp_road_id": (_I64, "W", 0),
    "wp_lane_type": (_STR, "W", 0), "wp_left_marking": (_STR, "W", 0), "wp_right_marking": (_STR, "W", 0),
    "wp_lane_change": (_STR, "W", 0), "wp_is_junction": (_B, "W", 0),
}  # fmt: skip
_STRINGS = tuple(name for name, (dtype, _, _) in _SCHEMA.items() if dtype == _STR)
_META_KEY = "roadscene2vec"


def encode_exact_sidecar(columns: FrameColumns, scene_file: str, scene_bytes: bytes) -> bytes:
    """The sidecar file's bytes for ``columns``, bound to the scene JSON ``scene_bytes``.

    Args:
        columns: The clip's frames (``FrameColumns.from_frames`` of what the JSON holds).
        scene_file: The JSON's path relative to the clip folder (``scene_raw/40-139.json``).
        scene_bytes: The JSON file's exact bytes.
    """
    from safetensors.numpy import save

    tensors: dict[str, np.ndarray] = {}
    vocab: dict[str, list[str]] = {}
    for name, (dtype, _, _) in _SCHEMA.items():
        array = getattr(columns, name)
        if dtype == _STR:
            index: dict[str, int] = {}
            codes = [index.setdefault(value, len(index)) for value in array.tolist()]
            tensors[name] = np.asarray(codes, dtype=np.int32)
            vocab[name] = list(index)
        else:
            tensors[name] = np.ascontiguousarray(array, dtype=dtype)
    header = {
        "format": EXACT_FORMAT, "schema_version": EXACT_VERSION, "scene_file": scene_file,
        "scene_bytes": len(scene_bytes), "scene_xxh3_128": xxhash.xxh3_128_hexdigest(scene_bytes), "strings": vocab,
    }  # fmt: skip
    # One metadata entry: safetensors writes several in a random order, and files must be reproducible.
    metadata = {_META_KEY: msgspec.json.encode(header).decode("utf-8")}
    return save(tensors, metadata=metadata)


def read_exact_sidecar(folder: Path, scene_file: str, scene_bytes: bytes) -> dict[str, Any] | None:
    """The columns of ``<folder>/rs2v/frames.safetensors`` if it belongs to the JSON as it is now.

    Args:
        folder: The clip folder.
        scene_file: The clip's scene JSON, relative to ``folder`` (``scene_raw/40-139.json``).
        scene_bytes: That file's current bytes.

    Returns:
        Every ``FrameColumns`` field except ``timestamp_s`` (strings as object arrays, and their
        codes in ``string_codes``), with consistent shapes and offsets; ``None`` when there is
        no usable sidecar for this JSON (absent, stale, unreadable, newer format, malformed):
        the caller reads the JSON then.
        Values are not range-checked here (the columnar reader does that for both paths).
    """
    found = _sidecar_bytes(folder)
    if found is None:
        return None
    return _bound(found[0], scene_file, len(scene_bytes), lambda: scene_bytes, stamped=False)[0]


def stamp_exact_sidecar(folder: Path, scene_file: str) -> None:
    """Give ``<folder>/rs2v/frames.safetensors`` the modification time of the scene JSON it was
    encoded from (``scene_file``, relative to ``folder``), which binds the two for
    :func:`bind_exact_sidecar` without reading the JSON.

    Best effort: where modification times cannot be set (some network file systems), the
    sidecar is left as it is and readers check the JSON's digest instead.
    """
    path = Path(folder) / "rs2v" / EXACT_SIDECAR
    try:
        scene = os.stat(Path(folder) / scene_file)
        os.utime(path, ns=(os.stat(path).st_atime_ns, scene.st_mtime_ns))
    except OSError:
        pass


def bind_exact_sidecar(folder: Path, scene_file: str) -> tuple[dict[str, Any] | None, bytes | None]:
    """The sidecar's columns if it belongs to the scene JSON as it is now, reading the JSON only when needed.

    The JSON is not read when the sidecar carries its modification time and size (see the module
    docstring); otherwise its bytes are read and the digest decides, as in :func:`read_exact_sidecar`.

    Returns:
        ``(columns or None, the JSON's bytes if they were read)``; ``(None, None)`` also when the
        JSON cannot be read (the caller's reader reports that).
    """
    scene_path = Path(folder) / scene_file
    try:
        scene = os.stat(scene_path)
    except OSError:
        return None, None
    found = _sidecar_bytes(folder)
    if found is None:
        return None, None
    data, stamp = found
    return _bound(data, scene_file, scene.st_size, scene_path.read_bytes, stamped=stamp == scene.st_mtime_ns)


#: What a malformed sidecar raises while it is decoded and checked (it is then ignored).
_MALFORMED = (ValueError, TypeError, KeyError, IndexError, OverflowError, msgspec.MsgspecError)


def _sidecar_bytes(folder: Path) -> tuple[bytes, int] | None:
    """The sidecar file's bytes and modification time [ns] (``None``: absent or unreadable)."""
    try:
        with open(Path(folder) / "rs2v" / EXACT_SIDECAR, "rb") as handle:
            return handle.read(), os.fstat(handle.fileno()).st_mtime_ns
    except OSError:
        return None


def _bound(data: bytes, scene_file: str, scene_size: int, read_scene: Callable[[], bytes], *,
           stamped: bool) -> tuple[dict[str, Any] | None, bytes | None]:  # fmt: skip
    """The columns of sidecar bytes ``data`` if they belong to the scene JSON ``scene_file`` of
    ``scene_size`` bytes, and the JSON's bytes if ``read_scene`` had to be called for its digest
    (``stamped``: the sidecar carries the JSON's modification time, so the digest is not checked)."""
    try:
        meta, tensors = _load(data)
        if (meta.format, meta.schema_version) != (EXACT_FORMAT, EXACT_VERSION):
            return None, None
        if (meta.scene_file, meta.scene_bytes) != (scene_file, scene_size):
            return None, None
        if not (meta.scene_xxh3_128 or meta.scene_sha256):
            return None, None  # no digest: never bound
        if stamped:
            return _columns(tensors, meta.strings), None
    except _MALFORMED:
        return None, None
    try:
        scene_bytes = read_scene()
    except OSError:
        return None, None
    try:
        if len(scene_bytes) != meta.scene_bytes or not _digest_matches(meta, scene_bytes):
            return None, scene_bytes  # the JSON was edited after the sidecar was written: the JSON wins
        return _columns(tensors, meta.strings), scene_bytes
    except _MALFORMED:
        return None, scene_bytes


class _Header(msgspec.Struct):
    """The sidecar's metadata entry (``strings``: column -> vocabulary of its codes)."""

    format: str
    schema_version: int
    scene_file: str = ""
    scene_bytes: int = -1
    scene_xxh3_128: str = ""
    scene_sha256: str = ""  # sidecars written before scene_xxh3_128
    strings: dict[str, list[str]] = {}


def _digest_matches(meta: _Header, scene_bytes: bytes) -> bool:
    """Whether the header's digest of the scene JSON is that of ``scene_bytes`` (no digest: no)."""
    if meta.scene_xxh3_128:
        return meta.scene_xxh3_128 == xxhash.xxh3_128_hexdigest(scene_bytes)
    if meta.scene_sha256:
        return meta.scene_sha256 == hashlib.sha256(scene_bytes).hexdigest()
    return False


def _load(data: bytes) -> tuple[_Header, dict[str, np.ndarray]]:
    """Header and tensors of a sidecar file (``ValueError`` and kin when malformed)."""
    from safetensors import SafetensorError
    from safetensors.numpy import load

    if len(data) < 8:
        raise ValueError("shorter than a safetensors header")
    size = int.from_bytes(data[:8], "little")
    entries = msgspec.json.decode(data[8 : 8 + size], type=dict[str, msgspec.Raw])
    metadata = msgspec.json.decode(entries.get("__metadata__", b"{}"), type=dict[str, str])
    header = msgspec.json.decode(metadata.get(_META_KEY, "{}"), type=_Header)
    try:
        tensors = load(data)
    except SafetensorError as exc:
        raise ValueError(str(exc)) from None
    return header, tensors


def _columns(tensors: dict[str, np.ndarray], vocab: dict[str, list[str]]) -> dict[str, Any]:
    """Typed, shape-checked columns and ``string_codes`` (``ValueError`` on any inconsistency)."""
    if set(tensors) != set(_SCHEMA) or set(vocab) != set(_STRINGS):
        raise ValueError("columns differ from the layout")
    for name, (dtype, _, width) in _SCHEMA.items():
        array = tensors[name]
        want = "int32" if dtype == _STR else dtype
        if array.dtype != np.dtype(want) or array.ndim != (2 if width else 1) or (width and array.shape[1] != width):
            raise ValueError(f"{name}: dtype {array.dtype}, shape {array.shape}")
    frames = tensors["frame_index"].shape[0]
    counts = {"F": frames, "F1": frames + 1}
    for ptr, rows in (("actor_ptr", "A"), ("light_ptr", "T"), ("sign_ptr", "S"), ("lane_ptr", "N"), ("waypoint_ptr", "W")):
        offsets = tensors[ptr]
        if ptr == "waypoint_ptr" and offsets.shape[0] != counts["N"] + 1:
            raise ValueError("waypoint_ptr length")
        if offsets.shape[0] == 0 or offsets[0] != 0 or (np.diff(offsets) < 0).any():
            raise ValueError(f"{ptr}: not offsets")
        counts[rows] = int(offsets[-1])
    counts["N1"] = counts["N"] + 1
    if (np.diff(tensors["actor_ptr"]) < 1).any() or (np.diff(tensors["waypoint_ptr"]) < 1).any():
        raise ValueError("a frame without its ego or a lane without waypoints")
    roles = tensors["wp_role"]
    if (roles < ROLE_CURRENT).any() or (roles > ROLE_BEHIND).any() or roles.shape[0] != counts["W"]:
        raise ValueError("wp_role: unknown role")
    if (roles[tensors["waypoint_ptr"][:-1]] != ROLE_CURRENT).any():
        raise ValueError("a lane whose first waypoint is not its current one")
    out: dict[str, Any] = {}
    coded: dict[str, StringCodes] = {}
    for name, (dtype, rows, _) in _SCHEMA.items():
        array = tensors[name]
        if array.shape[0] != counts[rows]:
            raise ValueError(f"{name}: {array.shape[0]} rows, expected {counts[rows]}")
        if dtype == _STR:
            try:
                coded[name] = StringCodes.build(array, vocab[name])  # the codes are kept for later stages
            except ValueError:
                raise ValueError(f"{name}: code outside the vocabulary") from None
            array = coded[name].strings
        out[name] = array
    out["string_codes"] = coded
    return out
