"""The corrected ("default") rules over a whole :class:`FrameBatch` at once.

Pairs are handled as ``[F, P]`` arrays over the unordered slot pairs ``i < j`` and then as a
compacted list of the pairs close enough for any relation; there is no Python loop over frames or
pairs (only over blocks of ``CHUNK_FRAMES`` frames). Node rows per frame: the entity slots
(ego first), then the lanes (``lane_0`` = leftmost), then ``road``.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.assemble import Edges, assemble, interleave, node_values
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.relations import (
    assign_lanes,
    lateral_relation,
    proximity_relation,
    sector_relation,
)
from roadscene2vec.extract.relations.lanes import LaneAssignment
from roadscene2vec.extract.relations.timing import extent_along_axes, timing_relations
from roadscene2vec.extract.tables import RuleTables
from roadscene2vec.types.graph import GraphBatch

#: Frames per block of pair tensors: keeps the temporaries near the CPU caches.
CHUNK_FRAMES = 512


class DefaultRules:
    """The default rule set compiled for one config."""

    def __init__(self, config: ExtractionConfig, tables: RuleTables) -> None:
        self.config = config
        self.tables = tables
        # Squared maximum distances per kind pair, flattened for one np.take per family;
        # -1 where the family is absent, so no squared distance passes.
        self.max2 = {
            family: np.where(np.isfinite(table), table * table, -1.0).astype(np.float32).ravel()
            for family, table in tables.pair_max_m.items()
        }
        self.active = {family: bool((table >= 0).any()) for family, table in self.max2.items()}
        self.gate2 = np.maximum.reduce(list(self.max2.values()))
        self._triangles: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.lane_names = np.asarray([f"lane_{k}" for k in range(64)], dtype=object)
        self.kinds = (config.kind_index(config.lane_kind), config.kind_index(config.road_kind))

    def extract(self, batch: FrameBatch) -> GraphBatch:
        """Graphs of every frame of ``batch``."""
        lanes = assign_lanes(batch, self.config, self.tables)
        groups = self._belonging(batch, lanes)
        close = [self._close_pairs(batch, start, min(start + CHUNK_FRAMES, batch.num_frames))
                 for start in range(0, max(batch.num_frames, 1), CHUNK_FRAMES)]
        groups.append(self._relations(batch, lanes, *(np.concatenate(c) for c in zip(*close, strict=True))))
        return self._nodes(batch, lanes, interleave(groups, batch.num_frames))

    # ------------------------------------------------------------------ edges

    def _belonging(self, batch: FrameBatch, lanes: LaneAssignment) -> list[Edges]:
        """``entity isIn lane`` (first and second lane) and ``lane isIn road``, each frame-sorted."""
        n = batch.num_entities
        out = []
        for lane in (lanes.primary, lanes.second):
            f, m = np.nonzero(lane >= 0)
            out.append(Edges(f, m, n[f] + lane[f, m], np.full(f.shape, self.tables.in_rel)))
        width = int(lanes.count.max()) if lanes.count.size else 0
        f, k = np.nonzero(np.arange(width)[None, :] < lanes.count[:, None])
        out.append(Edges(f, n[f] + k, n[f] + lanes.count[f], np.full(f.shape, self.tables.in_rel)))
        return out

    def _close_pairs(self, batch: FrameBatch, start: int, stop: int) -> tuple[np.ndarray, ...]:
        """The unordered slot pairs ``i < j`` of frames ``start:stop`` close enough for any family.

        Gated densely over ``[f, P]``; returns the compacted frame, pair and ``dx, dy, d2, code``.
        """
        M = batch.valid.shape[1]
        ii, jj = self._triangle(M)
        x = batch.xy_ego_m[start:stop, :, 0]
        y = batch.xy_ego_m[start:stop, :, 1]
        dx = x[:, jj] - x[:, ii]  # j relative to i, ego frame
        dy = y[:, jj] - y[:, ii]
        d2 = dx * dx + dy * dy
        kind = np.maximum(batch.kind[start:stop], 0)
        code = kind[:, ii] * self.tables.num_kinds + kind[:, jj]
        valid = batch.valid[start:stop]
        f, p = np.nonzero(valid[:, ii] & valid[:, jj] & (d2 < self.gate2[code]))
        return f + start, p, dx[f, p], dy[f, p], d2[f, p], code[f, p]

    def _relations(self, batch: FrameBatch, lanes: LaneAssignment, f: np.ndarray, p: np.ndarray,
                   dx: np.ndarray, dy: np.ndarray, d2: np.ndarray, code: np.ndarray) -> Edges:
        """Proximity, directional and lateral edges of the close pairs, frame-sorted.

        Column ``2 c`` of the ``[C, 10]`` relation table is "j is r of i", column ``2 c + 1`` the
        reverse, for proximity, directional, lateral, TTC and headway (``c = 0 .. 4``).
        """
        M = batch.valid.shape[1]
        ii, jj = self._triangle(M)
        i, j = ii[p], jj[p]
        at_i, at_j = f * M + i, f * M + j  # flat indices: np.take beats 2-D fancy indexing
        rel = np.full((f.size, 10), -1, dtype=np.int16)
        if self.active["proximity"]:
            rel[:, 0] = proximity_relation(d2, d2 < self.max2["proximity"][code], self.tables)
            rel[:, 1] = rel[:, 0]
        if self.active["directional"]:
            allowed = (d2 < self.max2["directional"][code]) & (d2 > 0)
            heading = batch.heading_ego_rad.ravel()
            hi, hj = np.take(heading, at_i), np.take(heading, at_j)
            ci, si, cj, sj = np.cos(hi), np.sin(hi), np.cos(hj), np.sin(hj)
            # j in i's heading frame (u ahead, v left), then i in j's frame (displacement -d).
            rel[:, 2] = sector_relation(dx * ci + dy * si, dy * ci - dx * si, allowed, self.tables)
            rel[:, 3] = sector_relation(-(dx * cj + dy * sj), dx * sj - dy * cj, allowed, self.tables)
        if self.active["lateral"]:
            allowed = d2 < self.max2["lateral"][code]
            primary = lanes.primary.ravel()
            li, lj = np.take(primary, at_i), np.take(primary, at_j)
            rel[:, 4] = lateral_relation(li, lj, allowed, self.tables)
            rel[:, 5] = lateral_relation(lj, li, allowed, self.tables)
        if self.active["timing"]:
            rel[:, 6], rel[:, 8] = self._timing(batch, lanes, at_i, at_j, dx, dy, d2 < self.max2["timing"][code])
            rel[:, 7], rel[:, 9] = rel[:, 6], rel[:, 8]
        c, column = np.nonzero(rel >= 0)  # row-major: frame-sorted, since the pairs are
        forward = column % 2 == 0
        return Edges(f[c], np.where(forward, j[c], i[c]), np.where(forward, i[c], j[c]),
                     rel[c, column].astype(np.int64))

    def _timing(self, batch: FrameBatch, lanes: LaneAssignment, at_i: np.ndarray, at_j: np.ndarray,
                dx: np.ndarray, dy: np.ndarray, allowed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TTC and headway relations of the close pairs (see ``relations/timing.py``)."""
        if batch.length_m is None or batch.speed_mps is None:
            raise ConfigError("timing relations need body lengths and ground speeds: build the FrameBatch "
                              "with FrameBatch.from_frames (or fill length_m and speed_mps)")
        take = {name: getattr(batch, name).ravel() for name in ("heading_ego_rad", "length_m", "width_m", "speed_mps")}
        hi, hj = np.take(take["heading_ego_rad"], at_i), np.take(take["heading_ego_rad"], at_j)
        exi, eyi = extent_along_axes(np.take(take["length_m"], at_i), np.take(take["width_m"], at_i), hi)
        exj, eyj = extent_along_axes(np.take(take["length_m"], at_j), np.take(take["width_m"], at_j), hj)
        v = batch.v_ego_mps.reshape(-1, 2)
        dv = np.take(v, at_j, axis=0) - np.take(v, at_i, axis=0)
        reach_x, reach_y = exi + exj, eyi + eyj
        kind = np.maximum(batch.kind.ravel(), 0)
        in_lanes = self.tables.lane_kinds[np.take(kind, at_i)] & self.tables.lane_kinds[np.take(kind, at_j)]
        primary = lanes.primary.ravel()
        li, lj = np.take(primary, at_i), np.take(primary, at_j)
        same_lane = ((li >= 0) & (li == lj)) | (np.abs(dy) < reach_y)
        timing = self.config.timing
        aligned = np.cos(hj - hi) >= np.cos(np.radians(timing.max_heading_diff_deg))
        return timing_relations(
            self.tables, allowed, dx, dy, dv[:, 0], dv[:, 1], reach_x, reach_y,
            np.take(take["speed_mps"], at_i), np.take(take["speed_mps"], at_j), in_lanes & same_lane & aligned,
            min_speed_mps=timing.min_follow_speed_mps, max_opening_mps=timing.max_opening_speed_mps,
        )

    def _triangle(self, M: int) -> tuple[np.ndarray, np.ndarray]:
        if M not in self._triangles:
            self._triangles[M] = np.triu_indices(M, 1)
        return self._triangles[M]

    # ------------------------------------------------------------------ nodes

    def _nodes(self, batch: FrameBatch, lanes: LaneAssignment, edges: Edges) -> GraphBatch:
        F, M = batch.valid.shape
        L = int(lanes.count.max()) if F else 0
        if L > len(self.lane_names):
            self.lane_names = np.asarray([f"lane_{k}" for k in range(L)], dtype=object)
        C = M + L + 1
        lane_kind, road_kind = self.kinds
        ids = np.empty((F, C), dtype=object)
        ids[:, :M] = batch.node_id
        ids[:, M:M + L] = self.lane_names[None, :L]
        ids[:, -1] = "road"
        kinds = np.empty((F, C), dtype=np.int64)
        kinds[:, :M] = batch.kind
        kinds[:, M:M + L] = lane_kind
        kinds[:, -1] = road_kind
        mask = np.ones((F, C), dtype=bool)
        mask[:, :M] = batch.valid
        mask[:, M:M + L] = np.arange(L)[None, :] < lanes.count[:, None]
        values = {}
        for name, column in node_values(batch.xy_ego_m, batch.heading_ego_rad, batch.v_ego_mps).items():
            padded = np.full((F, C), np.nan, dtype=np.float32)
            padded[:, :M] = column
            values[name] = padded
        return assemble(batch.frame_index, ids, kinds, mask, values, edges, sorted_by_frame=True)


