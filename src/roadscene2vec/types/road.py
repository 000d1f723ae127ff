"""Static road geometry of a scenario (lane polygons and markings), used for rendering.

Simulators that know their map (SUMO, highway-env, CARLA) provide a :class:`RoadMap`; the camera
and bird's-eye renderers draw it. World frame, metres (see :mod:`roadscene2vec.types.actor`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types.kinds import LaneMarking


@dataclass(frozen=True, slots=True, eq=False)
class LaneShape:
    """One lane as a centre polyline with a width.

    Attributes:
        lane_id: Source lane identifier (``"edge0_1"`` for SUMO).
        centerline_m: ``[K, 2]`` float64 polyline ``(x, y)`` [m], K >= 2, in driving direction.
        width_m: Lane width [m].
        left_marking: Marking painted on the left border (seen in driving direction).
        right_marking: Marking painted on the right border.
        is_sidewalk: The lane is a footpath (drawn in pavement grey, no markings).
        is_crossing: The lane is a pedestrian crossing (drawn as zebra stripes).
    """

    lane_id: str
    centerline_m: np.ndarray
    width_m: float
    left_marking: LaneMarking = LaneMarking.BROKEN
    right_marking: LaneMarking = LaneMarking.BROKEN
    is_sidewalk: bool = False
    is_crossing: bool = False

    def __post_init__(self) -> None:
        line = np.asarray(self.centerline_m, dtype=np.float64)
        if line.ndim != 2 or line.shape[1] != 2 or line.shape[0] < 2:
            raise ValidationError(
                f"LaneShape({self.lane_id!r}).centerline_m: expected [K>=2, 2], found {line.shape}"
            )
        if not np.isfinite(line).all():
            raise ValidationError(f"LaneShape({self.lane_id!r}).centerline_m: non-finite coordinates")
        if not float(self.width_m) > 0:
            raise ValidationError(f"LaneShape({self.lane_id!r}).width_m: expected > 0, found {self.width_m!r}")
        object.__setattr__(self, "centerline_m", line)
        object.__setattr__(self, "width_m", float(self.width_m))


@dataclass(frozen=True, slots=True, eq=False)
class RoadMap:
    """All lanes of a scenario plus the junction areas between them.

    Attributes:
        lanes: Lane shapes.
        junctions_m: Junction outlines, each a ``[K, 2]`` polygon [m] drawn as plain asphalt.
    """

    lanes: tuple[LaneShape, ...]
    junctions_m: tuple[np.ndarray, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "lanes", tuple(self.lanes))
        polys = tuple(np.asarray(p, dtype=np.float64) for p in self.junctions_m)
        for p in polys:
            if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
                raise ValidationError(f"RoadMap.junctions_m: expected [K>=3, 2] polygons, found {p.shape}")
        object.__setattr__(self, "junctions_m", polys)
