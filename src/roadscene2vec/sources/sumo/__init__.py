"""SUMO adapter: road networks, scenarios, risk injection and the ``SumoSimulator``."""

from roadscene2vec.sources.sumo.network import NetworkSpec, build_network, resolve_cache_dir
from roadscene2vec.sources.sumo.simulator import SumoSimulator

__all__ = ["NetworkSpec", "SumoSimulator", "build_network", "resolve_cache_dir"]
