"""highway-env as a second clip simulator (optional extra ``highway``); see :mod:`.simulator`."""

from roadscene2vec.sources.highway_env.config import HighwayEnvConfig
from roadscene2vec.sources.highway_env.simulator import SCENARIOS, HighwayEnvSimulator
from roadscene2vec.sources.highway_env.state import (
    frame_from_road,
    to_world_heading,
    to_world_xy,
    vehicle_to_actor,
)

__all__ = [
    "SCENARIOS",
    "HighwayEnvConfig",
    "HighwayEnvSimulator",
    "frame_from_road",
    "to_world_heading",
    "to_world_xy",
    "vehicle_to_actor",
]
