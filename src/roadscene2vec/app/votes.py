"""Votes of several labellers, with history, in SQLite; ``label.txt`` kept equal to their aggregate.

Tables (in ``<dataset>/rs2v-labels.sqlite``):

* ``votes(id, clip_id, labeller, rating, created_s)``: every rating ever given (1 safe .. 5
  risky); a labeller's latest rating of a clip is their vote, earlier ones are history.
* ``baseline(clip_id, risk_mean, risk_count)``: what ``label.txt`` held before the first vote
  through the app (the generator's or the original annotator's ratings). It stays part of the
  average, as the original annotator folds each new rating into the running mean.
* ``changes(id, clip_id, labeller, kind, value, created_s)``: ignore and trim history (JSON values).

``label.txt`` = ``"<mean - 3>, <count>"`` over the baseline's ratings plus one vote per labeller,
written atomically inside the same write transaction, so concurrent labellers (threads of this
server, or other processes on the same dataset) never lose a vote and the file always equals the
database's aggregate.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadscene2vec.sources.original import labels as label_files
from roadscene2vec.sources.original.trim import trim_range, with_trim
from roadscene2vec.types import Labels
from roadscene2vec.util.atomic import write_text

_SCHEMA = """
CREATE TABLE IF NOT EXISTS votes (id INTEGER PRIMARY KEY AUTOINCREMENT, clip_id TEXT NOT NULL,
    labeller TEXT NOT NULL, rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 5), created_s REAL NOT NULL);
