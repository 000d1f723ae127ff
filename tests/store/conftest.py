"""Fixtures of the store tests: a vocabulary and a writer factory over synthetic clips."""

from __future__ import annotations

import pytest

from fixtures.store_synthetic import NODE_KINDS, RELATION_COLORS, RELATIONS
from roadscene2vec.store import ExtractionInfo, FeatureSpec, StoreWriter


def make_info(sha: str = "a" * 64) -> ExtractionInfo:
    """Extraction info of the synthetic vocabulary."""
    return ExtractionInfo(
        config={"rules": "default", "ego_kind": "ego"},
        sha256=sha,
        rules="default",
        node_kinds=NODE_KINDS,
        relations=RELATIONS,
        relation_colors=RELATION_COLORS,
    )


@pytest.fixture
def open_writer():
    """``open_writer(root, **kw)`` opens a StoreWriter with the synthetic vocabulary."""

    def _open(root, *, sha: str = "a" * 64, spec: FeatureSpec | None = None, **kwargs):
        return StoreWriter.open(
            root, extraction=make_info(sha), feature_spec=spec or FeatureSpec.one_hot(NODE_KINDS), **kwargs
        )

    return _open
