"""The experiment's outputs: ``results.csv`` (one row per run), ``summary.json`` and ``summary.md``.

``summary.md`` follows the layout of the paper's tables (roadscene2vec-behaviour.md §9.1): one
table per task, rows metric x dataset, columns models, each value the mean ± sample standard
deviation of the test metric over the protocol's splits; and a transfer table "original /
transfer" per pair. Everything is rewritten atomically from the finished results.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.experiment.config import IMAGE_VARIANT
from roadscene2vec.experiment.loader import ExperimentFile
from roadscene2vec.types.task import Task
from roadscene2vec.util.atomic import write_json, write_text

#: (metric key, table label) per task kind; dotted keys read nested values.
CLIP_METRICS = (("accuracy", "Accuracy"), ("roc_auc", "AUC"), ("mcc", "MCC"), ("f1", "F1"),
                ("average_precision", "AP"))
FRAME_METRICS = (("accuracy", "Accuracy"), ("roc_auc", "AUC"), ("mcc", "MCC"), ("f1", "F1"),
                 ("lead_time.median_lead_time_s", "Median lead time [s]"), ("lead_time.alarm_rate", "Alarm rate"))
TRANSFER_METRICS = (("accuracy", "Accuracy"), ("roc_auc", "AUC"))
_SKIP = {"confusion", "undefined", "threshold", "level", "lead_time_rule"}


def metric(values: dict[str, Any] | None, key: str) -> float:
    """``values[key]`` (dotted for nested) as a float; NaN when missing or null."""
    node: Any = values or {}
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return float(node) if isinstance(node, int | float) and not isinstance(node, bool) else math.nan


def mean_std(values: Sequence[float]) -> dict[str, Any]:
    """Mean, sample standard deviation (0 for one value) and count of the finite values."""
    arr = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    if not len(arr):
        return {"mean": None, "std": None, "n": 0}
    std = float(arr.std(ddof=1)) if len(arr) > 1 else 0.0
    return {"mean": float(arr.mean()), "std": std, "n": int(len(arr))}


def _fmt(stats: dict[str, Any], expected: int) -> str:
    if stats["mean"] is None:
        return "–"
    text = f"{stats['mean']:.4f} ± {stats['std']:.4f}"
    return text + (f" (n={stats['n']})" if stats["n"] < expected else "")


def column_name(cell: dict[str, str], multi_variant: bool) -> str:
    """Table column of a cell: the model, with the extraction variant when a task has several."""
    if multi_variant and cell["variant"] != IMAGE_VARIANT:
        return f"{cell['model']} ({cell['variant']})"
    return cell["model"]


def _flat(prefix: str, values: dict[str, Any] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in (values or {}).items():
        if key in _SKIP:
            continue
        if isinstance(value, dict):
            out.update(_flat(f"{prefix}{key}_", value))
        elif isinstance(value, int | float | str) or value is None:
            out[f"{prefix}{key}"] = value
    return out


def csv_rows(results: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One flat row per finished run (fit or transfer), every scalar metric as a column."""
    rows = []
    for r in results:
        cell = r["cell"]
        row = {"run_id": r["run_id"], "kind": r["kind"], "task": cell["task"], "dataset": cell["dataset"],
               "variant": cell["variant"], "model": cell["model"], "target_dataset": cell.get("target_dataset", ""),
               "target_variant": cell.get("target_variant", ""), "split": r["split"], "seed": r.get("seed", ""),
               **{f"selection_{k}": v for k, v in (r.get("selection") or {}).items()},
               **{f"seconds_{k}": v for k, v in (r.get("durations_s") or {}).items()}}
        for section, values in (r.get("metrics") or {}).items():
            row.update(_flat(f"{section}_", values))
        rows.append(row)
    return rows


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """``rows`` as CSV (columns: the union, in first-seen order), atomically."""
    columns = list(dict.fromkeys(k for row in rows for k in row))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, restval="", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, buffer.getvalue())


def task_tables(file: ExperimentFile, results: list[dict[str, Any]]) -> dict[str, Any]:
    """Per task: ``{"metrics": [...], "columns": [...], "rows": {metric: {dataset: {column: stats}}}}``."""
    config = file.config
    fits = [r for r in results if r["kind"] == "fit"]
    tables: dict[str, Any] = {}
    for task in config.tasks:
        mine = [r for r in fits if r["cell"]["task"] == task]
        if not mine:
            continue
        variants = {r["cell"]["variant"] for r in mine if r["cell"]["variant"] != IMAGE_VARIANT}
        multi = len(variants) > 1
        columns = list(dict.fromkeys(column_name(r["cell"], multi) for r in mine))
        names = FRAME_METRICS if config.task_kind(task) != Task.SEQUENCE_CLASSIFICATION else CLIP_METRICS
        rows: dict[str, Any] = {}
        for key, _label in (*names, ("durations_s.total", "Run time [s]")):
            per_dataset: dict[str, Any] = {}
            for dataset in config.datasets:
                stats = {}
                for column in columns:
                    picked = [r for r in mine if r["cell"]["dataset"] == dataset and column_name(r["cell"], multi) == column]
                    if picked:
                        source = (lambda r: r) if key.startswith("durations_s") else (lambda r: r["metrics"]["test"])
                        stats[column] = mean_std([metric(source(r), key) for r in picked])
                if stats:
                    per_dataset[dataset] = stats
            rows[key] = per_dataset
        tables[task] = {"metrics": [k for k, _ in names], "labels": dict(names), "columns": columns, "rows": rows}
    return tables


