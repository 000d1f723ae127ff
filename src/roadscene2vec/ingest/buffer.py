"""Finished clips on their way into a store: written a part at a time, skips kept in clip order.

Shared by the first ingest (:mod:`.pipeline`) and the store-to-store re-extraction
(:mod:`.reextract`), so both count, deduplicate and commit clips alike.

A part's clips are converted to Arrow tables together, in one build (:func:`~roadscene2vec.store.
prepared.prepare_part`); building tables clip by clip cost more than extracting them. Containment
is kept: when the build fails, the clips are converted one by one and only the ones that fail are
refused (skipped with their reason, or raised with ``on_error="raise"`` after the clips before
them are committed), exactly as if each had been converted on its own when it arrived. Skip
records wait with the clips, so the manifest lists them in the order the clips came.
"""

from __future__ import annotations

from roadscene2vec.ingest.options import ExtractionFailedError, ExtractReport
from roadscene2vec.ingest.work import ExtractionOutcome
from roadscene2vec.store.manifest import PartRecord
from roadscene2vec.store.prepared import PreparedClip, PreparedPart, concat_prepared, describe, prepare_part
from roadscene2vec.store.records import ExtractedClip, SkipRecord
from roadscene2vec.store.writer import StoreWriter


class ClipBuffer:
    """Collects finished clips and writes a part every ``chunk_clips`` clips.

    Args:
        writer: The open store.
        report: The run's report; counts of written and skipped clips go there.
        chunk_clips: Clips per written part.
        skip_errors: A clip that cannot be converted becomes a skip record (else
            :class:`~.options.ExtractionFailedError`).
    """

    def __init__(self, writer: StoreWriter, report: ExtractReport, *, chunk_clips: int, skip_errors: bool) -> None:
        self.writer, self.report = writer, report
        self.chunk_clips, self.skip_errors = chunk_clips, skip_errors
        # Clips and skip records in arrival order (``_folders``: each clip's source folder).
        self._pending: list[ExtractedClip | PreparedClip | SkipRecord] = []
        self._folders: dict[str, str] = {}

    def __len__(self) -> int:
        return len(self._folders)

    def skip(self, record: SkipRecord) -> None:
        """Record a skipped clip (in the manifest and the report, in order with the waiting clips)."""
        if not self._pending:
            self._record(record)
        else:
            self._pending.append(record)

    def _record(self, record: SkipRecord) -> None:
        self.writer.record_skipped([record])
        self.report.skipped.append(record)

    def take(self, outcome: ExtractionOutcome) -> None:
        """Add a finished clip, or record its skip; writes a part once ``chunk_clips`` clips wait.

        Raises:
            ExtractionFailedError: A clip of the part written now cannot be converted and
                ``skip_errors`` is off (the clips before it are committed first).
        """
        if outcome.skip is not None:
            self.skip(outcome.skip)
            return
        clip: ExtractedClip | PreparedClip | None = outcome.prepared or outcome.clip
        assert clip is not None  # an outcome holds a clip, its tables or a skip
        known = self.writer.source_path(clip.clip_id)  # a clip id that differs from its folder name
        if known is not None or clip.clip_id in self._folders:
            where = known or "this run"
            self.skip(SkipRecord(clip.clip_id, outcome.folder, f"duplicate: clip id already stored from {where}"))
            return
        self._pending.append(clip)
        self._folders[clip.clip_id] = outcome.folder
        if len(self._folders) >= self.chunk_clips:
            self.flush()

    def flush(self) -> None:
        """Write the waiting clips as one part and record the waiting skips (nothing when none waits).

        Raises:
            ExtractionFailedError: A waiting clip cannot be converted and ``skip_errors`` is off.
        """
        pending, folders = list(self._pending), dict(self._folders)
        self._pending.clear()
        self._folders.clear()
        clips = [e for e in pending if not isinstance(e, SkipRecord)]
        info = self.writer.manifest.extraction
        part: PreparedPart | None = None
        if clips:
            try:
                part = prepare_part(clips, info.node_kinds, info.relations)
            except Exception:  # one clip (or more) cannot be stored: find it below
                part = None
        if part is not None or not clips:
            for entry in pending:
                if isinstance(entry, SkipRecord):
                    self._record(entry)
            self._write(part)
            return
        self._write_containing(pending, folders)

    def _write_containing(self, pending: list[ExtractedClip | PreparedClip | SkipRecord], folders: dict[str, str]) -> None:
        """Convert the clips one by one, in order; refuse the ones that fail, write the others."""
        good: list[PreparedClip] = []
        for entry in pending:
            if isinstance(entry, SkipRecord):
                self._record(entry)
                continue
            try:
                good.append(entry if isinstance(entry, PreparedClip) else self.writer.prepare(entry))
            except Exception as exc:  # this clip's failure, like any in process_folder
                if not self.skip_errors:
                    if good:
                        self._write(PreparedPart(tuple(c.clip_id for c in good), tuple(c.source_path for c in good),
                                                 concat_prepared(good)))  # fmt: skip
                    raise ExtractionFailedError(folders[entry.clip_id], exc) from exc
                self._record(SkipRecord(entry.clip_id, folders[entry.clip_id], describe(exc)))
        if good:
            self._write(PreparedPart(tuple(c.clip_id for c in good), tuple(c.source_path for c in good),
                                     concat_prepared(good)))  # fmt: skip

    def _write(self, part: PreparedPart | None) -> None:
        # Every clip of ``part`` is converted already, so only the store itself (disk, lock) can
        # fail here; such a write is not retried by the caller's cleanup.
        if part is None:
            return
        record = self.writer.write(part)
        assert record is not None  # part is not empty
        self.count(record)

    def count(self, part: PartRecord) -> None:
        """Add a written part's clips, frames, nodes and edges to the report."""
        self.report.written += len(part.clip_ids)
        self.report.frames += part.num_frames
        self.report.nodes += part.num_nodes
        self.report.edges += part.num_edges
