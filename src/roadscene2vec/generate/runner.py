"""Generation runs: plan the clip requests, run them over worker processes, resume interrupted runs.

Determinism: clip ``n``'s request (scenario, seed, severity) depends only on the run seed and
``n`` (``numpy.random.SeedSequence(seed, spawn_key=(n,))``), and each clip is one independent
simulation, so the output is identical for any number of workers and any interruption pattern.

Resuming: clip folders appear atomically (written to a temporary sibling, then renamed), so a
folder that exists is complete; a rerun skips those, deletes leftovers of interrupted writes and
generates the rest. The run's settings are saved as ``<out>/rs2v-generate.json``; a rerun with
settings that would change the data is refused.

Workers are separate processes (``spawn`` start method: libsumo runs one simulation per
process); only small requests and outcomes cross process boundaries. With a Dask scheduler
(``scheduler=`` / ``rs2v generate --scheduler``) the clips run on the cluster's workers instead,
which must see ``out_dir`` at the same path (a shared file system) and, for SUMO, run one thread
each (``dask worker ADDR --nthreads 1``); the clips are the same bytes (one request, one clip).
"""

from __future__ import annotations

import math
import multiprocessing
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec import __version__
from roadscene2vec.errors import ConfigError, RoadScene2VecError, SimulationError
from roadscene2vec.generate.config import GenerateConfig
from roadscene2vec.generate.produce import ClipProducer, clip_folder_name, existing_clip
from roadscene2vec.generate.registry import create_simulator
from roadscene2vec.generate.report import ClipOutcome, GenerateReport
from roadscene2vec.sources.protocol import ClipRequest
from roadscene2vec.util.atomic import remove_stale_temporaries, write_json

MANIFEST = "rs2v-generate.json"
MANIFEST_FORMAT = "roadscene2vec-generate"

ProgressCallback = Callable[[ClipOutcome], None]


def clip_seed(run_seed: int, number: int) -> int:
    """The seed of clip ``number`` (a 31-bit integer)."""
    state = np.random.SeedSequence(run_seed, spawn_key=(number,)).generate_state(1, dtype=np.uint32)
    return int(state[0] >> 1)


def _takes(share: float, index: int) -> bool:
    """Whether item ``index`` of a sequence is one of an exact ``share`` of it (over any prefix)."""
    return math.floor((index + 1) * share + 0.5) > math.floor(index * share + 0.5)


def _planned_severity(config: GenerateConfig, index_in_scenario: int) -> int:
    """Severity by exact shares: collision (3), near miss (2), mild (1) among the risky clips.

    A clip is risky by the exact ``risky_share``; among the risky clips (by their ordinal) an
    exact ``collision_share / risky_share`` collide, and among the rest an exact share are near
    misses, so every level's count is exact over any prefix and the levels interleave evenly.
    """
    risky = config.risky_share
    if risky <= 0 or not _takes(risky, index_in_scenario):
        return 0
    collision = (config.collision_share or 0.0) / risky
    near = (config.near_miss_share or 0.0) / risky
    ordinal = math.floor(index_in_scenario * risky + 0.5)  # risky clips before this one
    if _takes(collision, ordinal):
        return 3
    rest = 1.0 - collision
    ordinal_rest = ordinal - math.floor(ordinal * collision + 0.5)  # risky, non-collision clips before
    if rest > 1e-12 and _takes(min(1.0, near / rest), ordinal_rest):
        return 2
    return 1


def _severity(config: GenerateConfig, index_in_scenario: int, rng: np.random.Generator) -> int:
    """Stratified risky/safe split per scenario (exact share over any prefix), weighted severity."""
    if config.collision_share is not None or config.near_miss_share is not None:
        return _planned_severity(config, index_in_scenario)
    share = config.risky_share
    if not _takes(share, index_in_scenario):
        return 0
    weights = np.asarray(config.severity_weights)
    if np.allclose(weights, weights[0]):
        return 1 + math.floor(index_in_scenario * share + 0.5) % 3  # cycle 1, 2, 3 over the risky clips
    return int(rng.choice([1, 2, 3], p=weights / weights.sum()))


