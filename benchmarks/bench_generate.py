"""Generation throughput: clips per minute with and without images, against a baseline in the same run.

Baseline: ``SumoSimulator.simulate`` alone in this process (SUMO stepping, state read-out, risk
scoring; no rendering, no writing). Then full ``generate_dataset`` runs with ``--workers`` processes:
without images, with 640x360 camera images (+ boxes), and with camera + bird's-eye images. Each
mode generates ``--clips`` ten-second 10 Hz clips into a fresh temporary folder; clips/min is
extrapolated from the measured wall time (printed), which includes worker start-up; the steady
rate leaves out the first clip of each worker (start-up: process spawn, imports, SUMO start).
``CPU s/clip`` is the CPU time of this process and its workers together per clip, and
``CPU-bound clips/min`` is what that gives on ``--workers`` fully used cores: on a machine shared
with other jobs it moves much less than the wall-time figures. The load average (1 min) is
printed before every mode.

``--stages`` adds a per-stage breakdown of the camera + bird's-eye mode, measured in this process
(one worker, ``--stage-clips`` clips after one warm-up clip per scenario): each stage's own
CPU time per clip (time in nested stages is counted once, in the innermost one), found by
wrapping the functions that do the work; CPU time, because the wall time of a shared machine
mostly measures the other jobs. Stages whose function a version of the code lacks are
left out, so the same script measures older code too (``PYTHONPATH=<other checkout>/src``).

Usage: python benchmarks/bench_generate.py [--clips 12] [--workers 2] [--scenario highway-lanechange]
    [--stages] [--stage-clips 8] [--modes no-images,camera,camera-topdown]
"""

from __future__ import annotations

import argparse
import functools
import importlib
import os
import resource
import statistics
import tempfile
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from roadscene2vec.generate import ClipRequest, GenerateConfig, generate_dataset, plan_requests
from roadscene2vec.sources.sumo import SumoSimulator

#: (module, attribute, stage name): the functions timed by ``--stages``. ``Class.method`` attributes
#: are allowed. Missing ones are skipped (older or newer code).
STAGES = (
    ("roadscene2vec.generate.produce", "ClipProducer.produce", "other (producer, labels)"),
    ("roadscene2vec.sources.sumo.simulator", "SumoSimulator.simulate", "sim: SUMO start, stepping, control"),
    ("roadscene2vec.sources.sumo.state", "StateReader.frame", "sim: state read-out"),
    ("roadscene2vec.sources.sumo.simulator", "score_clip", "sim: risk scoring"),
    ("roadscene2vec.render", "render_camera", "camera: other (view, object fill)"),
    ("roadscene2vec.render.dashcam", "backdrop", "camera: sky + tree line"),
    ("roadscene2vec.render.dashcam", "draw_treeline", "camera: sky + tree line"),
    ("roadscene2vec.render.dashcam", "sky_layer", "camera: sky + tree line"),
    ("roadscene2vec.render.dashcam", "scene_objects", "camera: 3-D objects (build, assemble)"),
    ("roadscene2vec.render.dashcam", "assemble", "camera: 3-D objects (build, assemble)"),
    ("roadscene2vec.render.dashcam", "draw_ground", "camera: road surface + markings"),
    ("roadscene2vec.render.dashcam", "ground_truth_boxes", "camera: ground-truth boxes"),
    ("roadscene2vec.render", "render_topdown", "bird's-eye render"),
    ("roadscene2vec.sources.original.images", "encode_image", "image encoding (JPEG)"),
    ("roadscene2vec.sources.original.writer", "encode_image", "image encoding (JPEG)"),
    ("roadscene2vec.sources.original", "write_clip", "write: files"),
    ("roadscene2vec.sources.original.writer", "encode_frame", "write: frame JSON records"),
    ("roadscene2vec.sources.original.writer", "_dumps", "write: JSON text"),
    ("roadscene2vec.sources.original.writer", "_exact_sidecar", "write: exact-values sidecar"),
)


