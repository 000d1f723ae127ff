"""SUMO scenarios by name."""

from roadscene2vec.sources.sumo.scenarios.base import Scenario, ScenarioRun
from roadscene2vec.sources.sumo.scenarios.highway import HighwayLaneChange
from roadscene2vec.sources.sumo.scenarios.urban import Urban
from roadscene2vec.types.actor import EGO_ID

#: Scenario classes by name.
SCENARIOS: dict[str, type[Scenario]] = {
    HighwayLaneChange.name: HighwayLaneChange,
    Urban.name: Urban,
}

__all__ = ["EGO_ID", "SCENARIOS", "HighwayLaneChange", "Scenario", "ScenarioRun", "Urban"]
