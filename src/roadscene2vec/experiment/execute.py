"""One run of an experiment, where it executes (this process, a worker process or a Dask worker).

A run is described by a plain JSON-compatible dict (its *spec*, made by
:mod:`roadscene2vec.experiment.plan`), so it crosses process and machine boundaries as data.
:func:`execute` trains (``kind: fit``) or scores a finished run's best checkpoint on other data
(``kind: transfer``) and writes ``result.json`` last, atomically: a run folder with a valid
``result.json`` is finished, anything else is redone from scratch. A failure is written to
``failed.json`` (with the error) and returned, not raised, so the other runs go on.
"""

from __future__ import annotations

import os
import shutil
import threading
import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.experiment import provenance
from roadscene2vec.experiment.protocol import SplitIds, split_indices
from roadscene2vec.util.atomic import write_json

RESULT_FILE = "result.json"
FAILED_FILE = "failed.json"
RESULT_FORMAT = "roadscene2vec.experiment-result"
RESULT_VERSION = 1
#: False-positive rates at which ROC curves are kept (101 points, 0..1).
ROC_GRID = np.linspace(0.0, 1.0, 101)

_LOCK = threading.Lock()  # one run at a time per process: seeds and torch threads are process-wide
_CACHE: dict[tuple, Any] = {}


def init_worker(threads: int) -> None:
    """Initializer of local worker processes: their share of the cores as torch threads.

    A worker also exits by itself when the experiment process that started it is gone (killed
    with SIGKILL, say): otherwise it would finish its training run as an orphan, holding cores.
    """
    import torch

    torch.set_num_threads(max(1, int(threads)))
    _watch_parent(os.getppid())


def _watch_parent(parent_pid: int, period_s: float = 1.0) -> None:
    """Start a daemon thread that ends this process once its parent ``parent_pid`` has exited."""

    def watch() -> None:
        while os.getppid() == parent_pid:  # an orphan is re-parented, so its ppid changes
            time.sleep(period_s)
        os._exit(1)  # no cleanup to run: finished runs are already saved atomically

    threading.Thread(target=watch, name="rs2v-parent-watch", daemon=True).start()


def clear_cache() -> None:
    """Drop the data kept for consecutive runs (the runner calls it when an experiment ends)."""
    _CACHE.clear()


def _load(source: dict[str, Any], config) -> Any:
    """The run's data (``ClipData``), cached per process for consecutive runs on the same data."""
    path = Path(source["path"])
    stamp = (path / "manifest.json").stat().st_mtime_ns
    # Everything the loaders read from the config: runs that differ in any of it need other data.
    key = (source["kind"], str(path), stamp, config.task, config.data.frame_labels, config.data.horizon_s,
           config.data.frame_stride, config.after_collision)
    if key not in _CACHE:
        _CACHE.clear()  # one data set in memory at a time
        if source["kind"] == "images":
            from roadscene2vec.train.image_data import image_clip_data

            _CACHE[key] = image_clip_data(path, config)
        else:
            from roadscene2vec.train.data import load_clip_data

            _CACHE[key] = load_clip_data(path, config)
    return _CACHE[key]


def roc_curve_points(pred) -> dict[str, list[float]] | None:
    """The ROC curve of predictions on :data:`ROC_GRID` (``None`` with one class only)."""
    from roadscene2vec.train.metrics import roc_points

    points = roc_points(pred.prob, pred.target)
    if points is None:
        return None
    tpr = np.interp(ROC_GRID, np.asarray(points["fpr"]), np.asarray(points["tpr"]))
    return {"fpr": ROC_GRID.round(4).tolist(), "tpr": tpr.round(5).tolist()}


def run_fit(config, data, split: SplitIds, out_dir: Path, *, write_reports: bool = False) -> dict[str, Any]:
    """Train on ``split``'s training part, select on its validation part, test once on its test part.

    Args:
        config: Resolved ``TrainConfig`` (its seed is the split's).
        data: ``ClipData`` of the run.
        split: Clip ids of the split's parts.
        out_dir: Fit output folder (emptied first).
        write_reports: Also write the fit's ``report/`` (metrics, curves, pictures).

    Returns:
        Metrics, selection, curves and notes (the body of ``result.json``).
    """
    from roadscene2vec.train.fit import fit

    indices, notes = split_indices(data.clip_ids, split)
    if out_dir.exists():
        shutil.rmtree(out_dir)
    result = fit(config, output_dir=out_dir, data=data, split=indices, write_report_files=write_reports)
    history = [{k: v for k, v in h.items() if isinstance(v, int | float) or v is None} for h in result.history]
    return {
        "metrics": {"validation": result.val_metrics, "test": result.test_metrics},
        "curves": {"test_roc": roc_curve_points(result.test_predictions) if result.test_predictions else None},
        "selection": {"best_epoch": result.best_epoch, "epochs_run": result.epochs_run,
                      "stopped_early": result.stopped_early, "monitor": result.monitor,
                      "best_score": None if not np.isfinite(result.best_score) else float(result.best_score)},
        "history": history,
        "split_sizes": {k: int(len(v)) for k, v in (("train", indices.train), ("val", indices.val),
                                                    ("test", indices.test))},
        "notes": [*notes, *result.notes],
    }