def transfer_table(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (task, source, target, model): original (source test) and transfer metrics over the splits."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in results:
        if r["kind"] == "transfer":
            c = r["cell"]
            key = (c["task"], f"{c['dataset']}/{c['variant']}", f"{c['target_dataset']}/{c['target_variant']}", c["model"])
            groups.setdefault(key, []).append(r)
    rows = []
    for (task, source, target, model), runs in groups.items():
        row = {"task": task, "source": source, "target": target, "model": model}
        for key, _ in TRANSFER_METRICS:
            row[key] = {side: mean_std([metric(r["metrics"].get(side), key) for r in runs])
                        for side in ("original", "transfer")}
        rows.append(row)
    return rows


def summary_markdown(file: ExperimentFile, tables: dict[str, Any], transfers: list[dict[str, Any]],
                     status: dict[str, Any]) -> str:
    """The Markdown of ``summary.md``."""
    splits = file.config.protocol.splits
    protocol = file.config.protocol
    lines = [f"# Experiment {file.name}", "",
             f"Protocol: {protocol.kind} ({splits} splits, seed {protocol.seed}); values are test metrics, "
             "mean ± sample standard deviation over the splits (n shown when fewer runs finished).",
             f"Runs: {status['done']} of {status['total']} finished, {status['failed']} failed.", ""]
    for task, table in tables.items():
        lines += [f"## {task} ({file.config.task_kind(task)})", "",
                  "| Metric | Dataset | " + " | ".join(table["columns"]) + " |",
                  "|---|---|" + "---|" * len(table["columns"])]
        labels = {**table["labels"], "durations_s.total": "Run time [s]"}
        for key, per_dataset in table["rows"].items():
            for dataset, stats in per_dataset.items():
                values = [_fmt(stats[c], splits) if c in stats else "–" for c in table["columns"]]
                lines.append(f"| {labels[key]} | {dataset} | " + " | ".join(values) + " |")
        lines.append("")
    if transfers:
        models = list(dict.fromkeys(r["model"] for r in transfers))
        lines += ["## Transfer (original / transfer)", "",
                  "Original: the source's test part; transfer: the target (all clips, or the split's test "
                  "clips when only the extraction differs).", "",
                  "| Task | Experiment | Metric | " + " | ".join(models) + " |", "|---|---|---|" + "---|" * len(models)]
        pairs = list(dict.fromkeys((r["task"], r["source"], r["target"]) for r in transfers))
        for task, source, target in pairs:
            for key, label in TRANSFER_METRICS:
                values = []
                for model in models:
                    row = next((r for r in transfers if (r["task"], r["source"], r["target"], r["model"])
                                == (task, source, target, model)), None)
                    values.append("–" if row is None else
                                  f"{_fmt(row[key]['original'], splits)} / {_fmt(row[key]['transfer'], splits)}")
                lines.append(f"| {task} | {source} → {target} | {label} | " + " | ".join(values) + " |")
        lines.append("")
    if status["failures"]:
        lines += ["## Failed runs", ""] + [f"- `{f['run_id']}`: {f['error']}" for f in status["failures"]] + [""]
    return "\n".join(lines)


def write_summaries(out: Path, file: ExperimentFile, results: list[dict[str, Any]], failures: list[dict[str, Any]],
                    total: int, notes: Sequence[str] = ()) -> dict[str, Any]:
    """Write ``results.csv``, ``summary.json`` and ``summary.md`` atomically; return the summary."""
    tables = task_tables(file, results)
    transfers = transfer_table(results)
    status = {"total": total, "done": len(results), "failed": len(failures),
              "failures": [{"run_id": f["run_id"], "error": f.get("error", "")} for f in failures]}
    write_csv(out / "results.csv", csv_rows(results))
    summary = {"experiment": file.name, "config": str(file.path), "protocol": file.config.protocol.model_dump(),
               "status": status, "tables": tables, "transfer": transfers, "notes": list(notes)}
    write_json(out / "summary.json", summary)
    write_text(out / "summary.md", summary_markdown(file, tables, transfers, status))
    return summary
