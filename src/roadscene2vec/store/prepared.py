"""A clip converted to its Arrow tables before it may join a write buffer.

Converting a clip (its ``clips`` row, graph tables and raw-frames tables) is where hostile values
surface last: an id that cannot be encoded as UTF-8, a count beyond int32, metadata that is not
JSON. A part is only ever made of clips that convert cleanly, and a bad clip is refused alone,
with a reason naming its folder.

Converting clip by clip costs a table build per clip, so the writers convert a whole part at once
(:func:`prepare_part`) and convert clip by clip (:func:`prepare_clip`) only when that fails, to
find the clip at fault: the same tables either way (tested), at a fraction of the cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pyarrow as pa

from roadscene2vec.errors import RoadScene2VecError, SourceFormatError
from roadscene2vec.store.raw import raw_tables, raw_tables_joined
from roadscene2vec.store.records import ExtractedClip
from roadscene2vec.store.tables import build_tables
from roadscene2vec.types.columns import JoinedColumns

__all__ = ["MAX_REASON_CHARS", "PreparedClip", "PreparedPart", "concat_prepared", "describe", "prepare_clip",
           "prepare_part"]

#: Longest exception message kept in an error or skip reason [characters] (a hostile value can be huge).
MAX_REASON_CHARS = 500


def describe(exc: BaseException) -> str:
    """``"<ExceptionType>: <message>"``, cut to :data:`MAX_REASON_CHARS` and made writable as UTF-8.

    The message may quote the hostile value (a lone surrogate); it is escaped so the manifest
    that records it stays valid UTF-8 JSON.
    """
    text = str(exc).encode("utf-8", "backslashreplace").decode("utf-8")
    if len(text) > MAX_REASON_CHARS:
        text = text[: MAX_REASON_CHARS - 3] + "..."
    return f"{type(exc).__name__}: {text}"


@dataclass(frozen=True, slots=True, eq=False)
class PreparedClip:
    """One clip as Arrow tables, ready to be concatenated into a part.

    Attributes:
        clip_id: The clip id.
        source_path: Its clip folder (or other source), as recorded in the ``clips`` row.
        tables: Table name -> one-clip table (the four graph tables, plus the raw-frames tables
            when the clip has raw frames).
    """

    clip_id: str
    source_path: str
    tables: dict[str, pa.Table]

    @property
    def has_raw(self) -> bool:
        """True when the raw-frames tables are present."""
        return "raw_frames" in self.tables


@dataclass(frozen=True, slots=True, eq=False)
class PreparedPart:
    """The tables of one part, ready to be written.

    Attributes:
        clip_ids: Its clips, in row order.
        source_paths: Each clip's source folder (the ``clips`` rows' ``source_path``).
        tables: Table name -> table of all its clips (the raw-frames tables only when every
            clip has raw frames).
    """

    clip_ids: tuple[str, ...]
    source_paths: tuple[str, ...]
    tables: dict[str, pa.Table]

    @property
    def has_raw(self) -> bool:
        """True when the raw-frames tables are present."""
        return "raw_frames" in self.tables


def _convert(clips: Sequence[ExtractedClip], node_kinds: Sequence[str], relations: Sequence[str]) -> dict[str, pa.Table]:
    """The tables of ``clips`` in one build (raw-frames tables when every clip has raw frames)."""
    tables = build_tables(clips, node_kinds, relations)
    if clips and all(c.raw is not None for c in clips):
        groups = _joined_groups(clips)
        if groups is not None:  # the clips of whole groups the reader joined, in order
            tables.update(raw_tables_joined(groups))
        else:
            tables.update(raw_tables([(c.clip_id, c.raw) for c in clips]))
    return tables


def _joined_groups(clips: Sequence[ExtractedClip]) -> list[JoinedColumns] | None:
    """The groups of joined raw frames (``ExtractedClip.raw_joined``) that ``clips`` are, whole and
    in order, or ``None`` (a clip without one, a group not whole)."""
    groups: list[JoinedColumns] = []
    k = 0
    while k < len(clips):
        group = clips[k].raw_joined
        if group is None:
            return None
        n = len(group.clip_ids)
        members = clips[k : k + n]
        if len(members) != n or any(c.raw_joined is not group for c in members):
            return None
        if tuple(c.clip_id for c in members) != group.clip_ids:
            return None
        groups.append(group)
        k += n
    return groups


def prepare_clip(clip: ExtractedClip, node_kinds: Sequence[str], relations: Sequence[str]) -> PreparedClip:
    """Convert ``clip`` to its tables (the same conversion :class:`StoreWriter` writes).

    Raises:
        SourceFormatError: The clip cannot be converted; names its source folder and the cause.
    """
    try:
        tables = _convert([clip], node_kinds, relations)
    except RoadScene2VecError:
        raise
    # Why broad: pyarrow and json raise many types (ArrowInvalid, OverflowError, UnicodeEncodeError,
    # TypeError...) for values a reader let through; each means "this clip cannot be stored".
    except Exception as exc:
        raise SourceFormatError(
            f"cannot convert clip {clip.clip_id!r} to the store's tables ({describe(exc)}); "
            "a value is out of range or not encodable", path=clip.record.source_path,
        ) from exc  # fmt: skip
    return PreparedClip(clip.clip_id, clip.record.source_path, tables)


def concat_prepared(clips: Sequence[PreparedClip]) -> dict[str, pa.Table]:
    """The tables of one part: the clips' tables concatenated, dictionaries unified, one chunk each.

    Raw-frames tables are kept only when every clip has them (a part is all or nothing).
    """
    names = list(clips[0].tables)
    if not all(c.has_raw for c in clips):
        names = [n for n in names if not n.startswith("raw_")]
    out = {}
    for name in names:
        table = pa.concat_tables([c.tables[name] for c in clips])
        out[name] = table.unify_dictionaries().combine_chunks()
    return out


def prepare_part(clips: Sequence[ExtractedClip | PreparedClip], node_kinds: Sequence[str],
                 relations: Sequence[str]) -> PreparedPart:  # fmt: skip
    """Convert the clips of one part at once (clips already prepared are concatenated as they are).

    Gives the tables ``concat_prepared([prepare_clip(c) ...])`` gives. When the one build fails,
    the clips are converted one by one so the error is the first bad clip's own.

    Raises:
        SourceFormatError: A clip cannot be converted (names its source folder and the cause).
        SceneGraphError: A graph is inconsistent with itself or the vocabularies.
    """
    ids = tuple(c.clip_id for c in clips)
    paths = tuple(c.source_path if isinstance(c, PreparedClip) else c.record.source_path for c in clips)
    extracted = [c for c in clips if isinstance(c, ExtractedClip)]
    if len(extracted) == len(clips):
        try:
            return PreparedPart(ids, paths, _convert(extracted, node_kinds, relations))
        except Exception:  # find the clip at fault (and its precise error) below
            pass
    prepared = [c if isinstance(c, PreparedClip) else prepare_clip(c, node_kinds, relations) for c in clips]
    return PreparedPart(ids, paths, concat_prepared(prepared))
