"""A real scene-graph store (written with ``StoreWriter``) whose risk label is learnable.

Risky clips: a car closes in on the ego and has a ``near_coll`` edge to it in the clip's last one
or two frames; the clip collides at its last frame. Safe clips never have a ``near_coll`` edge.
Everything else (cars, lanes, proximity and direction edges) is random, and the same for both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadscene2vec.store import ClipRecord, ExtractedClip, ExtractionInfo, FeatureSpec, StoreWriter
from roadscene2vec.store.synthetic import NODE_KINDS, RELATIONS
from roadscene2vec.types import Labels
from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch

REL = {name: i for i, name in enumerate(RELATIONS)}


def _frame(rng: np.random.Generator, danger: bool):
    n_cars = int(rng.integers(1, 4))
    kind = [0] + [1] * n_cars + [4, 4, 5]
    lanes, road = [1 + n_cars, 2 + n_cars], 3 + n_cars
    src, dst, rel = [0, lanes[0], lanes[1]], [lanes[0], road, road], [REL["isIn"]] * 3
    for car in range(1, 1 + n_cars):
        src.append(car), dst.append(int(rng.choice(lanes))), rel.append(REL["isIn"])
        if rng.random() < 0.6:
            r = REL[str(rng.choice(["near", "visible", "very_near"]))]
            src += [car, 0]
            dst += [0, car]
            rel += [r, r]
        if rng.random() < 0.5:
            src.append(car), dst.append(0), rel.append(REL[str(rng.choice(["inDFrontOf", "atDRearOf"]))])
    if danger:
        src += [1, 0]
        dst += [0, 1]
        rel += [REL["near_coll"]] * 2
    n = len(kind)
    values = {c: np.zeros(n, np.float32) for c in NODE_COLUMNS}
    values["x_ego_m"][1 : 1 + n_cars] = rng.uniform(-30, 30, n_cars)
    values["distance_m"][1 : 1 + n_cars] = np.abs(values["x_ego_m"][1 : 1 + n_cars])
    for c in NODE_COLUMNS:
        values[c][-3:] = np.nan
    return kind, values, np.array([src, dst], np.int64), np.array(rel, np.int64), n


def learnable_clip(number: int, risky: bool, rng: np.random.Generator, period_s: float = 0.1) -> ExtractedClip:
    t = int(rng.integers(5, 9))
    onset = t - int(rng.integers(1, 3)) if risky else t
    frames = [_frame(rng, i >= onset) for i in range(t)]
    index = np.arange(t, dtype=np.int64) * 2
    graphs = GraphBatch(
        frame_index=index,
        node_ptr=np.concatenate([[0], np.cumsum([f[4] for f in frames])]).astype(np.int64),
        node_ids=tuple(f"n{j}" for f in frames for j in range(f[4])),
        node_kind=np.concatenate([f[0] for f in frames]).astype(np.int64),
        node_values={c: np.concatenate([f[1][c] for f in frames]) for c in NODE_COLUMNS},
        edge_ptr=np.concatenate([[0], np.cumsum([f[2].shape[1] for f in frames])]).astype(np.int64),
        edge_index=np.concatenate([f[2] for f in frames], axis=1),
        edge_type=np.concatenate([f[3] for f in frames]),
    )
    labels = Labels(risk_mean=4.5 if risky else 1.5, risk_count=2, collision=risky,
                    collision_frame=int(index[-1]) if risky else None)
    record = ClipRecord(clip_id=f"{number}_synthetic", sequence_number=number, action="synthetic", num_frames=t,
                        frame_period_s=period_s, labels=labels, ignored=False,
                        source_path=f"/synthetic/{number}", metadata={})
    return ExtractedClip(record=record, graphs=graphs, timestamps_s=index * period_s)


def write_store(root: Path, n_clips: int = 120, *, seed: int = 0, risky_share: float = 0.5,
                spec: FeatureSpec | None = None, relations=RELATIONS, sha: str = "b" * 64) -> Path:
    """Write a learnable store of ``n_clips`` clips at ``root``; return ``root``."""
    rng = np.random.default_rng(seed)
    risky = rng.permutation(np.arange(n_clips) < int(n_clips * risky_share))
    info = ExtractionInfo(config={"rules": "default", "ego_kind": "ego"}, sha256=sha, rules="default",
                          node_kinds=NODE_KINDS, relations=tuple(relations))
    with StoreWriter.open(root, extraction=info, feature_spec=spec or FeatureSpec.one_hot(NODE_KINDS)) as writer:
        clips = [learnable_clip(i, bool(risky[i]), rng) for i in range(n_clips)]
        for start in range(0, n_clips, 50):
            writer.write(clips[start : start + 50])
    return Path(root)
