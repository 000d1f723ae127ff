"""Run mutated inputs through the library and sort the results: accepted, refused cleanly, or raw.

A clean refusal is a :class:`~roadscene2vec.errors.RoadScene2VecError` whose message names the
file (or folder) it blames; anything else escaping (``OverflowError``, ``RecursionError``,
``ArrowInvalid``...) is a raw traceback, which the fuzz suite requires to be zero.
"""

from __future__ import annotations

import random
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.errors import RoadScene2VecError


@dataclass
class Tally:
    """Counts of a fuzz run, and the first raw tracebacks for the report."""

    tried: int = 0
    accepted: int = 0
    refused: int = 0
    raw: int = 0
    unnamed: int = 0
    kinds: Counter = field(default_factory=Counter)
    raw_examples: list[str] = field(default_factory=list)

    def add(self, other: Tally) -> None:
        """Add the counts of ``other``."""
        self.tried += other.tried
        self.accepted += other.accepted
        self.refused += other.refused
        self.raw += other.raw
        self.unnamed += other.unnamed
        self.kinds.update(other.kinds)
        self.raw_examples += other.raw_examples[: max(0, 10 - len(self.raw_examples))]


def attempt(tally: Tally, kind: str, names: tuple[str, ...], call: Callable[[], Any]) -> Any:
    """Run ``call``; count it as accepted, refused (typed error naming one of ``names``) or raw."""
    tally.tried += 1
    tally.kinds[kind] += 1
    try:
        result = call()
    except RoadScene2VecError as exc:
        tally.refused += 1
        text = str(exc)
        if not any(name in text for name in names):
            tally.unnamed += 1
            if len(tally.raw_examples) < 10:
                tally.raw_examples.append(f"[{kind}] unnamed: {type(exc).__name__}: {text[:300]}")
        return None
    except Exception as exc:  # the very thing counted: anything that is not ours
        tally.raw += 1
        if len(tally.raw_examples) < 10:
            tb = "".join(traceback.format_exception(exc)[-3:])
            tally.raw_examples.append(f"[{kind}] {type(exc).__name__}: {str(exc)[:200]}\n{tb[-1200:]}")
        return None
    tally.accepted += 1
    return result


def fuzz_clips(work: Path, count: int, seed: int = 0) -> tuple[Tally, list[Path]]:
    """Mutate ``count`` clip folders and run each through the extraction's per-clip work.

    Returns:
        The tally, and the mutated folders (for a mixed-folder extraction afterwards).
    """
    import clip_mutations

    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.work import process_folder

    config = load_extraction_config(None)
    seeds = clip_mutations.seed_clips(work / "seeds")
    rng = random.Random(seed)
    tally, folders = Tally(), []
    for i in range(count):
        source = seeds[i % len(seeds)]
        target = work / "mutants" / f"{10_000 + i}_mutant"
        kind = clip_mutations.mutate_clip(source, target, rng)
        folders.append(target)
        attempt(tally, f"clip {kind}", (str(target),),
                lambda t=target: process_folder(str(t), config, skip_errors=False, prepare=True))  # fmt: skip
    return tally, folders
