"""Road surface and markings as flat ground polygons, built once per :class:`RoadMap`.

Every lane becomes asphalt (or pavement for sidewalks), cut into pieces of at most
:data:`CHUNK_M` so the renderers can skip what is out of view. Markings follow
``LaneShape.left_marking``/``right_marking``: solid lines are thin strips, broken lines are dashes
of :data:`DASH_M` every :data:`DASH_PERIOD_M` measured along the lane from its first point, so the
dashes are fixed to the world and move past as the ego drives. A border shared by two lanes is
painted once (solid wins over broken). Crossings get zebra stripes, junctions plain asphalt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.render import palette
from roadscene2vec.render.palette import stable_bytes
from roadscene2vec.types.kinds import LaneMarking
from roadscene2vec.types.road import RoadMap

CHUNK_M = 30.0
LINE_WIDTH_M = 0.15
DOUBLE_GAP_M = 0.12
DASH_M, DASH_PERIOD_M = 3.0, 12.0
ZEBRA_M, ZEBRA_PERIOD_M = 0.5, 1.0
KERB_WIDTH_M = 0.2

# Paint layers, drawn in this order.
SIDEWALK, JUNCTION, ASPHALT, KERB, MARKING, ZEBRA = range(6)

# Marking -> line patterns from the lane's left to its right ("s" solid, "b" broken).
_PATTERNS = {
    LaneMarking.SOLID: "s", LaneMarking.BROKEN: "b", LaneMarking.SOLID_SOLID: "ss",
    LaneMarking.SOLID_BROKEN: "sb", LaneMarking.BROKEN_SOLID: "bs", LaneMarking.BROKEN_BROKEN: "bb",
    LaneMarking.OTHER: "s", LaneMarking.NONE: "",
}


@dataclass(frozen=True, slots=True, eq=False)
class GroundPolygons:
    """Flat polygons on the road plane, sorted by paint layer.

    Attributes:
        vertices_m: ``[V, 2]`` world ``(x, y)`` [m], polygons back to back.
        starts: ``[P]`` first vertex of each polygon.
        counts: ``[P]`` vertex count of each polygon.
        layers: ``[P]`` paint layer.
        colours: ``[P, 3]`` uint8 BGR.
        centres_m: ``[P, 2]`` bounding-circle centres [m].
        radii_m: ``[P]`` bounding-circle radii [m].
        batch: ``[P]`` small disjoint pieces (dashes, zebra stripes) that may be filled together
            in one OpenCV call (where two of them overlap, the overlap would stay unfilled).
        groups: ``[P]`` fill group: consecutive polygons of one group (and colour) are disjoint
            and may be filled in one OpenCV call. ``0``: the :attr:`batch` pieces; ``k > 0``: the
            chunks of one band that does not fold over itself, on a layer drawn without
            anti-aliasing (a lane's asphalt, a sidewalk); ``-1``: filled alone.
    """

    vertices_m: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    layers: np.ndarray
    colours: np.ndarray
    centres_m: np.ndarray
    radii_m: np.ndarray
    batch: np.ndarray
    groups: np.ndarray

    def select(self, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gather polygons ``keep`` (increasing indices) as contiguous ``(vertices, starts, counts)``."""
        counts = self.counts[keep]
        starts = np.cumsum(counts) - counts
        index = np.repeat(self.starts[keep] - starts, counts) + np.arange(int(counts.sum()))
        return self.vertices_m[index], starts, counts


def _clean(line: np.ndarray) -> np.ndarray:
    step = np.linalg.norm(np.diff(line, axis=0), axis=1)
    return line[np.concatenate([[True], step > 1e-6])]


def _normals(line: np.ndarray) -> np.ndarray:
    """Left-pointing miter normals ``[K, 2]`` scaled so an offset keeps a constant width."""
    seg = np.diff(line, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    seg_n = np.stack([-seg[:, 1], seg[:, 0]], axis=1)
    n = np.concatenate([seg_n[:1], seg_n[:-1] + seg_n[1:], seg_n[-1:]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    ref = np.concatenate([seg_n[:1], seg_n])[: len(line)]
    # 1/cos of the half turn angle, capped so hairpins do not throw spikes.
    scale = 1.0 / np.maximum(np.einsum("ij,ij->i", n, ref), 0.35)
    return n * scale[:, None]


def _folds(points: np.ndarray, offset_m: float) -> bool:
    """Whether the curve at lateral distance ``offset_m`` [m] of polyline ``points`` ``[K, 2]`` folds.

    At a vertex turning by ``theta`` the inner miter point moves back ``offset * tan(theta / 2)``
    along both neighbouring segments; a segment shorter than the retreats of its two ends turns
    over, and so does a turn sharp enough for :func:`_normals` to cap its miter (~139 deg).
    """
    seg = np.diff(points, axis=0)
    length = np.linalg.norm(seg, axis=1)
    if len(seg) < 2:
        return False
    unit = seg / length[:, None]
    cos_turn = np.clip(np.einsum("ij,ij->i", unit[:-1], unit[1:]), -1.0, 1.0)
    half = np.arccos(cos_turn) / 2
    if np.any(np.cos(half) < 0.36):
        return True
    retreat = np.concatenate([[0.0], abs(offset_m) * np.tan(half), [0.0]])
    return bool(np.any(retreat[:-1] + retreat[1:] >= length - 1e-9))


def _resample(line: np.ndarray, marks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Insert points at arc lengths ``marks``; return ``(points [K', 2], arc_length [K'])``."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    inner = marks[(marks > 0) & (marks < s[-1])]
    all_s = np.union1d(s, inner)
    return np.stack([np.interp(all_s, s, line[:, 0]), np.interp(all_s, s, line[:, 1])], axis=1), all_s


class _Collector:
    def __init__(self) -> None:
        self.polys: list[np.ndarray] = []
        self.layers: list[int] = []
        self.colours: list[tuple[int, int, int]] = []
        self.batch: list[bool] = []
        self.groups: list[int] = []
        self._next_group = 1

    def add(self, poly: np.ndarray, layer: int, colour: tuple[int, int, int], batch: bool = False,
            group: int = -1) -> None:
        if len(poly) >= 3:
            self.polys.append(np.asarray(poly, dtype=np.float64))
            self.layers.append(layer)
            self.colours.append(colour)
            self.batch.append(batch)
            self.groups.append(0 if batch else group)

    def strip(self, line: np.ndarray, left_m: float, right_m: float, layer: int,
              colour: tuple[int, int, int]) -> None:
        """Add the band between offsets ``right_m < left_m`` of ``line``, in chunks."""
        total = float(np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)))
        points, s = _resample(line, np.arange(CHUNK_M, total, CHUNK_M))
        normals = _normals(points)
        left, right = points + normals * left_m, points + normals * right_m
        edges = np.searchsorted(s, np.arange(0.0, total + CHUNK_M, CHUNK_M) - 1e-9)
        bounds = sorted(set(np.clip(edges, 0, len(s) - 1).tolist()) | {len(s) - 1})
        group = -1
        # The chunks of a band that does not fold only touch: they can be filled together. Only
        # on the layers drawn without anti-aliasing: OpenCV fills an anti-aliased polygon set
        # after drawing every edge, and a thin band filled that way can keep an edge-coloured
        # pixel at a chunk seam (measured: ~50 of 230,000 pixels on a curved road).
        if layer <= ASPHALT and len(bounds) > 2 and not _folds(points, max(abs(left_m), abs(right_m))):
            group, self._next_group = self._next_group, self._next_group + 1
        for a, b in zip(bounds[:-1], bounds[1:], strict=False):
            self.add(np.concatenate([left[a:b + 1], right[a:b + 1][::-1]]), layer, colour, group=group)

    def dashes(self, line: np.ndarray, offset_m: float, half_width_m: float, length_m: float,
               period_m: float, layer: int, colour: tuple[int, int, int]) -> None:
        """Add quads ``length_m`` long every ``period_m`` along ``line`` at a lateral offset."""
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
        normals = _normals(line)
        lo = np.arange(0.0, s[-1] - 0.2, period_m)
        hi = np.minimum(lo + length_m, s[-1])

        def edges(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            centre = np.stack([np.interp(t, s, line[:, 0]), np.interp(t, s, line[:, 1])], axis=1)
            normal = np.stack([np.interp(t, s, normals[:, 0]), np.interp(t, s, normals[:, 1])], axis=1)
            base = centre + normal * offset_m
            return base + normal * half_width_m, base - normal * half_width_m

        (a_left, a_right), (b_left, b_right) = edges(lo), edges(hi)
        for quad in np.stack([a_left, b_left, b_right, a_right], axis=1):
            self.add(quad, layer, colour, batch=True)

    def build(self) -> GroundPolygons:
        order = np.argsort(np.array(self.layers, dtype=np.int64), kind="stable")
        polys = [self.polys[i] for i in order]
        counts = np.array([len(p) for p in polys], dtype=np.int64)
        vertices = np.concatenate(polys) if polys else np.zeros((0, 2))
        centres = np.array([(p.min(axis=0) + p.max(axis=0)) / 2 for p in polys]).reshape(-1, 2)
        radii = np.array([np.linalg.norm(p - c, axis=1).max() for p, c in zip(polys, centres, strict=True)])
        return GroundPolygons(
            vertices_m=vertices,
            starts=np.cumsum(counts) - counts,
            counts=counts,
            layers=np.array(self.layers, dtype=np.int64)[order],
            colours=np.array(self.colours, dtype=np.uint8).reshape(-1, 3)[order],
            centres_m=centres,
            radii_m=radii.reshape(-1),
            batch=np.array(self.batch, dtype=bool)[order],
            groups=np.array(self.groups, dtype=np.int64)[order],
        )


def _tone(base: tuple[int, int, int], key: str, spread: int) -> tuple[int, int, int]:
    shift = stable_bytes(key)[0] * (2 * spread + 1) // 256 - spread
    return tuple(int(np.clip(c + shift, 0, 255)) for c in base)  # type: ignore[return-value]


def _lines(pattern: str, border_m: float) -> list[tuple[str, float]]:
    """Line kinds and their offsets for a marking ``pattern`` painted on a border."""
    if len(pattern) == 1:
        return [(pattern, border_m)]
    step = (DOUBLE_GAP_M + LINE_WIDTH_M) / 2
    return [(pattern[0], border_m + step), (pattern[1], border_m - step)] if pattern else []


def prepare_road(road: RoadMap) -> GroundPolygons:
    """Build the ground polygons of ``road`` (see the module docstring)."""
    out = _Collector()
    borders = _Borders()
    for lane in road.lanes:
        line = _clean(lane.centerline_m)
        if len(line) < 2:
            continue
        half = lane.width_m / 2
        if lane.is_sidewalk:
            out.strip(line, half, -half, SIDEWALK, palette.SIDEWALK)
            for edge in (half, -half):
                out.strip(line, edge + KERB_WIDTH_M / 2, edge - KERB_WIDTH_M / 2, KERB, palette.KERB)
            continue
        out.strip(line, half, -half, ASPHALT, _tone(palette.ASPHALT, lane.lane_id, 3))
        if lane.is_crossing:
            out.dashes(line, 0.0, half - 0.25, ZEBRA_M, ZEBRA_PERIOD_M, ZEBRA, palette.MARKING)
            continue
        for marking, offset in ((lane.left_marking, half), (lane.right_marking, -half)):
            borders.add(line, offset, marking)
    for _, line, offset, pattern in borders.items:
        for kind, at in _lines(pattern, offset):
            if kind == "s":
                out.strip(line, at + LINE_WIDTH_M / 2, at - LINE_WIDTH_M / 2, MARKING, palette.MARKING)
            else:
                out.dashes(line, at, LINE_WIDTH_M / 2, DASH_M, DASH_PERIOD_M, MARKING, palette.MARKING)
    for polygon in road.junctions_m:
        out.add(polygon, JUNCTION, palette.JUNCTION)
    return out.build()


class _Borders:
    """Painted lane borders, one per physical line: a border shared by two lanes (the right edge
    of one is the left edge of its neighbour, or of the oncoming lane) is kept once, preferring
    the pattern with more solid lines. Borders match when both ends agree within
    :attr:`TOLERANCE_M`; a grid on the ends' midpoint keeps the search local on big maps."""

    TOLERANCE_M = 0.05
    CELL_M = 1.0

    def __init__(self) -> None:
        self.items: list[tuple[int, np.ndarray, float, str]] = []
        self._ends: list[np.ndarray] = []
        self._grid: dict[tuple[int, int], list[int]] = {}

    def add(self, line: np.ndarray, offset: float, marking: LaneMarking) -> None:
        pattern = _PATTERNS[LaneMarking(marking)]
        if not pattern:
            return
        normals = _normals(line)
        ends = np.array([line[0] + normals[0] * offset, line[-1] + normals[-1] * offset])
        priority = pattern.count("s")
        gx, gy = (int(v) for v in np.floor(ends.mean(axis=0) / self.CELL_M))
        for cell in ((gx + dx, gy + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)):
            for index in self._grid.get(cell, ()):
                known = self._ends[index]
                if min(np.abs(known - ends).max(), np.abs(known - ends[::-1]).max()) < self.TOLERANCE_M:
                    if priority > self.items[index][0]:
                        self.items[index] = (priority, line, offset, pattern)
                    return
        self._grid.setdefault((gx, gy), []).append(len(self.items))
        self._ends.append(ends)
        self.items.append((priority, line, offset, pattern))


_CACHE: dict[int, tuple[RoadMap, GroundPolygons]] = {}
_CACHE_SIZE = 8


def prepared(road: RoadMap) -> GroundPolygons:
    """Return the ground polygons of ``road``, built on first use and cached per road object.

    A clip renders hundreds of frames of one road, so the geometry is built once. The cache
    holds a reference to each road, so an id cannot be reused while cached.
    """
    hit = _CACHE.get(id(road))
    if hit is not None and hit[0] is road:
        return hit[1]
    polys = prepare_road(road)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[id(road)] = (road, polys)
    return polys
