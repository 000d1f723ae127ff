"""One relation rule per module: proximity, directional sectors, lane belonging, lane order."""

from roadscene2vec.extract.relations.directional import compat_angles_deg, sector_relation
from roadscene2vec.extract.relations.lanes import LaneAssignment, assign_lanes, compat_lane_rows
from roadscene2vec.extract.relations.lateral import lateral_relation
from roadscene2vec.extract.relations.proximity import compat_proximity_relation, proximity_relation

__all__ = [
    "LaneAssignment",
    "assign_lanes",
    "compat_angles_deg",
    "compat_lane_rows",
    "compat_proximity_relation",
    "lateral_relation",
    "proximity_relation",
    "sector_relation",
]
