"""Fixtures of the tensorize tests: stores written from synthetic or hand-built clips."""

from __future__ import annotations

import pytest

from fixtures.store_synthetic import NODE_KINDS, RELATION_COLORS, RELATIONS
from roadscene2vec.store import ExtractionInfo, FeatureSpec, StoreWriter


@pytest.fixture
def write_store(tmp_path):
    """``write_store(clips, chunk=…) -> root``: a store holding ``clips`` in parts of ``chunk``."""
    counter = iter(range(10**6))

    def _write(clips, *, chunk: int = 4):
        root = tmp_path / f"store{next(counter)}"
        info = ExtractionInfo(
            config={"ego_kind": "ego"}, sha256="c" * 64, rules="default",
            node_kinds=NODE_KINDS, relations=RELATIONS, relation_colors=RELATION_COLORS,
        )  # fmt: skip
        with StoreWriter.open(root, extraction=info, feature_spec=FeatureSpec.one_hot(NODE_KINDS)) as writer:
            for start in range(0, len(clips), chunk):
                writer.write(clips[start : start + chunk])
        return root

    return _write