def _cpu_s() -> float:
    """CPU time [s] of this process plus its finished (waited-for) children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def _baseline(requests: list[ClipRequest], cache: Path) -> tuple[float, float, float, float]:
    simulator = SumoSimulator(cache_dir=cache)
    simulator.simulate(requests[0])  # build the networks outside the timing
    started, cpu = time.perf_counter(), _cpu_s()
    actors, vehicles = [], []
    for request in requests:
        result = simulator.simulate(request)
        actors.append(statistics.mean(len(f.actors) for f in result.clip.frames))
        vehicles.append(result.scenario_record["plan"].get("vehicles", 0))
    return time.perf_counter() - started, _cpu_s() - cpu, statistics.mean(actors), statistics.mean(vehicles)


def _run(name: str, config: GenerateConfig) -> tuple[float, float, float]:
    """Wall time of the run [s], steady-state seconds per clip (start-up excluded), CPU time [s]."""
    stamps: list[float] = []
    started, cpu = time.perf_counter(), _cpu_s()
    report = generate_dataset(config, progress=lambda _outcome: stamps.append(time.perf_counter()))
    elapsed, cpu = time.perf_counter() - started, _cpu_s() - cpu
    if report.failed:
        raise SystemExit(f"{name}: {len(report.failed)} clips failed: {report.failed[0].error}")
    skip = min(config.workers, len(stamps) - 1)
    steady = (stamps[-1] - stamps[skip - 1]) / (len(stamps) - skip) if skip > 0 else elapsed / len(stamps)
    return elapsed, steady, cpu


class _StageClock:
    """Own (exclusive) CPU time per stage of wrapped functions [s]; nested calls are subtracted.

    Each call is timed with the CPU clock of its own thread, so work in the producer's encoder
    thread is counted once, in its stage, whatever the main thread does meanwhile.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._local = threading.local()
        self._lock = threading.Lock()
        self._undo: list[Callable[[], None]] = []

    def wrap(self, module_name: str, attribute: str, stage: str) -> bool:
        try:
            owner: Any = importlib.import_module(module_name)
        except ImportError:
            return False
        *path, name = attribute.split(".")
        for part in path:
            owner = getattr(owner, part, None)
        if owner is None or not callable(getattr(owner, name, None)):
            return False
        original = getattr(owner, name)
        if isinstance(owner, type):
            original = owner.__dict__[name]

        @functools.wraps(original)
        def timed(*args: Any, **kwargs: Any) -> Any:
            children = self._local.__dict__.setdefault("children", [])
            start = time.thread_time()
            children.append(0.0)
            try:
                return original(*args, **kwargs)
            finally:
                elapsed = time.thread_time() - start
                with self._lock:
                    self.seconds[stage] += elapsed - children.pop()
                if children:
                    children[-1] += elapsed

        setattr(owner, name, timed)
        self._undo.append(lambda: setattr(owner, name, original))
        return True

    def restore(self) -> None:
        for undo in reversed(self._undo):
            undo()
        self._undo.clear()


