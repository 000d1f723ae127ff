"""Metric loggers: CSV and TensorBoard by default, Weights & Biases when configured.

W&B is never required: with ``mode: disabled`` (the default) it is not imported; with
``offline`` it writes a local run folder under ``<output>/logs/wandb`` without any login (sync it
later with ``wandb sync``); ``online`` needs a login. If the ``wandb`` package is missing, a note
is returned and training goes on with the other loggers.
"""

from __future__ import annotations

import logging as _logging
from pathlib import Path
from typing import Any

from roadscene2vec.train.config import LoggingSection

log = _logging.getLogger(__name__)


def build_loggers(section: LoggingSection, log_dir: str | Path, *, run_name: str = "train", version: str = "",
                  hyperparams: dict[str, Any] | None = None) -> tuple[list[Any], list[str]]:
    """Create the Lightning loggers a logging section asks for.

    Args:
        section: The config's ``logging`` section.
        log_dir: Folder for all logs (``csv/``, ``tensorboard/``, ``wandb/`` below it).
        run_name: Sub-folder / run name (``fold-1``, ``train``).
        version: Sub-sub-folder (``""``; ``resume-<epoch>`` keeps a resumed run's earlier logs).
        hyperparams: Flattened config logged as hyper-parameters.

    Returns:
        ``(loggers, notes)``.
    """
    from lightning.pytorch.loggers import CSVLogger, TensorBoardLogger

    log_dir = Path(log_dir)
    loggers: list[Any] = []
    notes: list[str] = []
    if section.csv:
        loggers.append(CSVLogger(str(log_dir / "csv"), name=run_name, version=version))
    if section.tensorboard:
        try:
            loggers.append(TensorBoardLogger(str(log_dir / "tensorboard"), name=run_name, version=version,
                                             default_hp_metric=False))
        except ModuleNotFoundError as exc:  # neither tensorboard nor tensorboardX installed
            notes.append(f"TensorBoard logging off: {exc}")
    wandb = section.wandb
    if wandb.mode != "disabled":
        try:
            import wandb as _wandb  # noqa: F401
            from lightning.pytorch.loggers import WandbLogger
        except ImportError as exc:
            notes.append(f"W&B logging off: the wandb package is not installed ({exc}); "
                         "install roadscene2vec[wandb]")
        else:
            folder = log_dir / "wandb"
            folder.mkdir(parents=True, exist_ok=True)
            loggers.append(WandbLogger(
                name=wandb.name or run_name, project=wandb.project, entity=wandb.entity,
                save_dir=str(folder), mode=wandb.mode,  # not offline=: that sets WANDB_MODE globally
                tags=list(wandb.tags), settings=_wandb_settings(), resume=None,
            ))
    if hyperparams:
        flat = flatten(hyperparams)
        for logger in loggers:
            logger.log_hyperparams(flat)
    return loggers, notes


def _wandb_settings() -> Any:
    import wandb

    # No console capture, no git/code snapshot, no system probing: only metrics and config.
    return wandb.Settings(console="off", save_code=False, disable_git=True, x_disable_stats=True,
                          silent=True)


def finish_loggers(loggers: list[Any]) -> None:
    """Flush loggers and close W&B runs (so the next fit starts its own run)."""
    for logger in loggers:
        try:
            logger.finalize("success")
        except Exception as exc:  # a logger failing at the end must not lose the trained model
            log.warning("logger %s failed to finalise: %s", type(logger).__name__, exc)
        if type(logger).__name__ == "WandbLogger":
            import wandb

            if wandb.run is not None:
                wandb.finish()


def flatten(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``; lists become strings (loggers want scalars)."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, list | tuple):
            out[name] = str(list(value))
        else:
            out[name] = value
    return out


def quiet_lightning() -> None:
    """Silence Lightning's start-up banners (GPU/TPU availability, tips) on the console."""
    for name in ("lightning.pytorch.utilities.rank_zero", "lightning.pytorch.accelerators.cuda",
                 "lightning.fabric.utilities.seed", "lightning.pytorch.callbacks.model_summary"):
        _logging.getLogger(name).setLevel(_logging.WARNING)
