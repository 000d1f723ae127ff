"""Shared fixtures: one network cache per test session, one simulator."""

from __future__ import annotations

import pytest

from roadscene2vec.sources.sumo import SumoSimulator


@pytest.fixture(scope="session")
def sumo_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("sumo-cache")


@pytest.fixture(scope="session")
def simulator(sumo_cache):
    return SumoSimulator(cache_dir=sumo_cache)