def plan_requests(config: GenerateConfig) -> list[ClipRequest]:
    """The requests of every clip of the run, in clip-number order."""
    requests = []
    for i in range(config.clips):
        number = config.start_number + i
        scenario = config.scenarios[i % len(config.scenarios)]
        seed = clip_seed(config.seed, number)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
        severity = _severity(config, i // len(config.scenarios), rng)
        options = {**config.options, "severity": severity}
        if severity == 3 and config.collision_retries:
            options["collision_retries"] = config.collision_retries
        if severity and config.injections:
            options["injection"] = config.injections[int(rng.integers(len(config.injections)))]
        requests.append(ClipRequest(clip_number=number, scenario=scenario, seed=seed, fps_hz=config.fps_hz,
                                    duration_s=config.duration_s, options=options))
    return requests


def check_resumable(config: GenerateConfig) -> dict | None:
    """Refuse a folder generated with other settings (before any work); its saved settings, if any.

    Raises:
        ConfigError: An unreadable manifest, or one recording other settings (named with both values).
    """
    import json

    path = config.out_dir / MANIFEST
    if not path.is_file():
        return None
    try:
        saved = json.loads(path.read_text(encoding="utf-8")).get("config", {})
    except (OSError, ValueError, AttributeError) as exc:
        raise ConfigError(f"{path}: unreadable generation manifest ({exc}); remove it or use another --out") from exc
    changed = config.differences(saved)
    if changed:
        detail = ", ".join(f"{k}: was {saved.get(k)!r}, now {config.to_json()[k]!r}" for k in changed)
        raise ConfigError(
            f"{config.out_dir}: holds clips generated with other settings ({detail}); "
            "rerun with the same settings to resume, or choose another --out"
        )
    return saved


def _check_manifest(config: GenerateConfig) -> None:
    """Refuse to resume a folder generated with different settings; record ours."""
    saved = check_resumable(config)
    if saved is not None and int(saved.get("clips", 0)) > config.clips:  # keep the larger request on record
        return
    path = config.out_dir / MANIFEST
    write_json(path, {"format": MANIFEST_FORMAT, "version": __version__, "config": config.to_json()})


def _simulator_settings(config: GenerateConfig) -> dict:
    return {"cache_dir": config.cache_dir}


_PRODUCER: ClipProducer | None = None


def _init_worker(config_json: dict) -> None:
    global _PRODUCER
    config = GenerateConfig(**config_json)
    _PRODUCER = ClipProducer(config, create_simulator(config.simulator, _simulator_settings(config)))


def _run_one(request: ClipRequest) -> ClipOutcome:
    assert _PRODUCER is not None, "worker not initialised"
    return _safe_produce(_PRODUCER, request)


def _safe_produce(producer: ClipProducer, request: ClipRequest) -> ClipOutcome:
    started = time.perf_counter()
    try:
        return producer.produce(request)
    except (RoadScene2VecError, OSError) as exc:  # OSError: the clip could not be written (disk full...)
        return ClipOutcome(request.clip_number, clip_folder_name(request), request.scenario, "failed",
                           int(request.options.get("severity", 0)), seconds=time.perf_counter() - started,
                           error=f"{type(exc).__name__}: {exc}")


def check_run(config: GenerateConfig):
    """Check what can be checked before a run starts; return the simulator adapter.

    Raises:
        ConfigError: A scenario the simulator lacks, an injection kind a scenario cannot inject,
            or ``out_dir`` exists and is not a folder.
        MissingExtraError: The simulator's adapter cannot be imported.
    """
    simulator = create_simulator(config.simulator, _simulator_settings(config))
    unknown = [name for name in config.scenarios if name not in simulator.scenarios()]
    if unknown:
        raise ConfigError(
            f"scenarios: simulator {config.simulator!r} has {', '.join(simulator.scenarios())}, found {unknown}"
        )
    _check_injections(config, simulator)
    if config.out_dir.exists() and not config.out_dir.is_dir():
        raise ConfigError(f"out_dir: expected a folder (new or from an earlier run), found a file: {config.out_dir}")
    return simulator


def _check_injections(config: GenerateConfig, simulator) -> None:
    """Every requested injection kind must be one every requested scenario can inject.

    Simulators without an ``injection_kinds(scenario)`` method inject nothing (highway-env's
    collisions are natural), so asking them for injections is an error rather than ignored.
    """
    kinds_of = getattr(simulator, "injection_kinds", None)
    planned = [name for name in ("collision_share", "near_miss_share") if getattr(config, name) is not None]
    if planned and kinds_of is None:
        raise ConfigError(
            f"{planned[0]}: simulator {config.simulator!r} injects no unsafe behaviour, so it cannot plan "
            f"collisions or near misses, found {getattr(config, planned[0])}; use risky_share"
        )
    if not config.injections:
        return
    if kinds_of is None:
        raise ConfigError(
            f"injections: simulator {config.simulator!r} injects no unsafe behaviour (its risky clips come "
            f"from its own dynamics), found {list(config.injections)}; drop --injection"
        )
    for scenario in config.scenarios:
        supported = tuple(kinds_of(scenario))
        unknown = [kind for kind in config.injections if kind not in supported]
        if unknown:
            raise ConfigError(
                f"injections: scenario {scenario!r} of {config.simulator!r} supports "
                f"{', '.join(supported) or 'none'}, found {unknown}"
            )


def _prepare_out_dir(out_dir: Path) -> None:
    """Create the dataset folder and remove leftovers of interrupted writes."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(out_dir)
    except OSError as exc:
        raise ConfigError(f"out_dir: cannot create or clean the folder {out_dir} ({exc.strerror or exc})") from exc


def generate_dataset(config: GenerateConfig, *, progress: ProgressCallback | None = None,
                     scheduler: str | None = None, client: Any = None) -> GenerateReport:
    """Generate (or finish generating) the dataset described by ``config``.

    Args:
        config: Run settings.
        progress: Called once per clip as it completes (also for clips already on disk).
        scheduler: Dask scheduler address (``tcp://host:port``): the clips run on its workers
            (``config.workers`` is then ignored). ``out_dir`` must be the same path there.
        client: A ``dask.distributed.Client`` to run on instead of ``scheduler``.

    Returns:
        The run report (outcomes in clip-number order, label balance, timing).

    Raises:
        ConfigError: Invalid settings, a scenario the simulator lacks, ``out_dir`` is a file or
            cannot be created, it holds a run with other settings, or the scheduler is unreachable.
        MissingExtraError: The simulator's adapter cannot be imported, or ``scheduler`` without
            the ``dask`` extra.
    """
    started = time.perf_counter()
    simulator = check_run(config)
    _prepare_out_dir(config.out_dir)
    _check_manifest(config)
    requests = plan_requests(config)
    outcomes: dict[int, ClipOutcome] = {}
    pending = []
    for request in requests:
        if existing_clip(config.out_dir, request):
            _record(ClipOutcome(request.clip_number, clip_folder_name(request), request.scenario, "existing",
                                int(request.options.get("severity", 0))), outcomes, progress)
        else:
            pending.append(request)
    if pending and (scheduler or client is not None):
        _run_dask(config, pending, outcomes, progress, scheduler, client)
    elif pending and config.workers == 1:
        producer = ClipProducer(config, simulator)
        for request in pending:
            _record(_safe_produce(producer, request), outcomes, progress)
    elif pending:
        _run_pool(config, pending, outcomes, progress)
    ordered = tuple(outcomes[r.clip_number] for r in requests)
    return GenerateReport(out_dir=config.out_dir, outcomes=ordered, elapsed_s=time.perf_counter() - started)


def _record(outcome: ClipOutcome, outcomes: dict[int, ClipOutcome], progress: ProgressCallback | None) -> None:
    """Keep a finished (or already existing) clip's outcome, by clip number, and report it."""
    outcomes[outcome.number] = outcome
    if progress is not None:
        progress(outcome)


def _run_pool(config: GenerateConfig, pending: list[ClipRequest], outcomes: dict[int, ClipOutcome],
              progress: ProgressCallback | None) -> None:
    workers = min(config.workers, len(pending))
    context = multiprocessing.get_context("spawn")
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_init_worker,
                                   initargs=(config.to_json(),))
    try:
        # keep a bounded number of tasks in flight so an interruption wastes little work
        queue = list(reversed(pending))
        running = set()
        while queue or running:
            while queue and len(running) < 2 * workers:
                running.add(executor.submit(_run_one, queue.pop()))
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                _record(future.result(), outcomes, progress)
    except BrokenProcessPool as exc:  # a worker died (killed, out of memory, simulator crash)
        executor.shutdown(wait=False, cancel_futures=True)
        raise SimulationError(
            f"a worker process died ({exc}); finished clips are kept, rerun the same command to resume"
        ) from exc
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


_DASK_LOCAL = threading.local()  # per Dask worker thread: {config JSON text: ClipProducer}


def _dask_produce(config_json: dict, request: ClipRequest) -> ClipOutcome:
    """One clip on a Dask worker (the producer is built once per worker thread and config)."""
    import json

    key = json.dumps(config_json, sort_keys=True, default=str)
    producers = getattr(_DASK_LOCAL, "producers", None)
    if producers is None:
        producers = _DASK_LOCAL.producers = {}
    if key not in producers:
        config = GenerateConfig(**config_json)
        producers[key] = ClipProducer(config, create_simulator(config.simulator, _simulator_settings(config)))
    return _safe_produce(producers[key], request)


def _run_dask(config: GenerateConfig, pending: list[ClipRequest], outcomes: dict[int, ClipOutcome],
              progress: ProgressCallback | None, scheduler: str | None, client: Any) -> None:
    from roadscene2vec.errors import require_module
    from roadscene2vec.util.dask_client import connect_scheduler

    distributed = require_module("dask.distributed", "dask")
    own = client is None
    if own:
        client = connect_scheduler(scheduler)
    config_json = config.to_json()
    running: list = []
    try:
        window = 2 * max(1, sum(client.nthreads().values()))  # few in flight: an interruption wastes little
        queue = list(reversed(pending))
        while queue or running:
            while queue and len(running) < window:
                request = queue.pop()
                running.append(client.submit(_dask_produce, config_json, request, pure=False,
                                             key=f"rs2v-generate-{request.clip_number}-{time.monotonic_ns()}"))
            done, rest = distributed.wait(running, return_when="FIRST_COMPLETED")
            running = list(rest)
            for future in done:
                _record(future.result(), outcomes, progress)
    except BaseException:
        for future in running:
            future.cancel()
        raise
    finally:
        if own:
            client.close()


def demo_config(out_dir: str | Path, *, clips: int = 24, seed: int = 0, workers: int = 2,
                images: bool = True) -> GenerateConfig:
    """The default dataset of ``make demo``: SUMO, highway and urban clips, half of them risky."""
    return GenerateConfig(out_dir=Path(out_dir), simulator="sumo", scenarios=("highway-lanechange", "urban"),
                          clips=clips, seed=seed, workers=workers, images=images)
