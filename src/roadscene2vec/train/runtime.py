"""Process settings for a run (seeds, threads, determinism, kept memory) and building the configured model."""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import torch
from torch import nn

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import TrainConfig
from roadscene2vec.util.heap import kept_memory


@contextmanager
def run_settings(config: TrainConfig) -> Iterator[None]:
    """Seed everything, pick the thread count and determinism for the run; restore afterwards.

    Memory: freed memory is kept for reuse during the run (:func:`~roadscene2vec.util.heap.kept_memory`).
    Threads: ``training.num_threads``, default 1. Batches of small graphs gain little from
    intra-op threads, and on shared cores extra threads spin against other processes: the same
    8-epoch fit took 1.4 s with one thread and 31 s with two on a loaded 2-core machine. Determinism: ``torch.use_deterministic_algorithms(True, warn_only=True)``, cheap on a CPU.
    """
    import lightning as L

    from roadscene2vec.train.logging import quiet_lightning

    quiet_lightning()
    threads = torch.get_num_threads()
    det, det_warn = torch.are_deterministic_algorithms_enabled(), torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(config.training.num_threads)
    if config.training.deterministic:
        torch.use_deterministic_algorithms(True, warn_only=True)
    L.seed_everything(config.seed, workers=True, verbose=False)
    try:
        # Freed tensors' memory kept in the process (util.heap): otherwise glibc hands the top of
        # the heap back after each step and the next step faults it in again (MRGCN on 320
        # synthetic clips, fresh processes alternated, 2026-12-25: 12 % more graphs/s at one
        # thread, about 30 % at two).
        with kept_memory(), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*does not have many workers.*")
            warnings.filterwarnings("ignore", message=r".*smaller than the logging interval.*")
            warnings.filterwarnings("ignore", message=r".*`isinstance\(treespec, LeafSpec\)`.*")
            yield
    finally:
        torch.set_num_threads(threads)
        torch.use_deterministic_algorithms(det, warn_only=det_warn)


def model_kwargs(config: TrainConfig, *, num_node_features: int, num_relations: int) -> dict[str, Any]:
    """Constructor kwargs of the configured model, fitted to its signature.

    Config fields the model does not take are dropped when left at their default and rejected
    when set explicitly.

    Raises:
        ConfigError: Unknown model name, or an explicit field the model does not take.
    """
    from roadscene2vec.models import get_model

    try:
        cls = get_model(config.model.name)
    except (KeyError, ValueError) as exc:
        raise ConfigError(f"model.name: {exc}") from None
    params = inspect.signature(cls).parameters
    takes_any = any(p.kind is p.VAR_KEYWORD for p in params.values())
    wanted = config.model.constructor_kwargs()
    wanted["temporal"] = config.temporal_head
    explicit = set(config.model.model_fields_set) | set(config.model.options) | {"temporal"}
    kwargs: dict[str, Any] = {}
    for key, value in wanted.items():
        if key in params or takes_any:
            kwargs[key] = value
        elif key in explicit and not (key == "temporal" and config.model.temporal is None):
            raise ConfigError(f"model.{key}: model {config.model.name!r} does not take this argument; "
                              f"it takes {sorted(k for k in params if k != 'self')}")
    kwargs.update(num_node_features=int(num_node_features), num_relations=int(num_relations), num_classes=2)
    return kwargs


def build_configured_model(config: TrainConfig, kwargs: dict[str, Any]) -> nn.Module:
    """``build_model(config.model.name, **kwargs)`` with model errors reported as config errors."""
    from roadscene2vec.models import build_model

    try:
        return build_model(config.model.name, **kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"model ({config.model.name}): {exc}") from None
