"""``rs2v inspect``'s extraction checks: report what ``rs2v extract`` would refuse, not only what reads.

A clip can read fine and still fail later: a value that breaks the plausibility limits, an
extraction rule, or the conversion to the store's tables. Each loaded clip goes through the same
per-clip work as an extraction (:func:`~roadscene2vec.store.workers.process_folder` with
``prepare=True``), nothing written; a refused clip moves to the skipped list with the reason.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from roadscene2vec.sources.dataset import DatasetLoad, SkippedClip


def apply_extraction_checks(load: DatasetLoad, config: Any | None = None) -> DatasetLoad:
    """Run each clip of ``load`` through extraction; move the refused ones to ``skipped``.

    Args:
        load: A loaded dataset (``sources.load_dataset``).
        config: Extraction config (default: the default rules).

    Returns:
        A new :class:`DatasetLoad` with the refused clips in ``skipped`` (reason prefixed
        ``"extraction: "``).
    """
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.work import process_folder

    config = config or load_extraction_config(None)
    kept, refused = [], []
    for clip in load.clips:
        folder = Path(load.root) / clip.clip_id
        outcome = process_folder(str(folder), config, include_ignored=True, skip_errors=True, prepare=True)
        if outcome.skip is not None and not outcome.skip.reason.startswith("no frames"):
            refused.append(SkippedClip(clip.clip_id, folder, f"extraction: {outcome.skip.reason}"))
        else:
            kept.append(clip)
    return DatasetLoad(root=load.root, clips=kept, skipped=[*load.skipped, *refused],
                       layouts={k: v for k, v in load.layouts.items() if k in {c.clip_id for c in kept}},
                       notes=load.notes)  # fmt: skip