CREATE INDEX IF NOT EXISTS votes_by_clip ON votes (clip_id, labeller, id);
CREATE TABLE IF NOT EXISTS baseline (clip_id TEXT PRIMARY KEY, risk_mean REAL, risk_count INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS changes (id INTEGER PRIMARY KEY AUTOINCREMENT, clip_id TEXT NOT NULL,
    labeller TEXT NOT NULL, kind TEXT NOT NULL, value TEXT NOT NULL, created_s REAL NOT NULL);
"""


@dataclass(frozen=True, slots=True)
class Aggregate:
    """The average of a clip's ratings.

    Attributes:
        risk_mean: Mean rating 1..5, ``None`` without any.
        risk_count: Number of ratings (baseline ratings + labellers).
        votes: Each labeller's current rating.
        baseline_count: Ratings ``label.txt`` held before the app's first vote.
    """

    risk_mean: float | None
    risk_count: int
    votes: dict[str, int]
    baseline_count: int


class VoteStore:
    """The votes database of one dataset.

    Args:
        path: SQLite file (created with its tables when missing).
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()  # one writer at a time in this process: no busy waiting
        self._local = threading.local()
        with self._connect() as con:
            con.execute("PRAGMA journal_mode=WAL")
            con.executescript(_SCHEMA)

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        # One connection per thread, kept open: opening and closing the last connection of a WAL
        # database checkpoints it every time (~10 ms per request).
        con = getattr(self._local, "con", None)
        if con is None:
            con = self._local.con = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            con.execute("PRAGMA busy_timeout=60000")
        yield con

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        with self._lock, self._connect() as con:
            con.execute("BEGIN IMMEDIATE")
            try:
                yield con
            except BaseException:
                con.execute("ROLLBACK")
                raise
            con.execute("COMMIT")

    # -- ratings ----------------------------------------------------------------------------

    def rate(self, folder: Path, labeller: str, rating: int) -> Aggregate:
        """Record ``labeller``'s rating of the clip in ``folder`` and rewrite its ``label.txt``."""
        clip_id = folder.name
        with self._write() as con:
            if con.execute("SELECT 1 FROM baseline WHERE clip_id = ?", (clip_id,)).fetchone() is None:
                old = label_files.read_labels(folder)
                con.execute("INSERT INTO baseline VALUES (?, ?, ?)", (clip_id, old.risk_mean, old.risk_count))
            con.execute("INSERT INTO votes (clip_id, labeller, rating, created_s) VALUES (?, ?, ?, ?)",
                        (clip_id, labeller, int(rating), time.time()))
            agg = self._aggregate(con, clip_id)
            text = label_files.format_label_text(Labels(risk_mean=agg.risk_mean, risk_count=agg.risk_count))
            write_text(folder / label_files.LABEL_FILE, text or "")
            if not (folder / label_files.IGNORE_FILE).exists():  # as the original's first score save
                write_text(folder / label_files.IGNORE_FILE, "0\n")
        return agg

    def _aggregate(self, con: sqlite3.Connection, clip_id: str) -> Aggregate:
        rows = con.execute("SELECT labeller, rating FROM votes WHERE id IN "
                           "(SELECT MAX(id) FROM votes WHERE clip_id = ? GROUP BY labeller)", (clip_id,)).fetchall()
        votes = {labeller: int(rating) for labeller, rating in sorted(rows)}
        base = con.execute("SELECT risk_mean, risk_count FROM baseline WHERE clip_id = ?", (clip_id,)).fetchone()
        base_mean, base_count = (base[0], int(base[1])) if base is not None and base[0] is not None else (0.0, 0)
        count = base_count + len(votes)
        if count == 0:
            return Aggregate(None, 0, votes, 0)
        mean = (base_mean * base_count + sum(votes.values())) / count
        return Aggregate(mean, count, votes, base_count)

    def aggregate(self, clip_id: str) -> Aggregate:
        """The current average of one clip (no baseline before its first vote through the app)."""
        with self._connect() as con:
            return self._aggregate(con, clip_id)

    def voted_clips(self, labeller: str) -> set[str]:
        """Clips ``labeller`` has rated."""
        with self._connect() as con:
            return {r[0] for r in con.execute("SELECT DISTINCT clip_id FROM votes WHERE labeller = ?", (labeller,))}

    def labellers(self) -> dict[str, list[str]]:
        """Clip id -> labellers who rated it."""
        out: dict[str, list[str]] = {}
        with self._connect() as con:
            for clip_id, labeller in con.execute("SELECT DISTINCT clip_id, labeller FROM votes ORDER BY labeller"):
                out.setdefault(clip_id, []).append(labeller)
        return out

    def history(self, clip_id: str, limit: int = 200) -> list[dict[str, Any]]:
        """The clip's latest ratings, ignore and trim changes, newest first."""
        with self._connect() as con:
            rows = [{"id": i, "labeller": who, "kind": "rating", "value": r, "created_s": t} for i, who, r, t in
                    con.execute("SELECT id, labeller, rating, created_s FROM votes WHERE clip_id = ? "
                                "ORDER BY id DESC LIMIT ?", (clip_id, limit))]
            rows += [{"id": i, "labeller": who, "kind": k, "value": json.loads(v), "created_s": t} for i, who, k, v, t in
                     con.execute("SELECT id, labeller, kind, value, created_s FROM changes WHERE clip_id = ? "
                                 "ORDER BY id DESC LIMIT ?", (clip_id, limit))]
        return sorted(rows, key=lambda r: -r["created_s"])[:limit]

    def count_votes(self) -> int:
        """Number of ratings recorded (history included)."""
        with self._connect() as con:
            return int(con.execute("SELECT COUNT(*) FROM votes").fetchone()[0])

    # -- ignore and trim --------------------------------------------------------------------

    def set_ignored(self, folder: Path, labeller: str, ignored: bool) -> None:
        """Write ``ignore.txt`` (``1`` or ``0``) and record the change."""
        with self._write() as con:
            self._change(con, folder.name, labeller, "ignore", bool(ignored))
            write_text(folder / label_files.IGNORE_FILE, "1\n" if ignored else "0\n")

    def set_trim(self, folder: Path, labeller: str, kept: tuple[int, int] | None) -> None:
        """Keep frames ``kept`` (first, last; ``None`` = all) in ``metadata.txt`` and record the change."""
        with self._write() as con:
            metadata = with_trim(label_files.read_metadata(folder), kept)
            trim_range(metadata, path=folder / label_files.METADATA_FILE)
            self._change(con, folder.name, labeller, "trim", None if kept is None else list(kept))
            write_text(folder / label_files.METADATA_FILE, json.dumps(metadata) + "\n")

    @staticmethod
    def _change(con: sqlite3.Connection, clip_id: str, labeller: str, kind: str, value: Any) -> None:
        con.execute("INSERT INTO changes (clip_id, labeller, kind, value, created_s) VALUES (?, ?, ?, ?, ?)",
                    (clip_id, labeller, kind, json.dumps(value), time.time()))
