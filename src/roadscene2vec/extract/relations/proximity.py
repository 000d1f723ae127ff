"""Proximity: one distance bin per pair, the same relation in both directions.

Default rules: bin ``k`` holds for ``max[k-1] <= d < max[k]`` (half-open; ``max[-1] = 0``) on the
ground distance ``d`` [m]. Compat: the first bin with ``d <= max[k]`` (inclusive) on the 3-D
distance in CARLA's integer metres, as the original.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.extract.tables import RuleTables


def proximity_relation(d2_m2: np.ndarray, allowed: np.ndarray, tables: RuleTables) -> np.ndarray:
    """Relation index of each pair (-1 for none), default rules.

    Args:
        d2_m2: Squared ground distances [m²], any shape.
        allowed: Pairs that get proximity (valid, kind pair listed, closer than its maximum).
        tables: Compiled config.

    Returns:
        int64 array of ``d2_m2``'s shape.
    """
    bins = np.zeros(d2_m2.shape, dtype=np.int8)
    for bound in tables.proximity_max_m:
        # Squared bounds keep the comparison free of a square root; float32 like the distances.
        bins += d2_m2 >= np.float32(bound * bound)
    bins = np.where(allowed, bins, np.int8(len(tables.proximity_max_m)))
    return tables.proximity_rel[bins]


def compat_proximity_relation(d3_m: np.ndarray, allowed: np.ndarray, tables: RuleTables) -> np.ndarray:
    """Relation index of each pair (-1 for none), the original's inclusive first match.

    Args:
        d3_m: 3-D distances in CARLA's integer metres (float64).
        allowed: Pairs the original relates (ordered kind pair listed, ``d3 <= max``).
        tables: Compiled config (bounds in the config's numbers, unconverted).
    """
    bins = np.zeros(d3_m.shape, dtype=np.int64)
    for bound in tables.proximity_max_m:
        bins += d3_m > bound  # bounds are ascending, so this counts the bins that do not match
    return np.where(allowed, tables.proximity_rel[bins], -1)
