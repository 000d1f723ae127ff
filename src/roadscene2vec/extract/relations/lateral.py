"""Lane order: ``B toLeftOf A`` when B's lane index is smaller than A's (0 = leftmost lane).

Both rule sets compare lane indices (the original uses its recorder's ``lane_idx``); pairs in the
same lane, or with a lane unknown, get no lateral edge.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.extract.tables import RuleTables


def lateral_relation(lane_ref: np.ndarray, lane_subject: np.ndarray, allowed: np.ndarray,
                     tables: RuleTables) -> np.ndarray:
    """Relation of the subject B to the reference A (-1 for none).

    Args:
        lane_ref: Lane index of A, -1 unknown (broadcastable with the others).
        lane_subject: Lane index of B, -1 unknown.
        allowed: Pairs that get lateral relations.
        tables: Compiled config.

    Returns:
        int64 relation indices.
    """
    known = allowed & (lane_ref >= 0) & (lane_subject >= 0)
    rel = np.where(lane_subject < lane_ref, tables.left_rel, tables.right_rel)
    return np.where(known & (lane_subject != lane_ref), rel, -1)