def _stages(root: Path, scenarios: tuple[str, ...], clips: int, seconds: float) -> None:
    """Print the per-stage breakdown of camera + bird's-eye generation in this process."""
    from roadscene2vec.generate.produce import ClipProducer

    try:
        import cv2

        cv2.setNumThreads(1)  # as in a generator worker: one core each
    except ImportError:
        pass
    cache = root / "cache"

    def config(name: str, count: int) -> GenerateConfig:
        return GenerateConfig(out_dir=root / name, scenarios=scenarios, clips=count, seed=1, workers=1,
                              duration_s=seconds, cache_dir=cache, images=True, topdown=True)

    simulator = SumoSimulator(cache_dir=cache)
    warm = ClipProducer(config("stages-warm", len(scenarios)), simulator)
    for request in plan_requests(config("stages-warm", len(scenarios))):
        warm.produce(request)  # networks, meshes, caches: what a worker has after its first clip
    clock = _StageClock()
    wrapped = [stage for module, attribute, stage in STAGES if clock.wrap(module, attribute, stage)]
    producer = ClipProducer(config("stages", clips), simulator)
    load = _load()
    started, cpu = time.perf_counter(), time.process_time()
    try:
        for request in plan_requests(config("stages", clips)):
            producer.produce(request)
    finally:
        clock.restore()
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    print(f"\nstages of camera + top-down, one process, {clips} clips (load {load}): "
          f"{wall / clips * 1e3:.0f} ms/clip wall, {cpu / clips * 1e3:.0f} ms/clip CPU "
          f"({60.0 * clips / cpu:.0f} clips per CPU-minute)")
    print(f"{'stage':<40}{'CPU ms/clip':>12}{'share':>8}")
    for stage in dict.fromkeys(wrapped):
        spent = clock.seconds.get(stage, 0.0)
        print(f"{stage:<40}{spent / clips * 1e3:>12.1f}{spent / cpu * 100:>7.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenario", action="append", default=None)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--modes", default="no-images,camera,camera-topdown",
                        help="comma-separated subset of no-images, camera, camera-topdown")
    parser.add_argument("--stages", action="store_true", help="also print the per-stage breakdown")
    parser.add_argument("--stage-clips", type=int, default=8)
    args = parser.parse_args()
    scenarios = tuple(args.scenario or ["highway-lanechange"])
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-") as tmp:
        root = Path(tmp)
        cache = root / "cache"

        def config(name: str, **kw: Any) -> GenerateConfig:
            return GenerateConfig(out_dir=root / name, scenarios=scenarios, clips=args.clips, seed=1,
                                  workers=args.workers, duration_s=args.seconds, cache_dir=cache, **kw)

        requests = plan_requests(config("plan"))
        load = _load()
        base_s, base_cpu, actors, vehicles = _baseline(requests, cache)
        all_modes = {
            "no-images": ("no images", config("no-images", images=False, topdown=False)),
            "camera": ("camera 640x360", config("camera", images=True, topdown=False)),
            "camera-topdown": ("camera + top-down", config("camera-topdown", images=True, topdown=True)),
        }
        modes = [all_modes[name.strip()] for name in args.modes.split(",") if name.strip()]
        base_rate = 60.0 * args.clips / base_s
        print(f"scenarios {', '.join(scenarios)}; {args.clips} clips of {args.seconds:g} s at 10 Hz; "
              f"{vehicles:.1f} vehicles placed per clip, {actors:.1f} actors within 100 m per frame; "
              f"{os.cpu_count()} cores")
        print(f"{'mode':<24}{'load':>6}{'wall [s]':>9}{'clips/min':>11}{'steady clips/min':>18}{'vs baseline':>13}"
              f"{'CPU s/clip':>12}{'CPU-bound clips/min':>21}")
        print(f"{'baseline (1 process)':<24}{load:>6}{base_s:>9.2f}{base_rate:>11.1f}{base_rate:>18.1f}{1.0:>12.2f}x"
              f"{base_cpu / args.clips:>12.3f}{60.0 * args.clips / base_cpu:>21.1f}")
        for name, cfg in modes:
            load = _load()
            elapsed, steady, cpu = _run(name, cfg)
            rate, steady_rate = 60.0 * args.clips / elapsed, 60.0 / steady
            print(f"{name + f' ({args.workers} w)':<24}{load:>6}{elapsed:>9.2f}{rate:>11.1f}{steady_rate:>18.1f}"
                  f"{rate / base_rate:>12.2f}x{cpu / args.clips:>12.3f}"
                  f"{60.0 * args.clips * args.workers / cpu:>21.1f}")
        if args.stages:
            _stages(root, scenarios, args.stage_clips, args.seconds)


if __name__ == "__main__":
    main()
