"""The cells of an experiment: (task, dataset, extraction variant, model), and the transfer pairs.

Image models read frame tensors, not graphs, so their cells have the variant ``frames`` (one
cell per dataset whatever the extraction variants); cells of an existing store have the variant
``store``. A cell's id is its folder under ``DIR/runs``: ``<task>/<dataset>/<variant>/<model>``.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import IMAGE_VARIANT, STORE_VARIANT, CellSelector
from roadscene2vec.experiment.loader import ExperimentFile
from roadscene2vec.experiment.resolve import reads_images, train_config


@dataclass(frozen=True, slots=True, order=True)
class Cell:
    """One combination of the grid; each runs once per split."""

    task: str
    dataset: str
    variant: str
    model: str

    @property
    def cell_id(self) -> str:
        """``<task>/<dataset>/<variant>/<model>`` (also the folder under ``DIR/runs``)."""
        return f"{self.task}/{self.dataset}/{self.variant}/{self.model}"

    @property
    def extraction(self) -> str | None:
        """The extraction variant, or ``None`` for frames and existing stores."""
        return None if self.variant in (IMAGE_VARIANT, STORE_VARIANT) else self.variant

    def matches(self, selector: CellSelector) -> bool:
        """True when every field set in ``selector`` equals this cell's."""
        return selector.selects(task=self.task, dataset=self.dataset, extraction=self.variant, model=self.model)


@dataclass(frozen=True, slots=True, order=True)
class TransferCell:
    """Train on ``source`` (a cell), score its split-i checkpoints on ``target_dataset``/``target_variant``."""

    source: Cell
    target_dataset: str
    target_variant: str

    @property
    def cell_id(self) -> str:
        """``<task>/<model>/<src dataset>@<src variant>/<dst dataset>@<dst variant>`` (folder under ``DIR/transfer``)."""
        s = self.source
        return f"{s.task}/{s.model}/{s.dataset}@{s.variant}/{self.target_dataset}@{self.target_variant}"

    @property
    def same_dataset(self) -> bool:
        """Source and target are the same clips (only the extraction differs): score the test part only."""
        return self.source.dataset == self.target_dataset


@dataclass(frozen=True)
class Grid:
    """Cells to run (in config order), transfer cells, and notes on what was added or skipped."""

    cells: tuple[Cell, ...]
    transfers: tuple[TransferCell, ...]
    notes: tuple[str, ...] = ()


def _variants(file: ExperimentFile, dataset: str, images: bool) -> list[str]:
    if images:
        return [IMAGE_VARIANT]
    if file.config.datasets[dataset].kind == "store":
        return [STORE_VARIANT]
    return list(file.config.extraction)


def _model_reads_images(file: ExperimentFile, model: str, task: str) -> bool:
    return reads_images(train_config(file, model, task).model.name)


def _check_cell(file: ExperimentFile, cell: Cell, where: str) -> None:
    images = _model_reads_images(file, cell.model, cell.task)
    kind = file.config.datasets[cell.dataset].kind
    if images and kind == "store":
        raise ConfigError(f"{file.path}: field '{where}': model {cell.model!r} reads images, but dataset "
                          f"{cell.dataset!r} is an existing store (no images); give it as path: or generate:")
    if cell.model not in file.config.task_models(cell.task):
        raise ConfigError(f"{file.path}: field '{where}.model': model {cell.model!r} is not among the models of "
                          f"task {cell.task!r} ({list(file.config.task_models(cell.task))})")
    allowed = _variants(file, cell.dataset, images)
    if cell.variant not in allowed:
        raise ConfigError(f"{file.path}: field '{where}.extraction': expected one of {allowed} for model "
                          f"{cell.model!r} on dataset {cell.dataset!r}, found {cell.variant!r}")


def _explicit(file: ExperimentFile) -> list[Cell]:
    cells = []
    for i, sel in enumerate(file.config.grid.cells or ()):
        where = f"grid.cells[{i}]"
        missing = [k for k in ("task", "dataset", "model") if getattr(sel, k) is None]
        if missing:
            raise ConfigError(f"{file.path}: field '{where}': expected task, dataset and model, missing {missing}")
        images = _model_reads_images(file, sel.model, sel.task)
        variants = _variants(file, sel.dataset, images)
        variant = sel.extraction or (variants[0] if len(variants) == 1 else None)
        if variant is None:
            raise ConfigError(f"{file.path}: field '{where}.extraction': expected one of {variants}, found none")
        cell = Cell(sel.task, sel.dataset, variant, sel.model)
        _check_cell(file, cell, where)
        cells.append(cell)
    return cells


def _product(file: ExperimentFile) -> list[Cell]:
    config = file.config
    cells = []
    for task in config.tasks:
        for model in config.task_models(task):
            images = _model_reads_images(file, model, task)
            for dataset in config.datasets:
                if images and config.datasets[dataset].kind == "store":
                    continue  # no images in a store; the explicit form of this cell is an error
                cells += [Cell(task, dataset, v, model) for v in _variants(file, dataset, images)]
    return cells


def _transfers(file: ExperimentFile, cells: list[Cell], notes: list[str]) -> list[TransferCell]:
    config = file.config
    out = []
    for i, pair in enumerate(config.transfer):
        src_ds, src_var = pair.train.split("/")
        dst_ds, dst_var = pair.test.split("/")
        for task in pair.tasks or tuple(config.tasks):
            for model in pair.models or config.task_models(task):
                images = _model_reads_images(file, model, task)
                if images and src_ds == dst_ds:
                    notes.append(f"transfer[{i}] {pair.train} -> {pair.test}: skipped for image model {model!r} "
                                 "(same clips, same frames)")
                    continue
                if images and STORE_VARIANT in (_variants(file, src_ds, False) + _variants(file, dst_ds, False)):
                    notes.append(f"transfer[{i}]: skipped for image model {model!r} (a store has no images)")
                    continue
                source = Cell(task, src_ds, IMAGE_VARIANT if images else _fixed(file, src_ds, src_var), model)
                target_variant = IMAGE_VARIANT if images else _fixed(file, dst_ds, dst_var)
                _check_cell(file, source, f"transfer[{i}].train")
                if source not in cells:
                    cells.append(source)
                    notes.append(f"transfer[{i}]: added cell {source.cell_id} (the transfer source)")
                out.append(TransferCell(source, dst_ds, target_variant))
    return out


def _fixed(file: ExperimentFile, dataset: str, variant: str) -> str:
    """Stores have one fixed variant, whatever the pair names."""
    return STORE_VARIANT if file.config.datasets[dataset].kind == "store" else variant


def expand_grid(file: ExperimentFile) -> Grid:
    """The cells of the experiment: explicit ``grid.cells`` or the full product, minus ``grid.exclude``,
    plus the sources of the transfer pairs.

    Raises:
        ConfigError: A cell that cannot run (an image model on a store, an unknown variant, ...),
            or a grid with no cell.
    """
    config = file.config
    cells = _explicit(file) if config.grid.cells is not None else _product(file)
    cells = [c for c in cells if not any(c.matches(sel) for sel in config.grid.exclude)]
    notes: list[str] = []
    chosen = list(dict.fromkeys(cells))  # config order, no duplicates
    transfers = _transfers(file, chosen, notes)
    if not chosen:
        raise ConfigError(f"{file.path}: field 'grid': expected at least one cell, found none after grid.exclude")
    return Grid(tuple(chosen), tuple(dict.fromkeys(transfers)), tuple(notes))
