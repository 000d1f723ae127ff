"""Training, evaluation and prediction: plain step functions, a Lightning wrapper, checkpoints,
metrics and reports. Heavy modules (Lightning, matplotlib) load only when their function is used.
"""

from roadscene2vec.train.config import LoadedConfig, TrainConfig, load_train_config, save_config

__all__ = [
    "LoadedConfig",
    "TrainConfig",
    "cross_validate",
    "evaluate_checkpoint",
    "fit",
    "load_checkpoint",
    "load_train_config",
    "predict",
    "save_checkpoint",
    "save_config",
    "write_report",
]

_LAZY = {
    "fit": "roadscene2vec.train.fit",
    "cross_validate": "roadscene2vec.train.fit",
    "evaluate_checkpoint": "roadscene2vec.train.evaluate",
    "predict": "roadscene2vec.train.predict",
    "load_checkpoint": "roadscene2vec.train.checkpoint",
    "save_checkpoint": "roadscene2vec.train.checkpoint",
    "write_report": "roadscene2vec.train.report",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'roadscene2vec.train' has no attribute {name!r}")
