"""The corrected ("default") rules over a whole :class:`FrameBatch` at once.

Pairs are handled as ``[F, P]`` arrays over the unordered slot pairs ``i < j`` and then as a
compacted list of the pairs close enough for any relation; there is no Python loop over pairs
(only over blocks of up to ``CHUNK_FRAMES`` frames). A block never holds more than
``pair_budget`` pairs: frames too crowded for that are swept sparsely, one at a time
(:mod:`.relations.pairs`), with the same result, so memory does not grow with actors². Node rows
per frame: the entity slots (ego first), then the lanes (``lane_0`` = leftmost), then ``road``.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.assemble import Edges, MergedEdges, interleave, node_values
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.relations import (
    assign_lanes,
    lateral_relation,
    proximity_relation,
    sector_relation,
)
from roadscene2vec.extract.relations.lanes import LaneAssignment
from roadscene2vec.extract.relations.pairs import DEFAULT_PAIR_BUDGET, dense_close_pairs, sparse_close_pairs
from roadscene2vec.extract.relations.timing import extent_along_axes, path_pairs, timing_relations
from roadscene2vec.extract.tables import RuleTables
from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch, NodeIdCodes
from roadscene2vec.util.fast_numpy import nonzero_2d

#: Frames per block of pair tensors: keeps the temporaries near the CPU caches (close pairs of a
#: 12,800-frame part with 14 slots, best of 15, 2026-12-25: 4.1-4.3 ms in blocks of 1,024 frames,
#: 4.8-4.9 of 512, 4.2-4.3 of 2,048, 14-17 of 16,384).
CHUNK_FRAMES = 1024
#: Largest slot count whose pair triangle is kept between calls (256 slots: 0.5 MB).
_CACHED_TRIANGLE_SLOTS = 256


class DefaultRules:
    """The default rule set compiled for one config."""

    def __init__(self, config: ExtractionConfig, tables: RuleTables, *, pair_budget: int = DEFAULT_PAIR_BUDGET) -> None:
        if pair_budget < 1:
            raise ConfigError(f"pair_budget: expected >= 1 slot pairs, found {pair_budget}")
        self.config = config
        self.tables = tables
        self.pair_budget = pair_budget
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
        close = self._close_pairs(batch)
        groups.append(self._relations(batch, lanes, *close))
        del close
        edges = interleave(groups, batch.num_frames)
        del groups  # their edges are in ``edges``: not alive at the peak of the node arrays
        return self._nodes(batch, lanes, edges)

    # ------------------------------------------------------------------ edges

    def _belonging(self, batch: FrameBatch, lanes: LaneAssignment) -> list[Edges]:
        """``entity isIn lane`` (first and second lane) and ``lane isIn road``, each frame-sorted."""
        n = batch.num_entities
        out = []
        for lane in (lanes.primary, lanes.second):
            f, m = nonzero_2d(lane >= 0)
            out.append(Edges(f, m, n[f] + lane[f, m], np.full(f.shape, self.tables.in_rel)))
        width = int(lanes.count.max()) if lanes.count.size else 0
        f, k = nonzero_2d(np.arange(width)[None, :] < lanes.count[:, None])
        out.append(Edges(f, n[f] + k, n[f] + lanes.count[f], np.full(f.shape, self.tables.in_rel)))
        return out

    def _close_pairs(self, batch: FrameBatch) -> tuple[np.ndarray, ...]:
        """The unordered slot pairs ``i < j`` close enough for any family, frame-sorted.

        Blocks of frames are gated densely while a block's ``frames x P`` pairs fit the pair
        budget; a frame whose ``P`` alone exceeds it goes through the sparse sweep
        (:mod:`.relations.pairs`), which gives the same pairs and values.

        Returns:
            ``(f, i, j, dx, dy, d2, code)``, each ``[E]``, sorted by ``(f, i, j)``.
        """
        F, M = batch.valid.shape
        P = M * (M - 1) // 2
        kind = np.maximum(batch.kind, 0)
        x, y = batch.xy_ego_m[..., 0], batch.xy_ego_m[..., 1]
        K = self.tables.num_kinds
        parts: list[tuple[np.ndarray, ...]] = []
        if P <= self.pair_budget:
            step = max(1, min(CHUNK_FRAMES, self.pair_budget // max(P, 1)))
            triangle = self._triangle(M)
            for start in range(0, F, step):
                stop = min(start + step, F)
                rows, *rest = dense_close_pairs(x[start:stop], y[start:stop], kind[start:stop], batch.valid[start:stop],
                                                self.gate2, K, triangle)  # fmt: skip
                parts.append((rows + start, *rest))
        else:
            for frame in range(F):
                pairs = sparse_close_pairs(x[frame], y[frame], kind[frame], batch.valid[frame], self.gate2, K,
                                           self.pair_budget)  # fmt: skip
                parts.append((np.full(pairs[0].shape, frame, dtype=np.int64), *pairs))
        if not parts:
            empty = np.zeros(0, dtype=np.int64)
            nothing = np.zeros(0, dtype=np.float32)
            return empty, empty, empty, nothing, nothing, nothing, empty
        return tuple(np.concatenate(c) for c in zip(*parts, strict=True))

    def _relations(self, batch: FrameBatch, lanes: LaneAssignment, f: np.ndarray, i: np.ndarray, j: np.ndarray,
                   dx: np.ndarray, dy: np.ndarray, d2: np.ndarray, code: np.ndarray) -> Edges:
        """Proximity, directional and lateral edges of the close pairs, frame-sorted.

        Column ``2 c`` of the ``[C, 10]`` relation table is "j is r of i", column ``2 c + 1`` the
        reverse, for proximity, directional, lateral, TTC and headway (``c = 0 .. 4``).
        """
        M = batch.valid.shape[1]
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
        # Row-major positions: frame-sorted, since the pairs are. Through the flat array (a row has
        # 10 columns, so a position's parity is its column's) and each gather once: 2-D nonzero,
        # modulo and fancy indexing took three times as long (2026-12-25).
        flat = np.flatnonzero(rel.reshape(-1) >= 0)
        c = flat // rel.shape[1]
        forward = (flat & 1) == 0
        ic, jc = i[c], j[c]
        return Edges(f[c], np.where(forward, jc, ic), np.where(forward, ic, jc), rel.reshape(-1)[flat].astype(np.int64))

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
        # No timing relation from an unknown velocity (NaN: an image track too short to measure
        # one): neither when they would touch nor whether one follows the other can be told.
        allowed = allowed & np.isfinite(dv).all(axis=1)
        reach_x, reach_y = exi + exj, eyi + eyj
        kind = np.maximum(batch.kind.ravel(), 0)
        in_lanes = self.tables.lane_kinds[np.take(kind, at_i)] & self.tables.lane_kinds[np.take(kind, at_j)]
        primary = lanes.primary.ravel()
        li, lj = np.take(primary, at_i), np.take(primary, at_j)
        timing = self.config.timing
        aligned = np.cos(hj - hi) >= np.cos(np.radians(timing.max_heading_diff_deg))
        path = None
        if timing.ttc_model == "path":
            # The risk labeller's in-path test (safety/risk.py; see relations/timing.path_pairs).
            car_following = in_lanes & aligned
            blink = None
            if batch.blinker is not None:
                blink = batch.blinker.copy()
                blink[:, 0] = 0  # the ego's own blinker does not count (the labeller uses its recorded lane change)
                blink = blink.ravel()
            # Only the ego's recorded lane change counts as changing lanes, as for the labeller: a
            # body straddling a border (the other source of a second lane) is not a merge.
            target = np.full(lanes.second.shape, -1, dtype=np.int64)
            target[:, 0] = np.where(batch.ego_invading_lane >= 0, lanes.second[:, 0], -1)
            second = target.ravel()
            width, length = take["width_m"], take["length_m"]
            gap, in_path = path_pairs(
                dx, dy, np.take(width, at_i), np.take(width, at_j), np.take(length, at_i), np.take(length, at_j),
                li, lj, np.take(second, at_i), np.take(second, at_j),
                None if blink is None else np.take(blink, at_i), None if blink is None else np.take(blink, at_j))
            path = (car_following, gap, in_path)
            following = car_following & in_path
        else:
            same_lane = ((li >= 0) & (li == lj)) | (np.abs(dy) < reach_y)
            following = in_lanes & same_lane & aligned
        return timing_relations(
            self.tables, allowed, dx, dy, dv[:, 0], dv[:, 1], reach_x, reach_y,
            np.take(take["speed_mps"], at_i), np.take(take["speed_mps"], at_j), following,
            min_speed_mps=timing.min_follow_speed_mps, max_opening_mps=timing.max_opening_speed_mps, path=path,
        )

    def _triangle(self, M: int) -> tuple[np.ndarray, np.ndarray]:
        if M > _CACHED_TRIANGLE_SLOTS:  # cached per slot count for the life of the extractor: keep them small
            return np.triu_indices(M, 1)
        if M not in self._triangles:
            self._triangles[M] = np.triu_indices(M, 1)
        return self._triangles[M]

    # ------------------------------------------------------------------ nodes

    def _nodes(self, batch: FrameBatch, lanes: LaneAssignment, edges: MergedEdges) -> GraphBatch:
        """The graphs: per frame the entity slots, then its lanes (``lane_0`` ...), then ``road``;
        ``edges`` merged frame by frame (:func:`interleave`).

        Node arrays are filled straight at their positions (what ``assemble`` gives from padded
        ``[F, M + L + 1]`` blocks and a mask, without the blocks: lane and road nodes have no
        position, so their values are NaN).
        """
        F, M = batch.valid.shape
        L = int(lanes.count.max()) if F else 0
        if L > len(self.lane_names):
            self.lane_names = np.asarray([f"lane_{k}" for k in range(L)], dtype=object)
        lane_kind, road_kind = self.kinds
        entities = batch.valid.sum(axis=1)
        per_frame = entities + lanes.count + 1
        node_ptr = np.concatenate([[0], np.cumsum(per_frame)]).astype(np.int64)
        N = int(node_ptr[-1])
        start = node_ptr[:-1]
        valid = batch.valid
        f = np.repeat(np.arange(F), entities)  # the valid slots row-major: frame by frame, slot by slot
        at_entity = start[f] + np.arange(f.shape[0]) - (np.cumsum(entities) - entities)[f]
        lane_frame = np.repeat(np.arange(F), lanes.count)
        lane_slot = np.arange(lane_frame.shape[0]) - np.repeat(np.cumsum(lanes.count) - lanes.count, lanes.count)
        at_lane = start[lane_frame] + entities[lane_frame] + lane_slot
        at_road = node_ptr[1:] - 1
        # The valid slots' flat positions, found once, and np.take of them (a fancy index of the
        # [F * M, 2] rows took 20 times as long): the node values of the valid slots only.
        slots = np.flatnonzero(valid)
        kinds = np.empty(N, dtype=np.int64)
        kinds[at_entity] = np.take(batch.kind.reshape(-1), slots)
        kinds[at_lane] = lane_kind
        kinds[at_road] = road_kind
        values = {}
        entity_values = node_values(np.take(batch.xy_ego_m.reshape(-1, 2), slots, axis=0),
                                    np.take(batch.heading_ego_rad.reshape(-1), slots),
                                    np.take(batch.v_ego_mps.reshape(-1, 2), slots, axis=0))  # fmt: skip
        for name, column in entity_values.items():
            out = np.full(N, np.nan, dtype=np.float32)
            out[at_entity] = column
            values[name] = out
        coded = None
        if batch.node_code is not None:  # the batch's name codes, then the lanes' and the road's
            V = len(batch.node_names)
            codes = np.empty(N, dtype=np.int64)
            codes[at_entity] = np.take(batch.node_code.reshape(-1), slots)
            codes[at_lane] = V + lane_slot
            codes[at_road] = V + L
            vocabulary = (*batch.node_names, *self.lane_names[:L].tolist(), "road")
            # The names looked up from the codes: one take of a small table (1.7 ms per 12,800
            # frames under the line profiler, 2026-12-25), where filling an object array from the
            # batch's padded names and listing it took 2.4 ms.
            node_ids = tuple(np.asarray(vocabulary, dtype=object)[codes].tolist())
            coded = NodeIdCodes(node_ids, codes, vocabulary)
        else:
            ids = np.empty(N, dtype=object)
            ids[at_entity] = batch.node_id[valid]  # (object arrays: the mask is faster than a take)
            ids[at_lane] = self.lane_names[lane_slot]
            ids[at_road] = "road"
            node_ids = tuple(ids.tolist())
        return GraphBatch(
            frame_index=np.asarray(batch.frame_index, dtype=np.int64), node_ptr=node_ptr, node_ids=node_ids,
            node_kind=kinds, node_values={name: values[name] for name in NODE_COLUMNS},
            edge_ptr=np.concatenate([[0], np.cumsum(edges.per_frame)]).astype(np.int64),
            edge_index=edges.index, edge_type=edges.relation, node_id_codes=coded,
        )  # fmt: skip
