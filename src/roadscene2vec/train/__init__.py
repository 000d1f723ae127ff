"""Training, evaluation and prediction: plain step functions, a Lightning wrapper, checkpoints,
metrics and reports. Heavy modules (Lightning, matplotlib) load only when their function is used;
``fit`` and ``predict`` stay the functions after their submodules are imported (``util.lazy``).
"""

from roadscene2vec.train.config import LoadedConfig, TrainConfig, load_train_config, save_config
from roadscene2vec.util.lazy import lazy_exports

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


lazy_exports(__name__, _LAZY)
