"""Static facts of a SUMO network, read once per network file with ``sumolib``.

:class:`NetInfo` carries the :class:`~roadscene2vec.types.road.RoadMap` for the renderers (lanes
with markings, sidewalks, crossings, junction outlines), the per-edge lane bookkeeping the state
reader needs, the traffic-light approaches and the signs.

SUMO has no signs, so they are placed from the network (documented for users):

* a speed-limit sign on the right of every edge carrying vehicles, 15 m after its start (and
  every 600 m on long edges), showing the lane speed in km/h rounded to 5;
* at unsignalised junctions a stop sign on every approach whose connections must stop
  (``priority_stop``/``allway_stop`` junctions) and a yield sign on every minor approach of a
  ``priority`` junction, 2 m before the stop line, on the right.

Traffic lights are one pole per signalised approach (incoming edge), at the stop line on the
right, facing the approaching traffic.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadscene2vec.types import LaneMarking, Sign, SignKind
from roadscene2vec.types.road import LaneShape, RoadMap

#: The vehicle class that marks a lane as a driving lane.
DRIVING_CLASS = "passenger"
_SIGN_SIDE_M = 1.0
_SPEED_SIGN_EVERY_M = 600.0


@dataclass(frozen=True, slots=True, eq=False)
class EdgeInfo:
    """Lane bookkeeping of one edge.

    Attributes:
        edge_id: SUMO edge id.
        road_id: Stable integer id of the edge (index in the sorted edge ids).
        drive_lanes: SUMO indices of the driving lanes, right to left (SUMO index 0 is rightmost).
        lane_shapes: ``[K, 2]`` centre line [m] per SUMO lane index.
        lane_widths_m: Width [m] per SUMO lane index.
        speed_mps: Speed limit [m/s].
        length_m: Length [m].
        internal: The edge lies inside a junction.
    """

    edge_id: str
    road_id: int
    drive_lanes: tuple[int, ...]
    lane_shapes: tuple[np.ndarray, ...]
    lane_widths_m: tuple[float, ...]
    speed_mps: float
    length_m: float
    internal: bool

    def relative_index(self, sumo_index: int) -> int | None:
        """Our lane index (0 = leftmost driving lane) of a SUMO lane index, ``None`` if not driving."""
        if sumo_index not in self.drive_lanes:
            return None
        return len(self.drive_lanes) - 1 - self.drive_lanes.index(sumo_index)


@dataclass(frozen=True, slots=True)
class LightApproach:
    """A traffic-light pole facing one incoming edge.

    Attributes:
        light_id: ``"<tls>:<edge>"``.
        tls_id: SUMO traffic-light id.
        edge_id: The incoming edge it faces.
        position_m: Pole base ``(x, y, 0)`` [m].
        heading_rad: Direction the light faces (against the traffic) [rad].
        link_indices: Signal indices of the edge's straight (else all) vehicle connections.
    """

    light_id: str
    tls_id: str
    edge_id: str
    position_m: tuple[float, float, float]
    heading_rad: float
    link_indices: tuple[int, ...]


@dataclass(frozen=True, slots=True, eq=False)
class NetInfo:
    """Everything static the simulator needs about one network file."""

    path: Path
    road_map: RoadMap
    edges: dict[str, EdgeInfo]
    lights: tuple[LightApproach, ...]
    signs: tuple[Sign, ...]
    road_ids: dict[str, int]


_ARC_CACHE: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, list[float]]] = {}


def _arc(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Segments, segment lengths and cumulative lengths of a polyline, cached by identity.

    The cache keeps a reference to the array, so its id cannot be reused while cached.
    """
    found = _ARC_CACHE.get(id(shape))
    if found is None or found[0] is not shape:
        seg = np.diff(shape, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        cum = [0.0, *np.cumsum(lengths).tolist()]
        if len(_ARC_CACHE) > 4096:
            _ARC_CACHE.clear()
        found = (shape, seg, lengths, cum)
        _ARC_CACHE[id(shape)] = found
    return found[1], found[2], found[3]


def point_along(shape: np.ndarray, s_m: float) -> tuple[np.ndarray, float]:
    """Point ``(x, y)`` [m] at arc length ``s_m`` along a polyline (clamped) and its heading [rad].

    Arc lengths are cached per array (lane shapes of a :class:`NetInfo` are reused every frame).
    """
    seg, lengths, cum_list = _arc(shape)
    s = min(max(s_m, 0.0), cum_list[-1])
    i = min(bisect.bisect_right(cum_list, s) - 1, len(seg) - 1)
    frac = 0.0 if lengths[i] == 0 else (s - cum_list[i]) / lengths[i]
    return shape[i] + frac * seg[i], math.atan2(seg[i, 1], seg[i, 0])


def _right_of(point: np.ndarray, heading: float, offset_m: float) -> np.ndarray:
    return point + offset_m * np.array([math.sin(heading), -math.cos(heading)])


def _lane_shapes(edge, sidewalk_ids: set[str], opposite: bool) -> list[LaneShape]:
    lanes = edge.getLanes()
    drive = [ln for ln in lanes if ln.allows(DRIVING_CLASS)]
    out = []
    for lane in lanes:
        line = np.asarray(lane.getShape(), dtype=np.float64)[:, :2]
        if len(line) < 2:
            continue
        if lane.getID() in sidewalk_ids:
            out.append(LaneShape(lane.getID(), line, lane.getWidth(), LaneMarking.NONE, LaneMarking.NONE, is_sidewalk=True))
            continue
        if lane not in drive:
            out.append(LaneShape(lane.getID(), line, lane.getWidth(), LaneMarking.NONE, LaneMarking.NONE))
            continue
        pos = drive.index(lane)  # 0 = rightmost driving lane
        right = LaneMarking.SOLID if pos == 0 else LaneMarking.BROKEN
        if pos == len(drive) - 1:
            left = LaneMarking.SOLID_SOLID if opposite else LaneMarking.SOLID
        else:
            left = LaneMarking.BROKEN
        out.append(LaneShape(lane.getID(), line, lane.getWidth(), left, right))
    return out


def _sign_point(edge, at_end: bool, distance_m: float) -> tuple[tuple[float, float, float], float]:
    outer = edge.getLanes()[0]
    shape = np.asarray(outer.getShape(), dtype=np.float64)[:, :2]
    length = outer.getLength()
    # distance_m is measured back from the end (at_end) or from the start
    point, heading = point_along(shape, length - distance_m if at_end else distance_m)
    base = _right_of(point, heading, 0.5 * outer.getWidth() + _SIGN_SIDE_M)
    return (float(base[0]), float(base[1]), 0.0), heading


def _junction_signs(edge) -> Sign | None:
    states = set()
    for conns in edge.getOutgoing().values():
        for conn in conns:
            if conn.getFromLane().allows(DRIVING_CLASS) and conn.getTLSID() == "":
                states.add(conn.getState())
    kind = SignKind.STOP if states & {"s", "w"} else SignKind.YIELD if "m" in states else None
    if kind is None:
        return None
    position, heading = _sign_point(edge, at_end=True, distance_m=2.0)
    name = "Stop" if kind is SignKind.STOP else "Yield"
    return Sign(f"{kind.value}:{edge.getID()}", position, kind, None, heading + math.pi, name)


def _speed_signs(edge) -> list[Sign]:
    drive = [ln for ln in edge.getLanes() if ln.allows(DRIVING_CLASS)]
    if not drive or edge.getLength() < 40.0:
        return []
    kmh = 5.0 * round(drive[0].getSpeed() * 3.6 / 5.0)
    signs = []
    s = 15.0
    while s < edge.getLength() - 10.0:
        position, heading = _sign_point(edge, at_end=False, distance_m=s)
        signs.append(
            Sign(f"speed:{edge.getID()}:{int(s)}", position, SignKind.SPEED_LIMIT, kmh, heading + math.pi,
                 f"Speed Limit {int(kmh)}")
        )
        s += _SPEED_SIGN_EVERY_M
    return signs


def _lights(edge) -> list[LightApproach]:
    by_tls: dict[str, list[tuple[int, str]]] = {}
    for conns in edge.getOutgoing().values():
        for conn in conns:
            if conn.getTLSID() and conn.getFromLane().allows(DRIVING_CLASS):
                by_tls.setdefault(conn.getTLSID(), []).append((conn.getTLLinkIndex(), conn.getDirection()))
    out = []
    for tls, links in sorted(by_tls.items()):
        straight = sorted({i for i, d in links if d == "s"}) or sorted({i for i, _ in links})
        position, heading = _sign_point(edge, at_end=True, distance_m=0.5)
        out.append(LightApproach(f"{tls}:{edge.getID()}", tls, edge.getID(), position, heading + math.pi, tuple(straight)))
    return out


@functools.lru_cache(maxsize=16)
def load_net_info(path: str | Path) -> NetInfo:
    """Read a network file once per process (cached by path; files in the cache never change)."""
    import sumolib

    net = sumolib.net.readNet(str(path), withInternal=True, withPedestrianConnections=True)
    all_edges = sorted(e.getID() for e in net.getEdges(withInternal=True))
    road_ids = {edge_id: i for i, edge_id in enumerate(all_edges)}
    edges: dict[str, EdgeInfo] = {}
    shapes: list[LaneShape] = []
    lights: list[LightApproach] = []
    signs: list[Sign] = []
    node_pairs = {(e.getFromNode().getID(), e.getToNode().getID()) for e in net.getEdges(withInternal=False)}
    for edge in net.getEdges(withInternal=True):
        function = edge.getFunction()
        lanes = edge.getLanes()
        drive = tuple(ln.getIndex() for ln in lanes if ln.allows(DRIVING_CLASS))
        if function in ("", "internal") and drive:
            edges[edge.getID()] = EdgeInfo(
                edge_id=edge.getID(),
                road_id=road_ids[edge.getID()],
                drive_lanes=drive,
                lane_shapes=tuple(np.asarray(ln.getShape(), dtype=np.float64)[:, :2] for ln in lanes),
                lane_widths_m=tuple(float(ln.getWidth()) for ln in lanes),
                speed_mps=float(lanes[drive[0]].getSpeed()),
                length_m=float(edge.getLength()),
                internal=function == "internal",
            )
        if function == "crossing":
            for lane in lanes:
                line = np.asarray(lane.getShape(), dtype=np.float64)[:, :2]
                shapes.append(LaneShape(lane.getID(), line, lane.getWidth(), LaneMarking.NONE,
                                        LaneMarking.NONE, is_crossing=True))
        if function != "":
            continue
        sidewalk_ids = {ln.getID() for ln in lanes if ln.getPermissions() == {"pedestrian"}}
        opposite = (edge.getToNode().getID(), edge.getFromNode().getID()) in node_pairs
        shapes.extend(_lane_shapes(edge, sidewalk_ids, opposite))
        if drive:
            signs.extend(_speed_signs(edge))
            to_node = edge.getToNode()
            if to_node.getType() in ("traffic_light", "traffic_light_right_on_red"):
                lights.extend(_lights(edge))
            elif to_node.getType() not in ("dead_end",):
                sign = _junction_signs(edge)
                if sign is not None:
                    signs.append(sign)
    junctions = []
    for node in net.getNodes():
        shape = np.asarray(node.getShape(), dtype=np.float64)
        if node.getType() != "dead_end" and shape.ndim == 2 and len(shape) >= 3:
            junctions.append(shape[:, :2])
    return NetInfo(
        path=Path(path),
        road_map=RoadMap(lanes=tuple(shapes), junctions_m=tuple(junctions)),
        edges=edges,
        lights=tuple(lights),
        signs=tuple(signs),
        road_ids=road_ids,
    )
