"""The original roadscene2vec's CARLA rules ("compat"), defects included, vectorised.

Reproduced as described in roadscene2vec-behaviour.md §3 (docs/extraction-rules.md lists each
point): coordinates in CARLA's left-handed frame; nodes ``Root Road``, ego, ``lane_left``,
``lane_right``, ``lane_middle``, then the vehicles, in that order; one relative lane per actor by
the exclusive ``LANE_THRESHOLD`` applied to metres; every pair of nodes in insertion order with an
*ordered* kind pair listed gets proximity (3-D distance, inclusive first match, both directions)
and directional edges (every inclusive range containing the original's CARLA angle, then
``toLeftOf``/``toRightOf`` by lane index) twice, ``dir(a, b)`` then ``dir(b, a)``. Edges come out
in the order networkx's ``MultiDiGraph.edges`` lists them (by source node, then by the first edge
to each target, then by insertion), as the original's tensors.

The pair matrix is taken at most ``pair_budget`` pairs at a time (see :meth:`CompatRules._related_pairs`),
so a crowded frame's memory does not grow as actors²; the edges do not depend on the budget.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.assemble import Edges, assemble, node_values
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.relations import (
    compat_angles_deg,
    compat_lane_rows,
    compat_proximity_relation,
    lateral_relation,
)
from roadscene2vec.extract.relations.pairs import DEFAULT_PAIR_BUDGET
from roadscene2vec.extract.tables import RuleTables
from roadscene2vec.types.graph import GraphBatch
from roadscene2vec.util.fast_numpy import nonzero_2d

ROAD, LANES = "Root Road", ("lane_left", "lane_right", "lane_middle")
_FIXED = 5  # rows before the first actor: road, ego, three lanes


class CompatRules:
    """The compat rule set compiled for one config."""

    def __init__(self, config: ExtractionConfig, tables: RuleTables, *, pair_budget: int = DEFAULT_PAIR_BUDGET) -> None:
        self.config = config
        self.tables = tables
        self.pair_budget = pair_budget
        self.bounds = np.asarray([b for _, lo, hi in tables.ranges for b in (lo, hi)], dtype=np.float64)

    def extract(self, batch: FrameBatch) -> GraphBatch:
        """Graphs of every frame of ``batch``."""
        fixed = self._belonging(batch)
        pairs = self._pairs(batch)
        edges = _networkx_order(Edges.concat([fixed[0], pairs[0]]), np.concatenate([fixed[1], pairs[1]]))
        return self._nodes(batch, edges)

    def _belonging(self, batch: FrameBatch) -> tuple[Edges, np.ndarray]:
        """Lanes in the road, the ego in the middle lane, each actor in one lane."""
        F, M = batch.valid.shape
        rel = self.tables.in_rel
        f = np.repeat(np.arange(F), 4)
        source = np.tile([2, 3, 4, 1], F)
        target = np.tile([0, 0, 0, 4], F)
        seq = np.tile(np.arange(4), F)
        lane = compat_lane_rows(batch, float(self.config.lanes.threshold or 0.0))
        fa, ma = nonzero_2d(batch.valid[:, 1:])
        ma = ma + 1
        fixed = Edges(f, source, target, np.full(f.shape, rel))
        actors = Edges(fa, _FIXED - 1 + ma, 2 + lane[fa, ma], np.full(fa.shape, rel))
        return Edges.concat([fixed, actors]), np.concatenate([seq, 3 + ma])

    def _pairs(self, batch: FrameBatch) -> tuple[Edges, np.ndarray]:
        """Semantic relations of every pair ``i < j`` of entity slots (insertion order)."""
        M = batch.valid.shape[1]
        carla = batch.carla
        assert carla is not None, "compat needs FrameBatch.from_frames with a compat config"
        kind = np.maximum(batch.kind, 0)
        f, p = self._related_pairs(batch, kind)
        i, j = _triangle_rows(M, p)
        ti, tj = kind[f, i], kind[f, j]
        prox_max, dir_max = self.tables.pair_max_m["proximity"], self.tables.pair_max_m["directional"]
        delta = carla.xyz_m[f, j] - carla.xyz_m[f, i]
        dx, dy, dz = delta[:, 0], delta[:, 1], delta[:, 2]
        d3 = np.sqrt(dx * dx + dy * dy + dz * dz)
        row = np.where(np.arange(M) == 0, 1, _FIXED - 1 + np.arange(M))
        R = len(self.tables.ranges)
        S = 4 + 2 * R  # emission slots per pair: 2 proximity, R + 1 each way for directions
        seq0 = 4 + (M - 1) + p * S
        out: list[tuple[np.ndarray, ...]] = []

        def emit(mask: np.ndarray, rel: np.ndarray | int, subject: np.ndarray, ref: np.ndarray, sub: int) -> None:
            r = rel[mask] if isinstance(rel, np.ndarray) else np.full(int(mask.sum()), rel)
            out.append((f[mask], row[subject[mask]], row[ref[mask]], r, seq0[mask] + sub))

        prox = compat_proximity_relation(d3, d3 <= prox_max[ti, tj], self.tables)
        emit(prox >= 0, prox, i, j, 0)  # "i r j" then "j r i": create_proximity_relations(a1, a2), (a2, a1)
        emit(prox >= 0, prox, j, i, 1)
        directed = d3 <= dir_max[ti, tj]
        zero = directed & (dx == 0) & (dy == 0)
        if zero.any():
            self._raise_same_position(batch, int(f[zero][0]), int(i[zero][0]), int(j[zero][0]))
        lane = batch.lane_index.copy()
        lane[:, 0] = batch.ego_lane
        for way, (ref, subject, sx, sy) in enumerate(((i, j, dx, dy), (j, i, -dx, -dy))):
            angle = np.full(dx.shape, np.nan)
            angle[directed] = compat_angles_deg(sx[directed], sy[directed], carla.yaw_term_deg[f, ref][directed],
                                                self.bounds)
            first = 2 + way * (R + 1)
            for r, (rel, lo, hi) in enumerate(self.tables.ranges):
                emit(directed & (angle >= lo) & (angle <= hi), rel, subject, ref, first + r)
            side = lateral_relation(lane[f, ref], lane[f, subject], directed, self.tables)
            emit(side >= 0, side, subject, ref, first + R)
        fe, s, t, relation, seq = (np.concatenate(parts) for parts in zip(*out, strict=True))
        return Edges(fe, s, t, relation), seq

    def _related_pairs(self, batch: FrameBatch, kind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Frame rows and triangle indices ``p`` of the pairs ``i < j`` that can get any edge, by ``(f, p)``.

        A pair relates only when its ordered kind pair is listed and its 3-D distance is within
        the proximity or directional maximum (every emission in :meth:`_pairs` needs one of the
        two). The pair matrix is taken at most ``pair_budget`` pairs at a time: in blocks of
        frames, keeping the listed pairs (as the original compaction), or, for a frame with more
        than ``pair_budget`` pairs, in blocks of its triangle, keeping only the listed pairs
        within reach, so that the pairs kept do not grow as ``M^2`` either.
        """
        F, M = batch.valid.shape
        carla = batch.carla
        assert carla is not None
        prox_max, dir_max = self.tables.pair_max_m["proximity"], self.tables.pair_max_m["directional"]
        listed_kinds = np.isfinite(prox_max) | np.isfinite(dir_max)
        P = M * (M - 1) // 2
        found: list[tuple[np.ndarray, np.ndarray]] = []

        def keep(frames: slice, p: np.ndarray, i: np.ndarray, j: np.ndarray, by_distance: bool) -> None:
            k, v = kind[frames], batch.valid[frames]
            f, q = nonzero_2d(v[:, i] & v[:, j] & listed_kinds[k[:, i], k[:, j]])
            if by_distance:  # a block of one crowded frame: keep what _pairs must see, no more
                ti, tj = k[f, i[q]], k[f, j[q]]
                delta = carla.xyz_m[frames][f, j[q]] - carla.xyz_m[frames][f, i[q]]
                dx, dy, dz = delta[:, 0], delta[:, 1], delta[:, 2]
                d3 = np.sqrt(dx * dx + dy * dy + dz * dz)  # as in _pairs, so the same pairs pass its tests
                near = (d3 <= prox_max[ti, tj]) | (d3 <= dir_max[ti, tj])
                f, q = f[near], q[near]
            found.append((f + (frames.start or 0), p[q]))

        if P <= self.pair_budget:  # blocks of frames: at most pair_budget listed pairs each
            step = max(1, self.pair_budget // max(P, 1))
            ii, jj = np.triu_indices(M, 1)
            everything = np.arange(P, dtype=np.int64)
            for start in range(0, F, step):
                keep(slice(start, min(start + step, F)), everything, ii, jj, False)
        else:
            for frame in range(F):
                for first in range(0, P, self.pair_budget):
                    block = np.arange(first, min(first + self.pair_budget, P), dtype=np.int64)
                    keep(slice(frame, frame + 1), block, *_triangle_rows(M, block), True)
        if not found:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return np.concatenate([a for a, _ in found]), np.concatenate([b for _, b in found])

    def _raise_same_position(self, batch: FrameBatch, f: int, i: int, j: int) -> None:
        clip = f"clip {batch.clip_id!r}, " if batch.clip_id else ""
        a, b = batch.node_id[f, i], batch.node_id[f, j]
        raise SceneGraphError(
            f"{clip}frame {int(batch.frame_index[f])}: {a!r} and {b!r} have the same (x, y) in integer CARLA "
            "metres, so their direction is undefined; the original raises ZeroDivisionError here and drops "
            "the rest of the clip. Use rules 'default', or leave this clip out."
        )

    def _nodes(self, batch: FrameBatch, edges: Edges) -> GraphBatch:
        F, M = batch.valid.shape
        C = _FIXED + M - 1
        cfg = self.config
        ids = np.empty((F, C), dtype=object)
        ids[:, 0], ids[:, 1] = ROAD, "ego"
        ids[:, 2:5] = np.asarray(LANES, dtype=object)[None, :]
        ids[:, 5:] = batch.node_id[:, 1:]
        kinds = np.empty((F, C), dtype=np.int64)
        kinds[:, 0] = cfg.kind_index(cfg.road_kind)
        kinds[:, 1] = batch.kind[:, 0]
        kinds[:, 2:5] = cfg.kind_index(cfg.lane_kind)
        kinds[:, 5:] = batch.kind[:, 1:]
        mask = np.ones((F, C), dtype=bool)
        mask[:, 5:] = batch.valid[:, 1:]
        values = {}
        for name, column in node_values(batch.xy_ego_m, batch.heading_ego_rad, batch.v_ego_mps).items():
            padded = np.full((F, C), np.nan, dtype=np.float32)
            padded[:, 1] = column[:, 0]
            padded[:, 5:] = column[:, 1:]
            values[name] = padded
        return assemble(batch.frame_index, ids, kinds, mask, values, edges, sorted_by_frame=True)


def _triangle_rows(M: int, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slots ``(i, j)`` of the row-major triangle indices ``p`` of the pairs ``i < j`` of ``M`` slots.

    Row ``i`` starts at ``i M - i (i + 1) / 2``; the row is found in float64, then corrected by
    one where round-off put it across a row start (exact for any ``M`` that fits in memory).
    """
    p = np.asarray(p, dtype=np.int64)
    if p.size == 0 or M < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    b = 2 * M - 1
    i = np.floor((b - np.sqrt(b * b - 8.0 * p)) / 2).astype(np.int64)
    i = np.clip(i, 0, M - 2)

    def start(r: np.ndarray) -> np.ndarray:
        return r * M - r * (r + 1) // 2

    i = np.where(start(i) > p, i - 1, i)
    i = np.where(start(i + 1) <= p, i + 1, i)
    return i, i + 1 + p - start(i)


def _networkx_order(edges: Edges, seq: np.ndarray) -> Edges:
    """Reorder edges as ``MultiDiGraph.edges()`` lists them.

    networkx walks the sources in node order, each source's targets in the order their first edge
    from that source was added, and parallel edges in insertion order (``seq``).
    """
    if edges.frame.size == 0:
        return edges
    order = np.lexsort((seq, edges.target, edges.source, edges.frame))
    e, s = edges.take(order), seq[order]
    starts = np.ones(s.shape, dtype=bool)
    starts[1:] = (np.diff(e.frame) != 0) | (np.diff(e.source) != 0) | (np.diff(e.target) != 0)
    first = s[np.maximum.accumulate(np.where(starts, np.arange(s.size), 0))]
    return e.take(np.lexsort((s, first, e.source, e.frame)))
