"""Finished clips on their way into a store: skips recorded at once, clips written a part at a time.

Shared by the first ingest (:mod:`.pipeline`) and the store-to-store re-extraction
(:mod:`.reextract`), so both count, deduplicate and commit clips alike.
"""

from __future__ import annotations

from roadscene2vec.ingest.options import ExtractionFailedError, ExtractReport
from roadscene2vec.ingest.work import ExtractionOutcome
from roadscene2vec.store.manifest import PartRecord
from roadscene2vec.store.prepared import PreparedClip, describe
from roadscene2vec.store.records import SkipRecord
from roadscene2vec.store.writer import StoreWriter


class ClipBuffer:
    """Collects prepared clips and writes a part every ``chunk_clips`` clips.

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
        self._clips: list[PreparedClip] = []

    def __len__(self) -> int:
        return len(self._clips)

    def skip(self, record: SkipRecord) -> None:
        """Record a skipped clip in the store's manifest and in the report."""
        self.writer.record_skipped([record])
        self.report.skipped.append(record)

    def take(self, outcome: ExtractionOutcome) -> None:
        """Add a finished clip (converting it first if the worker did not), or record its skip;
        writes a part once ``chunk_clips`` clips wait.

        Raises:
            ExtractionFailedError: The clip cannot be converted and ``skip_errors`` is off.
        """
        if outcome.skip is not None:
            self.skip(outcome.skip)
            return
        clip = outcome.prepared
        if clip is None:
            assert outcome.clip is not None  # an outcome holds a clip, its tables or a skip
            try:
                clip = self.writer.prepare(outcome.clip)
            except Exception as exc:  # this clip's failure, like any in process_folder
                if not self.skip_errors:
                    raise ExtractionFailedError(outcome.folder, exc) from exc
                self.skip(SkipRecord(outcome.clip.clip_id, outcome.folder, describe(exc)))
                return
        known = self.writer.source_path(clip.clip_id)  # a clip id that differs from its folder name
        if known is not None or any(c.clip_id == clip.clip_id for c in self._clips):
            where = known or "this run"
            self.skip(SkipRecord(clip.clip_id, outcome.folder, f"duplicate: clip id already stored from {where}"))
            return
        self._clips.append(clip)
        if len(self._clips) >= self.chunk_clips:
            self.flush()

    def flush(self) -> None:
        """Write the waiting clips as one part (nothing when none waits)."""
        if not self._clips:
            return
        clips = list(self._clips)
        # Every buffered clip is converted already, so only the store itself (disk, lock) can fail
        # here; such a write is not retried by the caller's cleanup.
        self._clips.clear()
        part = self.writer.write(clips)
        assert part is not None  # clips is not empty
        self.count(part)

    def count(self, part: PartRecord) -> None:
        """Add a written part's clips, frames, nodes and edges to the report."""
        self.report.written += len(part.clip_ids)
        self.report.frames += part.num_frames
        self.report.nodes += part.num_nodes
        self.report.edges += part.num_edges
