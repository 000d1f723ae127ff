"""``run_experiment``: prepare the data once, run every (cell, split) and transfer, keep the outputs current.

Output folder::

    experiment.yaml            the experiment file as given       plan.json   cells, runs, notes
    datasets/<dataset>/        generated clips                    stores/<dataset>/<variant>/
    frames/<dataset>/<key>/    frame tensors for image models     splits/<dataset>/<label>.json
    runs/<task>/<dataset>/<variant>/<model>/split-<i>/            fit output + result.json
    transfer/<task>/<model>/<src>@<variant>/<dst>@<variant>/split-<i>/result.json
    results.csv  summary.json  summary.md  plots/

A run whose ``result.json`` is valid (same fingerprint) is not repeated, so rerunning the same
command after a kill (even SIGKILL) continues with the unfinished runs only.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment import plots, prepare, results
from roadscene2vec.experiment.backends import STOP, _wait_local, open_backend
from roadscene2vec.experiment.execute import clear_cache
from roadscene2vec.experiment.grid import Grid, expand_grid
from roadscene2vec.experiment.loader import ExperimentFile, load_experiment_config
from roadscene2vec.experiment.plan import Prepared, cell_info, finished_result, plan_runs
from roadscene2vec.experiment.protocol import dataset_labels, make_splits, save_splits, store_labels
from roadscene2vec.experiment.resolve import frames_spec, validate_experiment
from roadscene2vec.util.atomic import remove_stale_temporaries, write_json, write_text

#: ``on_run(result, done, total)`` after every finished (or failed) run.
RunCallback = Callable[[dict[str, Any], int, int], None]


@dataclass
class ExperimentReport:
    """What :func:`run_experiment` did.

    Attributes:
        out_dir: Output folder.
        total: Runs of the experiment (fits and transfers).
        reused: Runs finished by an earlier invocation (not repeated).
        ran: Runs executed now that finished.
        failed: Failure records of runs that failed now (``run_id``, ``error``).
        summary: The content of ``summary.json``.
        notes: What was added, skipped or assumed.
        seconds: Wall time [s].
    """

    out_dir: Path
    total: int = 0
    reused: int = 0
    ran: int = 0
    failed: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0


def load_plan(config_path: str | Path, cells: Sequence[str] | None = None,
              splits: int | None = None) -> tuple[ExperimentFile, Grid]:
    """Load, validate and expand an experiment file (no data is made).

    Args:
        config_path: Experiment YAML.
        cells: Keep only the cells whose id (``task/dataset/variant/model``) matches one of these
            shell-style patterns, and the transfers from them (``None``: every cell).
        splits: Run only the first ``splits`` splits of a paper protocol (a compute budget; the
            results of those splits are the same as in the full run and are reused by it).

    Raises:
        ConfigError: Any invalid field (named with the file), or patterns that match no cell.
    """
    file = load_experiment_config(config_path)
    validate_experiment(file)
    if splits is not None:
        protocol = file.config.protocol
        if getattr(protocol, "kind", None) != "paper" or not 1 <= splits <= protocol.splits:
            raise ConfigError(f"{file.path}: --splits {splits}: expected 1..{getattr(protocol, 'splits', '?')} "
                              f"with protocol kind 'paper', found kind {getattr(protocol, 'kind', None)!r}")
        config = file.config.model_copy(update={"protocol": protocol.model_copy(update={"splits": splits})})
        file = dataclasses.replace(file, config=config)
    grid = expand_grid(file)
    if cells is None:
        return file, grid
    keep = tuple(c for c in grid.cells if any(fnmatch.fnmatchcase(c.cell_id, p) for p in cells))
    if not keep:
        raise ConfigError(f"{file.path}: --cells {list(cells)} matches none of the cells "
                          f"{[c.cell_id for c in grid.cells]}")
    transfers = tuple(t for t in grid.transfers if t.source in keep)
    return file, dataclasses.replace(grid, cells=keep, transfers=transfers,
                                     notes=(*grid.notes, f"only the cells matching {list(cells)}"))


def prepare_data(file: ExperimentFile, grid: Grid, out: Path, *, workers: int = 1, scheduler: str | None = None,
                 bar: prepare.BarFactory | None = None) -> tuple[Prepared, list[str]]:
    """Generate, extract and preprocess what the cells and transfers need; make the splits."""
    prepared, notes = Prepared(), []
    infos = {cell: cell_info(file, cell) for cell in grid.cells}
    needed = list(dict.fromkeys([c.dataset for c in grid.cells] + [t.target_dataset for t in grid.transfers]))
    for name in needed:
        prepared.datasets[name] = data = prepare.prepare_dataset(file, name, out, workers=workers, bar=bar)
        notes += data.notes
    graph_uses = [(c.dataset, c.variant) for c in grid.cells if not infos[c].images]
    graph_uses += [(t.target_dataset, t.target_variant) for t in grid.transfers if not infos[t.source].images]
    for dataset, variant in dict.fromkeys(graph_uses):
        store = prepare.prepare_store(file, prepared.datasets[dataset], variant, out, workers=workers,
                                      scheduler=scheduler, bar=bar, datasets=prepared.datasets)
        prepared.stores[(dataset, variant)] = store
        notes += [f"{dataset}/{variant}: {n}" for n in store.notes]
    image_uses = [(c.dataset, c.model) for c in grid.cells if infos[c].images]
    image_uses += [(t.target_dataset, t.source.model) for t in grid.transfers if infos[t.source].images]
    for dataset, model in dict.fromkeys(image_uses):
        spec = frames_spec(file, model)
        if (dataset, spec.key) not in prepared.frames:
            prepared.frames[(dataset, spec.key)] = prepare.prepare_frames(
                prepared.datasets[dataset], spec, out, model=model, bar=bar)
    for dataset, label in dict.fromkeys((c.dataset, infos[c].label) for c in grid.cells):
        data = prepared.datasets[dataset]
        labels = dataset_labels(data.folder, label) if data.folder is not None else store_labels(data.store, label)
        splits = make_splits(labels, file.config.protocol, name=dataset, notes=notes)
        prepared.splits[(dataset, label)] = splits
        save_splits(out / "splits" / dataset / f"{label}.json", splits, dataset=dataset, kind=label,
                    protocol=file.config.protocol.model_dump())
    return prepared, notes


class _Outputs:
    """Keeps ``results.csv``, the summaries and the plots current as runs finish.

    Tables and the finished cell's ROC figure are rewritten after every run; the bar charts (about
    a second each on a loaded 2-core machine) at most every :attr:`BARS_EVERY_S` and at the end.
    """

    BARS_EVERY_S = 20.0

    def __init__(self, out: Path, file: ExperimentFile, total: int, notes: list[str]) -> None:
        self.out, self.file, self.total, self.notes = out, file, total, notes
        self.results: dict[str, dict[str, Any]] = {}
        self.failures: dict[str, dict[str, Any]] = {}
        self._bars_drawn = -float("inf")

    def add(self, result: dict[str, Any], *, write: bool = True) -> None:
        run_id = result["run_id"]
        if result.get("status") == "ok":
            self.results[run_id] = result
            self.failures.pop(run_id, None)
        else:
            self.failures[run_id] = result
        if write:
            self.write(cells=[_cell_key(result)])

    def write(self, cells: list[str] | None = None) -> dict[str, Any]:
        ordered = list(self.results.values())
        summary = results.write_summaries(self.out, self.file, ordered, list(self.failures.values()),
                                          self.total, self.notes)
        if cells is None or time.monotonic() - self._bars_drawn >= self.BARS_EVERY_S:
            for task, table in summary["tables"].items():
                plots.bar_chart(self.out / "plots" / f"bars-{task}.png", task, table)
            self._bars_drawn = time.monotonic()
        by_cell: dict[str, list[dict[str, Any]]] = {}
        for r in ordered:
            by_cell.setdefault(_cell_key(r), []).append(r)
        for key, runs in by_cell.items():
            if cells is None or key in cells:
                transfer = runs[0]["kind"] == "transfer"
                plots.cell_roc(self.out, key, runs, "transfer_roc" if transfer else "test_roc",
                               "transfer" if transfer else "test")
        return summary


def _cell_key(result: dict[str, Any]) -> str:
    prefix = "transfer/" if result["kind"] == "transfer" else ""
    return prefix + result["run_id"].rsplit("/split-", 1)[0]


def _schedule(specs: list[dict[str, Any]], done_ids: set[str], backend, outputs: _Outputs,
              on_run: RunCallback | None, report: ExperimentReport) -> None:
    """Run the specs on ``backend`` (transfers once their source has finished)."""
    waiting = list(specs)
    running: dict[Any, dict[str, Any]] = {}
    finished = len(done_ids)
    while waiting or running:
        for spec in list(waiting):
            if len(running) >= backend.window:
                break
            source = spec.get("source_run_id")
            if source is not None and source in outputs.failures:
                waiting.remove(spec)
                failure = {"run_id": spec["run_id"], "kind": spec["kind"], "cell": spec["cell"], "status": "failed",
                           "split": spec["split_index"], "error": f"source run {source} failed"}
                outputs.add(failure)
                report.failed.append(failure)
                continue
            if source is None or source in done_ids:
                waiting.remove(spec)
                running[backend.submit({**spec, "threads": backend.threads})] = spec
        if not running:
            break  # only transfers whose source is not finished (cannot happen: fits are planned first)
        for future in backend.wait_any(list(running)):
            spec = running.pop(future)
            result = future.result()
            finished += 1
            outputs.add(result)
            if result.get("status") == "ok":
                done_ids.add(spec["run_id"])
                report.ran += 1
            else:
                report.failed.append(result)
            if on_run is not None:
                on_run(result, finished, report.total)


#: True while the runs go to a local process pool (see :func:`_interrupt_on_sigterm`).
_waiting_on_pool = False


def _interrupt_on_sigterm() -> Callable[[], None]:
    """Treat SIGTERM (``kill``, a batch system's time limit) as Ctrl-C while the grid runs.

    Python's default SIGTERM ends the process at once, without ``finally`` blocks, so the local
    worker processes were left training as orphans. Returns the function that puts the previous
    handler back. Only the main thread may set handlers; elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def interrupt(signum, frame) -> None:
        if not STOP.is_set():
            STOP.set()  # local pool runs: the scheduler's wait stops at its next poll (0.5 s)
            if not _waiting_on_pool:
                raise KeyboardInterrupt(f"signal {signum}")

    STOP.clear()
    previous = signal.signal(signal.SIGTERM, interrupt)
    return lambda: signal.signal(signal.SIGTERM, previous)


def run_experiment(config_path: str | Path, out_dir: str | Path, *, workers: int = 1, scheduler: str | None = None,
                   bar: prepare.BarFactory | None = None, on_start: Callable[[int, int], None] | None = None,
                   on_run: RunCallback | None = None, cells: Sequence[str] | None = None,
                   splits: int | None = None) -> ExperimentReport:
    """Run (or continue) an experiment into ``out_dir``.

    Args:
        config_path: Experiment YAML.
        out_dir: Output folder (see the module docstring).
        workers: Local worker processes for the runs (and for generation/extraction).
        scheduler: Dask scheduler address; runs go to the cluster (``workers`` is then ignored
            for the runs).
        bar: Progress bars of the data steps.
        on_start: ``(total runs, already finished)`` once the runs are planned.
        on_run: Called after every run that executes.
        cells: Only the cells matching these patterns (see :func:`load_plan`); the summaries then
            cover those cells only, so give such a run its own ``out_dir``.
        splits: Only the first ``splits`` splits (see :func:`load_plan`).

    Raises:
        ConfigError: Invalid config, data that cannot be split, an unreachable scheduler.
    """
    started = time.perf_counter()
    file, grid = load_plan(config_path, cells, splits)
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for folder in (out, out / "plots", out / "plots" / "roc"):  # leftovers of a killed run's atomic writes
        remove_stale_temporaries(folder)
    write_text(out / "experiment.yaml", file.path.read_text(encoding="utf-8"))
    backend = open_backend(workers, scheduler)  # first: an unreachable scheduler stops the run before any work
    failed = True
    restore = _interrupt_on_sigterm()
    try:
        prepared, notes = prepare_data(file, grid, out, workers=workers, scheduler=scheduler, bar=bar)
        notes = [*grid.notes, *notes]
        specs = plan_runs(file, grid, prepared, out, threads=backend.threads)
        write_json(out / "plan.json", {"experiment": file.name, "backend": backend.description, "notes": notes,
                                       "cells": [c.cell_id for c in grid.cells],
                                       "transfers": [t.cell_id for t in grid.transfers],
                                       "runs": [s["run_id"] for s in specs]})
        report = ExperimentReport(out, total=len(specs), notes=notes)
        outputs = _Outputs(out, file, len(specs), notes)
        done_ids = set()
        for spec in specs:
            result = finished_result(spec)
            if result is not None:
                outputs.add(result, write=False)
                done_ids.add(spec["run_id"])
        report.reused = len(done_ids)
        if on_start is not None:
            on_start(len(specs), report.reused)
        todo = [s for s in specs if s["run_id"] not in done_ids]
        global _waiting_on_pool
        _waiting_on_pool = backend.window > 1 and backend.wait_any is _wait_local
        try:
            _schedule(todo, done_ids, backend, outputs, on_run, report)
        finally:
            _waiting_on_pool = False
        report.summary = outputs.write()
        failed = False
    finally:
        backend.close(failed)
        clear_cache()
        restore()
    report.seconds = time.perf_counter() - started
    return report
