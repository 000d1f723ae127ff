"""Fixtures of the extraction tests: the two presets and their extractors (built once)."""

from __future__ import annotations

import pytest

from roadscene2vec.extract import GraphExtractor, load_extraction_config


@pytest.fixture(scope="session")
def default_config():
    return load_extraction_config()


@pytest.fixture(scope="session")
def compat_config():
    return load_extraction_config(rules="compat")


@pytest.fixture(scope="session")
def default_extractor(default_config):
    return GraphExtractor(default_config)


@pytest.fixture(scope="session")
def compat_extractor(compat_config):
    return GraphExtractor(compat_config)
