"""`GraphExtractor`: frames in, :class:`~roadscene2vec.types.graph.GraphBatch` out."""

from __future__ import annotations

from collections.abc import Sequence

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.compat import CompatRules
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.default_rules import DefaultRules
from roadscene2vec.extract.relations.pairs import DEFAULT_PAIR_BUDGET
from roadscene2vec.extract.subsample import subsample
from roadscene2vec.extract.tables import RuleTables
from roadscene2vec.types import Clip, Frame
from roadscene2vec.types.graph import GraphBatch


class GraphExtractor:
    """Extracts scene graphs with one config's rule set, vectorised over all frames at once.

    Args:
        config: Extraction config (``rules`` selects the default or compat rule set).
        pair_budget: Most actor pairs the rules take at once (default rules: frames with more
            pairs are swept sparsely; compat: their pairs are taken in blocks; the results are
            identical): bounds the memory of crowded frames.

    Example:
        >>> from roadscene2vec.extract import GraphExtractor, load_extraction_config
        >>> extractor = GraphExtractor(load_extraction_config())
        >>> graphs = extractor.extract_clip(clip)  # doctest: +SKIP
    """

    def __init__(self, config: ExtractionConfig, *, pair_budget: int = DEFAULT_PAIR_BUDGET) -> None:
        if not isinstance(config, ExtractionConfig):
            raise ConfigError(f"GraphExtractor: expected an ExtractionConfig, found {type(config).__name__}")
        if isinstance(pair_budget, bool) or not isinstance(pair_budget, int) or pair_budget < 1:
            raise ConfigError(f"GraphExtractor: pair_budget: expected an integer >= 1, found {pair_budget!r}")
        self.config = config
        self.tables = RuleTables.build(config)
        self._rules: CompatRules | DefaultRules
        if config.rules == "compat":
            self._rules = CompatRules(config, self.tables, pair_budget=pair_budget)
        else:
            self._rules = DefaultRules(config, self.tables, pair_budget=pair_budget)
        self._sha = config.sha256

    def batch(self, frames: Sequence[Frame], *, clip_id: str | None = None) -> FrameBatch:
        """The :class:`FrameBatch` of ``frames`` for this config (for :meth:`extract_batch`)."""
        return FrameBatch.from_frames(frames, self.config, clip_id=clip_id)

    def extract_frames(self, frames: Sequence[Frame]) -> GraphBatch:
        """Graphs of ``frames`` (all of them, in order)."""
        return self.extract_batch(self.batch(frames))

    def extract_clip(self, clip: Clip) -> GraphBatch:
        """Graphs of a clip's frames, subsampled by ``frames_limit`` as the original does."""
        frames = subsample(clip.frames, self.config.frames_limit)
        return self.extract_batch(self.batch(frames, clip_id=clip.clip_id))

    def extract_batch(self, batch: FrameBatch) -> GraphBatch:
        """Graphs of a prebuilt :class:`FrameBatch` (the hot path).

        Raises:
            ConfigError: ``batch`` was built with another config.
            roadscene2vec.errors.SceneGraphError: Compat meets the original's fatal cases.
        """
        if batch.config_sha256 != self._sha:
            raise ConfigError(
                f"FrameBatch was built with config {batch.config_sha256[:12]} but this extractor uses "
                f"{self._sha[:12]}; build it with GraphExtractor.batch()"
            )
        return self._rules.extract(batch)