def subset(data, keep: set[str]):
    """``data`` restricted to the clips in ``keep`` (same order)."""
    idx = [i for i, c in enumerate(data.clip_ids) if c in keep]
    return replace(data, items=[data.items[i] for i in idx], clip_ids=[data.clip_ids[i] for i in idx],
                   clip_labels=data.clip_labels[np.asarray(idx, dtype=np.int64)],
                   frame_labels=[data.frame_labels[i] for i in idx], notes=list(data.notes))


def run_transfer(spec: dict[str, Any]) -> dict[str, Any]:
    """Score the source run's best checkpoint on the target data (all of it, or the split's test clips)."""
    import json

    from roadscene2vec.train import checkpoint as ckpt
    from roadscene2vec.train.config import validate_config
    from roadscene2vec.train.evaluate import evaluate_checkpoint

    source = Path(spec["source_run"])
    best = source / "best"
    meta = ckpt.read_meta(best)
    config = validate_config(meta.training, f"{best / ckpt.META_FILE}: training")
    target = spec["target"]
    if target["kind"] == "images":
        from roadscene2vec.train.image_data import image_data_for_checkpoint

        data = image_data_for_checkpoint(best, target["path"])
    else:
        data = _load(target, config)
    notes = []
    if spec.get("restrict") is not None:
        data = subset(data, set(spec["restrict"]))
        notes.append(f"same clips as the source: scored on the split's {len(data)} test clip(s) only")
    report = evaluate_checkpoint(best, data=data, data_name=target["path"], part="all")
    original = json.loads((source / RESULT_FILE).read_text(encoding="utf-8"))["metrics"].get("test")
    return {"metrics": {"transfer": report.metrics, "original": original},
            "curves": {"transfer_roc": roc_curve_points(report.predictions)},
            "notes": [*notes, *report.notes]}


def _threads(spec: dict[str, Any], default: int) -> int:
    """Torch threads of the run: the spec's; on a Dask worker the host's share; else ``default``."""
    if spec.get("threads"):
        return int(spec["threads"])
    try:  # on a Dask worker: the host's cores shared among the worker processes there
        from distributed import get_worker

        host = get_worker().address.split("://")[-1].rsplit(":", 1)[0]
    except (ImportError, ValueError):
        return default
    procs = int((spec.get("procs_by_host") or {}).get(host, 1))
    return max(1, (os.cpu_count() or 1) // max(1, procs))


def execute(spec: dict[str, Any]) -> dict[str, Any]:
    """Run one spec; write and return its result (``status`` ``ok``) or failure (``failed``)."""
    with _LOCK:
        return _execute(spec)


def _execute(spec: dict[str, Any]) -> dict[str, Any]:
    from roadscene2vec.train.config import validate_config

    out = Path(spec["out_dir"])
    started = time.perf_counter()
    threads = _threads(spec, int(spec.get("train_config", {}).get("training", {}).get("num_threads", 1)))
    head = {"format": RESULT_FORMAT, "version": RESULT_VERSION, "run_id": spec["run_id"], "kind": spec["kind"],
            "cell": spec["cell"], "split": spec["split_index"], "fingerprint": spec["fingerprint"]}
    try:
        if spec["kind"] == "transfer":
            import torch

            before = torch.get_num_threads()
            torch.set_num_threads(threads)
            try:
                body = run_transfer(spec)
            finally:
                torch.set_num_threads(before)
            loaded = time.perf_counter()
        else:
            tree = spec["train_config"]
            tree = {**tree, "training": {**tree.get("training", {}), "num_threads": threads}}
            config = validate_config(tree, f"run {spec['run_id']}")
            data = _load(spec["data"], config)
            loaded = time.perf_counter()
            body = run_fit(config, data, SplitIds.from_json(spec["split"]), out,
                           write_reports=bool(spec.get("run_reports")))
            body["train_config"] = config.to_dict()
            body["seed"] = config.seed
    except Exception as exc:  # noqa: BLE001 - any failure of one run is recorded, the others go on
        failure = {**head, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                   "traceback": traceback.format_exc(limit=8), "seconds": round(time.perf_counter() - started, 3)}
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / FAILED_FILE, failure)
        return failure
    finished = time.perf_counter()
    result = {**head, "status": "ok", **body,
              "durations_s": {"load": round(loaded - started, 3), "run": round(finished - loaded, 3),
                              "total": round(finished - started, 3)},
              "split_sha256": spec.get("split_sha256"), "inputs": spec.get("inputs", {}),
              "threads": threads, "versions": provenance.package_versions(), "host": provenance.host_info(),
              "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    from roadscene2vec.train.report import json_safe

    result = json_safe(result)
    (out / FAILED_FILE).unlink(missing_ok=True)
    write_json(out / RESULT_FILE, result)
    return result
