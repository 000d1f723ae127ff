"""Extraction throughput on one core: vectorised extractor vs the per-pair oracle, same run.

Frames have an ego and 20 other actors (cars, trucks, a few pedestrians) on a 4-lane road with a
lane layout, spread over +-`SPREAD_M` metres along the road. Prints frames/s of

* ``extract_batch`` on a prebuilt FrameBatch (the hot path),
* ``extract_frames`` from Frame objects (FrameBatch.from_frames included),
* the plain per-pair oracle of tests/extract/oracle.py (the baseline),

for both rule sets, and the speed ratios against the oracle. Rates are per CPU second of this
process pinned to one core. Run: ``python benchmarks/bench_extract.py``
(``--quick`` for a short run). Figures vary with the machine and its load; the ratios are the point.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from extract.oracle import compat_graph, default_graph  # noqa: E402
from roadscene2vec.extract import GraphExtractor, load_extraction_config  # noqa: E402
from roadscene2vec.types import Actor, ActorKind, Frame, Lane, LaneLayout, Waypoint  # noqa: E402

NUM_ACTORS = 20
LANE_WIDTH_M = 3.5


def make_frames(count: int, spread_m: float, seed: int = 0) -> list[Frame]:
    """``count`` frames of a 4-lane road heading in a random direction (world frame)."""
    rng = np.random.default_rng(seed)
    return [_frame(rng, index, spread_m) for index in range(count)]


def _frame(rng: np.random.Generator, index: int, spread_m: float) -> Frame:
    kinds = [ActorKind.CAR] * 14 + [ActorKind.TRUCK] * 3 + [ActorKind.MOTORCYCLE] + [ActorKind.PEDESTRIAN] * 2
    heading = float(rng.uniform(-math.pi, math.pi))
    c, s = math.cos(heading), math.sin(heading)
    ox, oy = (float(v) for v in rng.uniform(-500, 500, 2))
    ego_lane = int(rng.integers(0, 4))

    def world(x: float, y: float) -> tuple[float, float, float]:  # road frame -> world
        return (ox + c * x - s * y, oy + s * x + c * y, 0.0)

    ego = Actor("ego", ActorKind.CAR, world(0.0, 0.0), heading, velocity_mps=(25 * c, 25 * s, 0.0),
                lane_index=ego_lane)
    actors = []
    for k, kind in enumerate(kinds):
        lane = int(rng.integers(0, 4))
        x = float(rng.uniform(-spread_m, spread_m))
        y = (ego_lane - lane) * LANE_WIDTH_M + float(rng.normal(0, 0.4))
        yaw = heading + float(rng.normal(0, 0.05))
        actors.append(Actor(str(k), kind, world(x, y), yaw, velocity_mps=(20 * math.cos(yaw), 20 * math.sin(yaw), 0.0),
                            lane_index=lane if kind is not ActorKind.PEDESTRIAN else None, name="Tesla Model3"))
    lanes = tuple(Lane(k, Waypoint(world(0.0, (ego_lane - k) * LANE_WIDTH_M), width_m=LANE_WIDTH_M)) for k in range(4))
    return Frame(index, 0.1 * index, ego, tuple(actors), lanes=LaneLayout(lanes, ego_lane))


def best_rate(run, items: int, repeats: int) -> float:
    """Items per CPU second of the fastest of ``repeats`` runs.

    CPU time of this process (pinned to one core), so the figure is per core and other jobs on a
    shared machine do not deflate it the way they would wall-clock time.
    """
    best = math.inf
    for _ in range(repeats):
        start = time.process_time()
        run()
        best = min(best, time.process_time() - start)
    return items / best


def bench(rules: str, frames: list[Frame], oracle_frames: int, repeats: int) -> dict[str, float]:
    config = load_extraction_config(rules=rules)
    extractor = GraphExtractor(config)
    batch = extractor.batch(frames)
    graphs = extractor.extract_batch(batch)
    oracle = default_graph if rules == "default" else compat_graph
    subset = frames[:oracle_frames]
    return {
        "edges_per_frame": graphs.edge_type.size / len(frames),
        "batch": best_rate(lambda: extractor.extract_batch(batch), len(frames), repeats),
        "frames": best_rate(lambda: extractor.extract_frames(frames), len(frames), max(1, repeats // 2)),
        "from_frames": best_rate(lambda: extractor.batch(frames), len(frames), max(1, repeats // 2)),
        "oracle": best_rate(lambda: [oracle(f, config) for f in subset], len(subset), 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20000)
    parser.add_argument("--quick", action="store_true", help="fewer frames and repeats")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):  # one core, as the figure is quoted per core
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    count, repeats, oracle_frames = (2000, 3, 100) if args.quick else (args.frames, 7, 400)
    print(f"{count} frames, 1 ego + {NUM_ACTORS} actors each, one core")
    print(f"{'scene':<22}{'rules':<9}{'edges/frame':>12}{'batch f/s':>12}{'Frame f/s':>12}"
          f"{'from_frames':>13}{'oracle f/s':>12}{'batch/oracle':>14}{'Frame/oracle':>14}")
    for scene, spread in (("highway +-60 m", 60.0), ("dense jam +-15 m", 15.0)):
        frames = make_frames(count, spread)
        for rules in ("default", "compat"):
            r = bench(rules, frames, oracle_frames, repeats)
            print(f"{scene:<22}{rules:<9}{r['edges_per_frame']:>12.1f}{r['batch']:>12,.0f}{r['frames']:>12,.0f}"
                  f"{r['from_frames']:>13,.0f}{r['oracle']:>12,.0f}{r['batch'] / r['oracle']:>13.0f}x"
                  f"{r['frames'] / r['oracle']:>13.0f}x")


if __name__ == "__main__":
    main()
