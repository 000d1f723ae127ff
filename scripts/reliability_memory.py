"""Peak memory of extracting one crowded clip (issue #16 target: 4,000 actors x 100 frames < 1 GB).

Writes a synthetic clip (cars on a 40-lane grid around the ego) with the original-layout writer,
then, in a fresh process, runs the per-clip work of ``rs2v extract`` on it (read, plausibility
checks, chunked extraction, conversion to the store's tables) and prints the peak resident
memory. Usage::

    python scripts/reliability_memory.py [--actors 4000] [--frames 100] [--pair-budget N]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def write_crowded_clip(root: Path, actors: int, frames: int) -> Path:
    """A clip of ``actors`` cars (the ego included) for ``frames`` frames at 10 Hz."""
    from roadscene2vec.sources.original.writer import write_clip
    from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels

    out = []
    for t in range(frames):
        x0 = 20.0 * 0.1 * t
        ego = Actor("ego", ActorKind.CAR, (x0, 0.0, 0.0), 0.0, (20.0, 0.0, 0.0), lane_index=0)
        cars = tuple(Actor(f"car_{i}", ActorKind.CAR, (x0 + 8.0 * (i // 40) - 400.0, 3.5 * (i % 40), 0.0), 0.0,
                           (20.0, 0.0, 0.0), lane_index=i % 40) for i in range(actors - 1))  # fmt: skip
        out.append(Frame(frame_index=t, timestamp_s=0.1 * t, ego=ego, actors=cars))
    clip = Clip(clip_id="1_crowded", frames=tuple(out), frame_period_s=0.1, labels=Labels(risk_mean=2.0, risk_count=1))
    return write_clip(clip, root)


def _child(folder: str, pair_budget: int) -> None:
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.work import process_folder

    started = time.perf_counter()
    outcome = process_folder(folder, load_extraction_config(None), prepare=True)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rows = {k: v.num_rows for k, v in outcome.prepared.tables.items()} if outcome.prepared else outcome.skip.reason
    print(json.dumps({"peak_rss_mb": round(peak_mb), "seconds": round(time.perf_counter() - started, 1), "rows": rows}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actors", type=int, default=4000)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--pair-budget", type=int, default=None)
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        from roadscene2vec.store.chunks import DEFAULT_PAIR_BUDGET

        _child(args.child, args.pair_budget or DEFAULT_PAIR_BUDGET)
        return
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        folder = write_crowded_clip(Path(tmp), args.actors, args.frames)
        print(f"wrote {args.actors} actors x {args.frames} frames in {time.perf_counter() - started:.0f} s")
        command = [sys.executable, __file__, "--child", str(folder)]
        result = subprocess.run(command, capture_output=True, text=True, check=False)
        print(result.stdout.strip() or result.stderr[-2000:])


if __name__ == "__main__":
    main()
