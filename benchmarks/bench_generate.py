"""Generation throughput: clips per minute with and without images, against a baseline in the same run.

Baseline: ``SumoSimulator.simulate`` alone in this process (SUMO stepping, state read-out, risk
scoring; no rendering, no writing). Then full ``generate_dataset`` runs with ``--workers`` processes:
without images, with 640x360 camera images (+ boxes), and with camera + bird's-eye images. Each
mode generates ``--clips`` ten-second 10 Hz clips into a fresh temporary folder; clips/min is
extrapolated from the measured wall time (printed), which includes worker start-up; the steady
rate leaves out the first clip of each worker (start-up: process spawn, imports, SUMO start).

Usage: python benchmarks/bench_generate.py [--clips 12] [--workers 2] [--scenario highway-lanechange]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from roadscene2vec.generate import ClipRequest, GenerateConfig, generate_dataset, plan_requests
from roadscene2vec.sources.sumo import SumoSimulator


def _baseline(requests: list[ClipRequest], cache: Path) -> tuple[float, float, float]:
    simulator = SumoSimulator(cache_dir=cache)
    simulator.simulate(requests[0])  # build the networks outside the timing
    started = time.perf_counter()
    actors, vehicles = [], []
    for request in requests:
        result = simulator.simulate(request)
        actors.append(statistics.mean(len(f.actors) for f in result.clip.frames))
        vehicles.append(result.scenario_record["plan"].get("vehicles", 0))
    return time.perf_counter() - started, statistics.mean(actors), statistics.mean(vehicles)


def _run(name: str, config: GenerateConfig) -> tuple[float, float]:
    """Wall time of the run [s] and steady-state seconds per clip (worker start-up excluded)."""
    stamps: list[float] = []
    started = time.perf_counter()
    report = generate_dataset(config, progress=lambda _outcome: stamps.append(time.perf_counter()))
    elapsed = time.perf_counter() - started
    if report.failed:
        raise SystemExit(f"{name}: {len(report.failed)} clips failed: {report.failed[0].error}")
    skip = min(config.workers, len(stamps) - 1)
    steady = (stamps[-1] - stamps[skip - 1]) / (len(stamps) - skip) if skip > 0 else elapsed / len(stamps)
    return elapsed, steady


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenario", action="append", default=None)
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    scenarios = tuple(args.scenario or ["highway-lanechange"])
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-") as tmp:
        root = Path(tmp)
        cache = root / "cache"

        def config(name: str, **kw) -> GenerateConfig:
            return GenerateConfig(out_dir=root / name, scenarios=scenarios, clips=args.clips, seed=1,
                                  workers=args.workers, duration_s=args.seconds, cache_dir=cache, **kw)

        requests = plan_requests(config("plan"))
        base_s, actors, vehicles = _baseline(requests, cache)
        modes = [
            ("no images", config("no-images", images=False, topdown=False)),
            ("camera 640x360", config("camera", images=True, topdown=False)),
            ("camera + top-down", config("camera-topdown", images=True, topdown=True)),
        ]
        base_rate = 60.0 * args.clips / base_s
        print(f"scenarios {', '.join(scenarios)}; {args.clips} clips of {args.seconds:g} s at 10 Hz; "
              f"{vehicles:.1f} vehicles placed per clip, {actors:.1f} actors within 100 m per frame")
        print(f"{'mode':<24}{'wall [s]':>9}{'clips/min':>11}{'steady clips/min':>18}{'vs baseline':>13}")
        print(f"{'baseline (1 process)':<24}{base_s:>9.2f}{base_rate:>11.1f}{base_rate:>18.1f}{1.0:>12.2f}x")
        for name, cfg in modes:
            elapsed, steady = _run(name, cfg)
            rate, steady_rate = 60.0 * args.clips / elapsed, 60.0 / steady
            print(f"{name + f' ({args.workers} w)':<24}{elapsed:>9.2f}{rate:>11.1f}{steady_rate:>18.1f}"
                  f"{rate / base_rate:>12.2f}x")


if __name__ == "__main__":
    main()
