"""Synthetic clips and scene-graphs for tests and benchmarks (no simulator, no real rules).

No simulator or extractor is involved: a straight three-lane road, an ego in the middle lane and
a few cars that drift along it; edges follow the default vocabulary's shape (``isIn`` to lanes
and road, proximity and directional relations between the ego and cars, lane order).
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.store.records import ClipRecord, ExtractedClip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels
from roadscene2vec.types.graph import NODE_COLUMNS, FrameGraph, GraphBatch

NODE_KINDS: tuple[str, ...] = ("ego", "car", "truck", "pedestrian", "lane", "road")
RELATIONS: tuple[str, ...] = (
    "isIn", "near_coll", "super_near", "very_near", "near", "visible",
    "inDFrontOf", "inSFrontOf", "atDRearOf", "atSRearOf", "toLeftOf", "toRightOf",
)  # fmt: skip
RELATION_COLORS: dict[str, str] = dict(
    zip(RELATIONS, ("black", "red", "orange", "yellow", "green", "lightgreen",
                    "blue", "navy", "purple", "magenta", "brown", "cyan"), strict=True)
)  # fmt: skip
_BINS_M = (1.2, 2.4, 4.6, 7.6, 15.2)  # near_coll .. visible upper bounds [m]
LANE_WIDTH_M = 3.5


def synthetic_clip(
    clip_number: int, *, num_frames: int = 20, num_cars: int = 8, seed: int = 0, frame_period_s: float = 0.1
) -> ExtractedClip:
    """One synthetic clip (deterministic for given arguments).

    Args:
        clip_number: Integer id (clip id ``"<n>_synthetic"``).
        num_frames: Frames ``T``.
        num_cars: Other vehicles ``K``: each frame has ``K + 5`` nodes (ego, cars, 3 lanes, road).
        seed: Seed of positions and labels.
        frame_period_s: Time between frames [s].
    """
    rng = np.random.default_rng([seed, clip_number])
    lanes_k = 3
    x0 = rng.uniform(-40, 40, num_cars)
    lane = rng.integers(0, lanes_k, num_cars)
    vx = rng.normal(0, 3, num_cars)
    heavy = rng.random(num_cars) < 0.2
    graphs = []
    for t in range(num_frames):
        x = x0 + vx * t * frame_period_s
        y = (1 - lane) * LANE_WIDTH_M + rng.normal(0, 0.2, num_cars)
        ids = ["ego", *(f"car_{i}" for i in range(num_cars)), "lane_left", "lane_middle", "lane_right", "road"]
        kind = [0, *(2 if h else 1 for h in heavy), 4, 4, 4, 5]
        ego_lane, lane_rows = 1, num_cars + 1
        src, dst, rel = [0], [lane_rows + ego_lane], [0]
        for i in range(num_cars):
            car = i + 1
            src.append(car), dst.append(lane_rows + int(lane[i])), rel.append(0)
            dist = float(np.hypot(x[i], y[i]))
            bin_ = int(np.searchsorted(_BINS_M, dist))
            if bin_ < len(_BINS_M):
                src += [car, 0]
                dst += [0, car]
                rel += [1 + bin_, 1 + bin_]
            if dist < 25:
                side = 6 + (0 if x[i] > 0 else 2) + (0 if abs(y[i]) > 1.0 else 1)
                src.append(car), dst.append(0), rel.append(side)
                if lane[i] != ego_lane:
                    src.append(car), dst.append(0), rel.append(10 if lane[i] < ego_lane else 11)
        for j in range(lanes_k):
            src.append(lane_rows + j), dst.append(lane_rows + lanes_k), rel.append(0)
        n = len(ids)
        nan_tail = np.full(lanes_k + 1, np.nan, np.float32)
        values = {
            "x_ego_m": np.concatenate([[0.0], x, nan_tail]),
            "y_ego_m": np.concatenate([[0.0], y, nan_tail]),
            "vx_ego_mps": np.concatenate([[0.0], vx, nan_tail]),
            "vy_ego_mps": np.concatenate([[0.0], np.zeros(num_cars), nan_tail]),
            "heading_ego_rad": np.concatenate([[0.0], rng.normal(0, 0.05, num_cars), nan_tail]),
            "distance_m": np.concatenate([[0.0], np.hypot(x, y), nan_tail]),
        }
        graphs.append((ids, np.asarray(kind), values, np.asarray([src, dst]), np.asarray(rel), n))
    node_counts = [g[5] for g in graphs]
    edge_counts = [g[3].shape[1] for g in graphs]
    batch = GraphBatch(
        frame_index=np.arange(num_frames, dtype=np.int64) * 2 + 100,
        node_ptr=np.concatenate([[0], np.cumsum(node_counts)]).astype(np.int64),
        node_ids=tuple(i for g in graphs for i in g[0]),
        node_kind=np.concatenate([g[1] for g in graphs]).astype(np.int64),
        node_values={k: np.concatenate([g[2][k] for g in graphs]).astype(np.float32) for k in NODE_COLUMNS},
        edge_ptr=np.concatenate([[0], np.cumsum(edge_counts)]).astype(np.int64),
        edge_index=np.concatenate([g[3] for g in graphs], axis=1).astype(np.int64),
        edge_type=np.concatenate([g[4] for g in graphs]).astype(np.int64),
    )
    rated = rng.random() < 0.9
    collision = bool(rng.random() < 0.3)
    labels = Labels(
        risk_mean=float(rng.uniform(1, 5)) if rated else None,
        risk_count=int(rng.integers(1, 4)) if rated else 0,
        collision=collision,
        collision_frame=int(batch.frame_index[-3]) if collision and num_frames >= 3 else None,
    )
    record = ClipRecord(
        clip_id=f"{clip_number}_synthetic",
        sequence_number=clip_number,
        action="synthetic",
        num_frames=num_frames,
        frame_period_s=frame_period_s,
        labels=labels if num_frames >= 3 or not collision else Labels(labels.risk_mean, labels.risk_count),
        ignored=False,
        source_path=f"/synthetic/{clip_number}_synthetic",
        metadata={"seed": seed, "weather": "clear"},
    )
    stamps = np.arange(num_frames) * 2 * frame_period_s
    return ExtractedClip(record=record, graphs=batch, timestamps_s=stamps)


def synthetic_clips(count: int, *, start: int = 0, **kwargs: object) -> list[ExtractedClip]:
    """``count`` synthetic clips numbered ``start ..`` (keyword arguments as :func:`synthetic_clip`)."""
    return [synthetic_clip(start + i, **kwargs) for i in range(count)]  # type: ignore[arg-type]


def synthetic_scene_clip(
    clip_number: int, *, num_frames: int = 10, num_cars: int = 3, seed: int = 0, ignored: bool = False
) -> Clip:
    """A :class:`Clip` (world-frame actors, no graphs) of cars passing an ego on a straight road.

    The ego drives along ``+x`` at 20 m/s in lane 1; car ``i`` is in lane ``i % 3``. Rated
    risky when ``clip_number`` is even; collision flags are left unknown.
    """
    rng = np.random.default_rng([seed, clip_number])
    period = 0.1
    x0, speed = rng.uniform(-30, 30, num_cars), rng.uniform(15, 25, num_cars)
    frames = []
    for t in range(num_frames):
        time_s = t * period
        ego = Actor("ego", ActorKind.CAR, (20.0 * time_s, 0.0, 0.0), 0.0, (20.0, 0.0, 0.0), lane_index=1)
        cars = tuple(
            Actor(f"car_{i}", ActorKind.CAR, (float(x0[i] + speed[i] * time_s), (1 - i % 3) * LANE_WIDTH_M, 0.0),
                  0.0, (float(speed[i]), 0.0, 0.0), lane_index=i % 3)  # fmt: skip
            for i in range(num_cars)
        )
        frames.append(Frame(frame_index=t, timestamp_s=time_s, ego=ego, actors=cars))
    rating = 4.0 if clip_number % 2 == 0 else 2.0
    return Clip(
        clip_id=f"{clip_number}_lanechange",
        frames=tuple(frames),
        frame_period_s=period,
        labels=Labels(risk_mean=rating, risk_count=1),
        metadata={"seed": seed},
        ignored=ignored,
    )


TOY_NODE_KINDS: tuple[str, ...] = ("ego", "car", "road")
TOY_RELATIONS: tuple[str, ...] = ("isIn", "near")


class ToyConfig:
    """Stand-in for ``extract.ExtractionConfig`` used with :class:`ToyExtractor` (tests, benchmarks)."""

    rules = "toy"
    node_kinds = TOY_NODE_KINDS
    relations = TOY_RELATIONS
    relation_colors = {"isIn": "black", "near": "green"}
    near_m = 20.0

    def to_json(self) -> dict[str, object]:
        """JSON form."""
        return {"rules": self.rules, "near_m": self.near_m, "ego_kind": "ego"}

    @property
    def sha256(self) -> str:
        """Fixed hash of this fixed config."""
        return "7" * 64


class ToyExtractor:
    """A tiny extractor: ego, other actors and the road; ``isIn`` road edges, ``near`` ego edges.

    It stands in for ``extract.GraphExtractor`` where a test or benchmark must not depend on the
    real rules. Node values are exact ego-frame kinematics.
    """

    def __init__(self, config: ToyConfig) -> None:
        self.config = config

    def extract_clip(self, clip: Clip) -> GraphBatch:
        """One graph per frame of ``clip``."""
        graphs = []
        for frame in clip.frames:
            actors = (frame.ego, *frame.actors)
            ex, ey = frame.ego.xy_m
            c, s = np.cos(frame.ego.heading_rad), np.sin(frame.ego.heading_rad)
            dx = np.array([a.xy_m[0] - ex for a in actors])
            dy = np.array([a.xy_m[1] - ey for a in actors])
            vx = np.array([a.velocity_mps[0] - frame.ego.velocity_mps[0] for a in actors])
            vy = np.array([a.velocity_mps[1] - frame.ego.velocity_mps[1] for a in actors])
            n = len(actors)
            road = n
            src, dst, rel = list(range(n)), [road] * n, [0] * n
            dist = np.hypot(dx, dy)
            for i in range(1, n):
                if dist[i] < self.config.near_m:
                    src += [i, 0]
                    dst += [0, i]
                    rel += [1, 1]
            nan = [np.nan]
            graphs.append(FrameGraph(
                frame_index=frame.frame_index,
                node_ids=(*(a.actor_id for a in actors), "road"),
                node_kind=[0, *([1] * (n - 1)), 2],
                node_values={
                    "x_ego_m": np.r_[c * dx + s * dy, nan], "y_ego_m": np.r_[-s * dx + c * dy, nan],
                    "vx_ego_mps": np.r_[c * vx + s * vy, nan], "vy_ego_mps": np.r_[-s * vx + c * vy, nan],
                    "heading_ego_rad": np.r_[[a.heading_rad - frame.ego.heading_rad for a in actors], nan],
                    "distance_m": np.r_[dist, nan],
                },
                edge_index=np.array([src, dst]), edge_type=rel,
            ))  # fmt: skip
        return GraphBatch.from_frame_graphs(graphs)


def toy_extractor(config: ToyConfig) -> ToyExtractor:
    """Factory of :class:`ToyExtractor` (module-level, so worker processes can unpickle it)."""
    return ToyExtractor(config)
