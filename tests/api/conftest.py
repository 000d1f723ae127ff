"""Fixtures: a tiny SUMO dataset (images off), its store and a model trained on it for 2 epochs."""

from __future__ import annotations

from pathlib import Path

import pytest

from fixtures.tiny_model import TINY_MODEL


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory) -> Path:
    """8 highway clips of 3 s at 5 Hz, half of them risky; no images."""
    from roadscene2vec.generate.config import GenerateConfig
    from roadscene2vec.generate.runner import generate_dataset

    out = tmp_path_factory.mktemp("api") / "data"
    generate_dataset(GenerateConfig(out_dir=out, simulator="sumo", scenarios=("highway-lanechange",), clips=8,
                                    seed=0, workers=1, images=False, topdown=False, duration_s=3.0, fps_hz=5.0))
    return out


@pytest.fixture(scope="session")
def tiny_store(tiny_dataset) -> Path:
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import ExtractOptions, extract_dataset

    out = tiny_dataset.parent / "store"
    extract_dataset(tiny_dataset, out, load_extraction_config(), ExtractOptions(include_ignored=True))
    return out


@pytest.fixture(scope="session")
def tiny_run(tiny_store) -> Path:
    """Run folder of an MRGCN (SAGPool, LSTM attention) trained with ``train.fit.fit``."""
    from roadscene2vec.train import fit, load_train_config

    config = load_train_config(Path(__file__).parents[2] / "configs" / "train-risk.yaml", TINY_MODEL).config
    out = tiny_store.parent / "run"
    fit(config, tiny_store, output_dir=out, write_report_files=False)
    return out
