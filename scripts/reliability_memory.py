"""Peak memory of extracting one crowded clip (issue #16 target: 4,000 actors x 100 frames < 1 GB).

Writes a synthetic clip (cars on a 40-lane grid around the ego) with the original-layout writer,
in a process of its own, then, in a fresh process, runs the per-clip work of ``rs2v extract`` on
it (``ingest.work.process_folder``: read, plausibility checks, chunked extraction, conversion to
the store's tables) and prints that process's peak resident memory.

The peak is the kernel's ``VmHWM`` of the measuring process. ``getrusage``'s ``ru_maxrss`` is not
used: Linux carries it over ``exec`` from the process that spawned the child, so it reported the
*writer's* peak (1.35 GB for the default clip) rather than the extraction's.

With ``--phases`` a second fresh process repeats the same steps one by one under ``tracemalloc``
and prints, per phase, the memory held after it and the traced peak during it (Python objects
and numpy/Arrow buffers; the interpreter and its libraries, about 90 MB, are not traced).
Usage::

    python scripts/reliability_memory.py [--actors 4000] [--frames 100] [--phases] [--pair-budget N]
    python scripts/reliability_memory.py --folder CLIP_FOLDER [--phases]   # an existing clip
    python scripts/reliability_memory.py --keep DIR                      # keep the written clip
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


def peak_rss_mb() -> float:
    """Peak resident memory of this process [MB] (``VmHWM``; ``ru_maxrss`` where /proc is absent)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _child(folder: str) -> None:
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest.work import process_folder

    started = time.perf_counter()
    outcome = process_folder(folder, load_extraction_config(None), prepare=True)
    rows = {k: v.num_rows for k, v in outcome.prepared.tables.items()} if outcome.prepared else outcome.skip.reason
    print(json.dumps({"peak_rss_mb": round(peak_rss_mb()), "seconds": round(time.perf_counter() - started, 1), "rows": rows}))


def _phases(folder: str, pair_budget: int | None) -> None:
    """The steps of ``process_folder`` one at a time, with traced memory per step."""
    import tracemalloc

    import numpy as np

    from roadscene2vec.extract import GraphExtractor, load_extraction_config
    from roadscene2vec.extract.columnar import batch_from_columns, select_frames
    from roadscene2vec.extract.relations.pairs import DEFAULT_PAIR_BUDGET
    from roadscene2vec.extract.subsample import subsample
    from roadscene2vec.sources.limits import DEFAULT_LIMITS, check_columns
    from roadscene2vec.sources.original.columnar import read_clip_columns
    from roadscene2vec.store.chunks import DEFAULT_PAIR_BUDGET as CHUNK_PAIR_BUDGET
    from roadscene2vec.store.chunks import chunk_positions, concat_graphs
    from roadscene2vec.store.prepared import prepare_clip
    from roadscene2vec.store.records import ExtractedClip
    from roadscene2vec.store.tables import check_graphs

    config = load_extraction_config(None)
    extractor = GraphExtractor(config, pair_budget=pair_budget or DEFAULT_PAIR_BUDGET)
    path = Path(folder)
    tracemalloc.start()
    clock = time.perf_counter()

    def phase(name: str) -> None:
        nonlocal clock
        held, peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        now = time.perf_counter()
        print(f"  {name:<28} held {held / 2**20:7.0f} MB   traced peak {peak / 2**20:7.0f} MB   {now - clock:6.1f} s")
        clock = now

    clip = read_clip_columns(path)
    phase("read (columns)")
    check_columns(clip.columns, path, DEFAULT_LIMITS)
    phase("plausibility checks")
    columns = clip.columns
    positions = subsample(range(columns.num_frames), config.frames_limit)
    parts = []
    for chunk in chunk_positions(positions, np.diff(columns.actor_ptr), CHUNK_PAIR_BUDGET):
        batch = batch_from_columns(select_frames(columns, chunk), config, clip_id=clip.clip_id)
        parts.append(extractor.extract_batch(batch))
        del batch
    phase("extraction (frame chunks)")
    graphs = concat_graphs(parts)
    del parts
    check_graphs(clip.clip_id, graphs, len(config.node_kinds), len(config.relations))
    phase("graphs joined and checked")
    prepared = prepare_clip(ExtractedClip.from_columns(clip, graphs, source_path=folder), config.node_kinds,
                            config.relations)  # fmt: skip
    phase("conversion to tables")
    sizes = {name: round(table.nbytes / 2**20) for name, table in prepared.tables.items()}
    print(f"  tables [MB]: {sizes}; graphs: {graphs.num_frames} frames, {graphs.edge_type.size} edges")
    print(f"  peak RSS of this (traced, slower) process: {peak_rss_mb():.0f} MB")


def _run(*args: str) -> str:
    result = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, check=False)
    return result.stdout.rstrip() or result.stderr[-2000:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actors", type=int, default=4000)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--folder", help="measure this clip folder instead of writing one")
    parser.add_argument("--keep", help="write the clip under this folder and keep it")
    parser.add_argument("--phases", action="store_true", help="also print traced memory per phase")
    parser.add_argument("--pair-budget", type=int, default=None, help="the extractor's pair budget (with --phases)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--child-phases", help=argparse.SUPPRESS)
    parser.add_argument("--write", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(args.child)
        return
    if args.child_phases:
        _phases(args.child_phases, args.pair_budget)
        return
    if args.write:
        print(write_crowded_clip(Path(args.write[0]), int(args.write[1]), int(args.write[2])))
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.folder
        if folder is None:
            started = time.perf_counter()
            root = Path(args.keep or tmp)
            root.mkdir(parents=True, exist_ok=True)
            folder = _run("--write", str(root), str(args.actors), str(args.frames)).splitlines()[-1]
            print(f"wrote {args.actors} actors x {args.frames} frames in {time.perf_counter() - started:.0f} s: {folder}")
        print(_run("--child", folder))
        if args.phases:
            budget = [] if args.pair_budget is None else ["--pair-budget", str(args.pair_budget)]
            print(_run("--child-phases", folder, *budget))


if __name__ == "__main__":
    main()
