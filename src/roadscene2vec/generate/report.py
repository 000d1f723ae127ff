"""What a generation run produced: one outcome per clip and the label balance."""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.types import OUTCOMES, outcome_class

__all__ = ["OUTCOMES", "ClipOutcome", "GenerateReport", "outcome_class"]


@dataclass(frozen=True, slots=True)
class ClipOutcome:
    """Result of one clip (small and picklable: it crosses process boundaries).

    Attributes:
        number: Clip number.
        clip_id: Folder name.
        scenario: Scenario name.
        status: ``"written"``, ``"existing"`` (already on disk, skipped) or ``"failed"``.
        severity: Injected severity 0..3.
        injection: Injection kind (``""`` for none).
        risk_score: Score 1..5 (``None`` for existing or failed clips).
        collision: SUMO-confirmed ego collision.
        seconds: Wall time spent on the clip [s].
        error: Failure message.
    """

    number: int
    clip_id: str
    scenario: str
    status: str
    severity: int = 0
    injection: str = ""
    risk_score: float | None = None
    collision: bool | None = None
    seconds: float = 0.0
    error: str = ""

    @property
    def outcome(self) -> str:
        """Outcome class (see :data:`OUTCOMES`)."""
        return outcome_class(self.risk_score, self.collision)


@dataclass(frozen=True, slots=True)
class GenerateReport:
    """Summary of a run.

    Attributes:
        out_dir: Dataset folder.
        outcomes: One per requested clip, in clip-number order.
        elapsed_s: Wall time of the run [s].
    """

    out_dir: Path
    outcomes: tuple[ClipOutcome, ...] = field(default=())
    elapsed_s: float = 0.0

    def count(self, status: str) -> int:
        """Number of clips with ``status``."""
        return sum(1 for o in self.outcomes if o.status == status)

    @property
    def failed(self) -> tuple[ClipOutcome, ...]:
        """Clips that could not be generated."""
        return tuple(o for o in self.outcomes if o.status == "failed")

    def label_balance(self) -> dict[str, dict[str, int]]:
        """Clips written in this run: scenario -> outcome class -> count (plus ``"all"``)."""
        table: dict[str, Counter] = {}
        for o in self.outcomes:
            if o.status == "written":
                table.setdefault(o.scenario, Counter())[o.outcome] += 1
                table.setdefault("all", Counter())[o.outcome] += 1
        return {scenario: {k: counts.get(k, 0) for k in OUTCOMES} for scenario, counts in table.items()}

    @property
    def clips_per_minute(self) -> float:
        """Written clips per minute of wall time."""
        return 60.0 * self.count("written") / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def to_json(self) -> dict[str, Any]:
        """JSON-compatible summary."""
        return {
            "out_dir": str(self.out_dir),
            "written": self.count("written"),
            "existing": self.count("existing"),
            "failed": self.count("failed"),
            "elapsed_s": round(self.elapsed_s, 3),
            "clips_per_minute": round(self.clips_per_minute, 2),
            "label_balance": self.label_balance(),
            "outcomes": [asdict(o) for o in self.outcomes],
        }
