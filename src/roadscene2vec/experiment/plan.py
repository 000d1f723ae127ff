"""From a grid and its prepared data to run specs: one per cell and split, one per transfer and split.

A spec is a plain dict (see :mod:`roadscene2vec.experiment.execute`). Its ``fingerprint`` hashes
what determines the result (resolved training config without threads and loggers, data content
hashes, split clip ids), so a rerun recognises finished runs, and redoes runs whose inputs changed.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.experiment import provenance
from roadscene2vec.experiment.execute import RESULT_FILE, RESULT_FORMAT
from roadscene2vec.experiment.grid import Cell, Grid, TransferCell
from roadscene2vec.experiment.loader import ExperimentFile
from roadscene2vec.experiment.prepare import DatasetData, FramesData, StoreData
from roadscene2vec.experiment.protocol import SplitIds
from roadscene2vec.experiment.resolve import frames_spec, label_kind, reads_images, train_config


@dataclass
class Prepared:
    """The experiment's data, made by :mod:`roadscene2vec.experiment.prepare`.

    Attributes:
        datasets: Dataset name -> its data.
        stores: ``(dataset, variant)`` -> store.
        frames: ``(dataset, frames key)`` -> preprocessed frames.
        splits: ``(dataset, label kind)`` -> the protocol's splits.
    """

    datasets: dict[str, DatasetData] = field(default_factory=dict)
    stores: dict[tuple[str, str], StoreData] = field(default_factory=dict)
    frames: dict[tuple[str, str], FramesData] = field(default_factory=dict)
    splits: dict[tuple[str, str], list[SplitIds]] = field(default_factory=dict)


@dataclass(frozen=True)
class CellInfo:
    """What a cell needs: its training config, data kind, split key and frames settings."""

    config: Any
    images: bool
    label: str
    frames_key: str | None


def cell_info(file: ExperimentFile, cell: Cell) -> CellInfo:
    """Resolve a cell's training config and what its data is."""
    config = train_config(file, cell.model, cell.task, {"dataset": cell.dataset, "extraction": cell.variant})
    images = reads_images(config.model.name)
    return CellInfo(config, images, label_kind(config), frames_spec(file, cell.model).key if images else None)


def data_source(prepared: Prepared, dataset: str, variant: str, info: CellInfo) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(source, inputs)``: where a run reads its data, and the content hashes that identify it."""
    base = {"dataset": dataset, "dataset_sha256": prepared.datasets[dataset].sha256}
    if info.images:
        frames = prepared.frames[(dataset, str(info.frames_key))]
        return ({"kind": "images", "path": str(frames.path)},
                {**base, "frames": info.frames_key, "frames_sha256": frames.sha256})
    store = prepared.stores[(dataset, variant)]
    return ({"kind": "graphs", "path": str(store.path)},
            {**base, "variant": variant, "store_sha256": store.sha256, "extraction_sha256": store.extraction_sha256})


def fit_spec(file: ExperimentFile, cell: Cell, info: CellInfo, split: SplitIds, prepared: Prepared,
             out: Path, threads: int | None) -> dict[str, Any]:
    """The spec of one (cell, split) training run."""
    seed = file.config.protocol.seed + split.index
    # Only the fields that were set: the trainer rejects explicit fields a model does not take.
    tree = {**info.config.model_dump(mode="json", exclude_unset=True), "seed": seed}
    full = {**info.config.to_dict(), "seed": seed}
    source, inputs = data_source(prepared, cell.dataset, cell.variant, info)
    # The split count is left out: split i of the paper protocol depends on its seed and fractions
    # only (and the split's own hash is in), so a 3-split run's results count in a later 5-split run.
    protocol = {k: v for k, v in file.config.protocol.model_dump().items() if k != "splits"}
    inputs = {**inputs, "protocol": protocol, "split_sha256": split.sha256}
    run_id = f"{cell.cell_id}/split-{split.index}"
    return {"kind": "fit", "run_id": run_id, "cell": _cell_json(cell), "split_index": split.index,
            "out_dir": str(out / "runs" / run_id), "train_config": tree, "data": source,
            "split": split.to_json(), "split_sha256": split.sha256, "inputs": inputs, "threads": threads,
            "run_reports": file.config.run_reports, "fingerprint": provenance.fingerprint(full, inputs)}


def transfer_spec(file: ExperimentFile, transfer: TransferCell, info: CellInfo, source: dict[str, Any],
                  prepared: Prepared, out: Path, threads: int | None) -> dict[str, Any]:
    """The spec of scoring one source run (split ``i``) on the transfer target."""
    target, target_inputs = data_source(prepared, transfer.target_dataset, transfer.target_variant, info)
    restrict = source["split"]["test"] if transfer.same_dataset else None
    inputs = {"source_fingerprint": source["fingerprint"], "target": target_inputs, "restrict": restrict}
    digest = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()
    index = source["split_index"]
    run_id = f"{transfer.cell_id}/split-{index}"
    cell = {**_cell_json(transfer.source), "target_dataset": transfer.target_dataset,
            "target_variant": transfer.target_variant}
    return {"kind": "transfer", "run_id": run_id, "cell": cell, "split_index": index,
            "out_dir": str(out / "transfer" / run_id), "source_run": source["out_dir"],
            "source_run_id": source["run_id"], "target": target, "restrict": restrict, "inputs": inputs,
            "threads": threads, "fingerprint": digest}


def _cell_json(cell: Cell) -> dict[str, str]:
    return {"task": cell.task, "dataset": cell.dataset, "variant": cell.variant, "model": cell.model}


def plan_runs(file: ExperimentFile, grid: Grid, prepared: Prepared, out: Path, *,
              threads: int | None = None) -> list[dict[str, Any]]:
    """Every run spec: split 0 of every cell first, then split 1, ...; transfers after their source."""
    infos = {cell: cell_info(file, cell) for cell in grid.cells}
    fits: dict[tuple[Cell, int], dict[str, Any]] = {}
    for index in range(file.config.protocol.splits):
        for cell in grid.cells:
            split = prepared.splits[(cell.dataset, infos[cell].label)][index]
            fits[(cell, index)] = fit_spec(file, cell, infos[cell], split, prepared, out, threads)
    specs = list(fits.values())
    for transfer in grid.transfers:
        for index in range(file.config.protocol.splits):
            source = fits[(transfer.source, index)]
            specs.append(transfer_spec(file, transfer, infos[transfer.source], source, prepared, out, threads))
    return specs


def finished_result(spec: dict[str, Any]) -> dict[str, Any] | None:
    """The valid ``result.json`` of a spec (same format, status ok, same fingerprint), else ``None``."""
    path = Path(spec["out_dir"]) / RESULT_FILE
    try:
        result = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ok = (isinstance(result, dict) and result.get("format") == RESULT_FORMAT and result.get("status") == "ok"
          and result.get("fingerprint") == spec["fingerprint"] and result.get("run_id") == spec["run_id"])
    return result if ok else None
