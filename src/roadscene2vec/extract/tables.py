"""The config compiled into the small numpy lookup tables the vectorised rules index.

Distances are in metres here (default rules convert from the config's units; compat keeps the
numbers as they are, see :attr:`ExtractionConfig.metres_per_unit`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.extract.config import ExtractionConfig

NO_PAIR = -np.inf  # max distance of a kind pair without the family: no distance is below it


@dataclass(frozen=True, slots=True, eq=False)
class RuleTables:
    """Lookup tables of one config.

    Attributes:
        num_kinds: ``K``, size of the node vocabulary.
        pair_max_m: family -> float64 ``[K, K]`` maximum distance [m] per (first, second) kind,
            ``-inf`` where the family is not extracted. Symmetric for default rules; ordered
            (first kind inserted first) for compat.
        proximity_max_m: float64 ``[B]`` upper bounds of the proximity bins [m], ascending.
        proximity_rel: int64 ``[B + 1]`` relation index per bin; the last entry (-1) = no bin.
        sector_bounds_deg: float64 ``[S]`` sorted range starts (default rules).
        sector_rel: int64 ``[S]`` relation of the range starting at each bound, -1 for a gap.
        octants: True when the sectors are eight 45-degree ranges from 0 (a comparison-only path).
        ranges: Compat: ``(relation index, from, to)`` per range, in config order.
        lane_kinds: bool ``[K]`` kinds placed in lanes (default rules).
        in_rel, left_rel, right_rel: Relation indices of isIn, toLeftOf and toRightOf.
        ttc_max_s, headway_max_s: float64 ``[B]`` upper bounds of the timing bins [s], ascending.
        ttc_rel, headway_rel: int64 ``[B + 1]`` relation index per timing bin; last entry -1.
    """

    num_kinds: int
    pair_max_m: dict[str, np.ndarray]
    proximity_max_m: np.ndarray
    proximity_rel: np.ndarray
    sector_bounds_deg: np.ndarray
    sector_rel: np.ndarray
    octants: bool
    ranges: tuple[tuple[int, float, float], ...]
    lane_kinds: np.ndarray
    in_rel: int
    left_rel: int
    right_rel: int
    ttc_max_s: np.ndarray
    ttc_rel: np.ndarray
    headway_max_s: np.ndarray
    headway_rel: np.ndarray

    @staticmethod
    def build(config: ExtractionConfig) -> RuleTables:
        """Compile ``config``."""
        K = len(config.node_kinds)
        pair_max = {f: np.full((K, K), NO_PAIR) for f in ("proximity", "directional", "lateral", "timing")}
        for rule in config.pairs:  # compat: later entries win, like the original's dict
            limit = config.metres(rule.max_distance)
            for a in config.expand_kinds(rule.kinds[0]):
                for b in config.expand_kinds(rule.kinds[1]):
                    ia, ib = config.kind_index(a), config.kind_index(b)
                    for family in rule.relations:
                        pair_max[family][ia, ib] = limit
                        if config.rules == "default":
                            pair_max[family][ib, ia] = limit
        gate = config.directional.gate_relation
        if gate is not None:
            bound = next(b.max_distance for b in config.proximity if b.relation == gate)
            pair_max["directional"] = np.minimum(pair_max["directional"], config.metres(bound))
        starts, rels = _sector_table(config)
        canonical = np.arange(0.0, 360.0, 45.0)
        octants = starts.shape == (8,) and np.array_equal(starts, canonical) and bool((rels >= 0).all()) and all(
            len(s.ranges_deg) == 1 for s in config.directional.sectors)
        lane_kinds = np.zeros(K, dtype=bool)
        for kind in config.lanes.kinds:
            lane_kinds[config.kind_index(kind)] = True
        return RuleTables(
            num_kinds=K,
            pair_max_m=pair_max,
            proximity_max_m=np.asarray([config.metres(b.max_distance) for b in config.proximity], dtype=np.float64),
            proximity_rel=np.asarray([config.relation_index(b.relation) for b in config.proximity] + [-1], dtype=np.int64),
            sector_bounds_deg=starts,
            sector_rel=rels,
            octants=octants,
            ranges=tuple((config.relation_index(s.relation), float(lo), float(hi))
                         for s in config.directional.sectors for lo, hi in s.ranges_deg),
            lane_kinds=lane_kinds,
            in_rel=config.relation_index(config.lanes.relation),
            left_rel=config.relation_index(config.lateral.left) if config.lateral.left in config.relations else -1,
            right_rel=config.relation_index(config.lateral.right) if config.lateral.right in config.relations else -1,
            **_timing_tables(config),
        )


def _timing_tables(config: ExtractionConfig) -> dict[str, np.ndarray]:
    out = {}
    for name in ("ttc", "headway"):
        bins = getattr(config.timing, name)
        out[f"{name}_max_s"] = np.asarray([b.max_s for b in bins], dtype=np.float64)
        out[f"{name}_rel"] = np.asarray([config.relation_index(b.relation) for b in bins] + [-1], dtype=np.int64)
    return out


def _sector_table(config: ExtractionConfig) -> tuple[np.ndarray, np.ndarray]:
    """Sorted range starts and the relation of each ``[start, next start)`` interval (-1 = gap)."""
    if config.rules != "default":
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    spans = sorted((lo, hi, config.relation_index(s.relation))
                   for s in config.directional.sectors for lo, hi in s.ranges_deg)
    starts: list[float] = []
    rels: list[int] = []
    cursor = 0.0
    for lo, hi, rel in spans:
        if lo > cursor:
            starts.append(cursor)
            rels.append(-1)
        starts.append(lo)
        rels.append(rel)
        cursor = hi
    if cursor < 360.0:
        starts.append(cursor)
        rels.append(-1)
    return np.asarray(starts, dtype=np.float64), np.asarray(rels, dtype=np.int64)
