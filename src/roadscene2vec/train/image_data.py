"""Preprocessed image datasets as the trainer's data, for training, evaluation and prediction.

The trainer (:mod:`roadscene2vec.train`) takes pre-loaded ``ClipData``; these functions build it
from ``rs2v preprocess`` output, so the CNN baselines go through the same ``fit``,
``evaluate_checkpoint`` and ``predict_clip_data`` as the graph models. The dataset root is
recorded resolved: evaluation recognises the training data by it.
"""

from __future__ import annotations

from pathlib import Path

from roadscene2vec.images.preprocess import read_manifest
from roadscene2vec.train.image_dataset import ImageClipDataset, ImageFeatureSpec, load_image_clip_data


def image_clip_data(root: str | Path, config, *, for_prediction: bool = False):
    """``ClipData`` of a preprocessed image dataset labelled for ``config``'s task.

    Args:
        root: ``rs2v preprocess`` output.
        config: A ``roadscene2vec.train.TrainConfig``.
        for_prediction: Keep every clip (unrated ones as safe, ignored ones too): labels are not
            used when predicting.

    Raises:
        ConfigError: No clip has a usable label (training and evaluation), or
            ``data.frame_stride`` is not 1.
    """
    from roadscene2vec.errors import ConfigError
    from roadscene2vec.train.data import ClipData

    if config.data.frame_stride != 1:
        # Refused rather than ignored: the frames of an image dataset are chosen when it is made.
        raise ConfigError(f"data.frame_stride: the CNN baselines read the frames `rs2v preprocess` kept "
                          f"(its --every and --frames-limit thin them); expected 1, found {config.data.frame_stride}")
    root = Path(root).resolve()
    if not for_prediction:
        return load_image_clip_data(root, config)
    dataset = ImageClipDataset(root, task=config.task, unrated="safe",
                               include_ignored=True)
    return ClipData.from_items(dataset.items, dataset.collate, per_frame=config.per_frame,
                               feature_spec=dataset.feature_spec(), relations=(),
                               num_node_features=dataset.channels, frame_period_s=dataset.frame_period_s,
                               store={"root": str(root), "kind": "image-tensors"})


def image_data_for_checkpoint(checkpoint: str | Path, root: str | Path, *, for_prediction: bool = False):
    """The image dataset at ``root`` loaded for a checkpoint's task, once its format is checked.

    The frame size, channels and colour order in the dataset's manifest are compared with the
    checkpoint's before any clip is read.

    Raises:
        FeatureSpecMismatchError: The dataset's frames differ from the checkpoint's (the message
            gives the ``rs2v preprocess`` options to re-run), or the checkpoint reads graphs.
        CheckpointError: Unreadable checkpoint.
    """
    from roadscene2vec.train import checkpoint as ckpt
    from roadscene2vec.train.config import validate_config

    checkpoint, root = Path(checkpoint), Path(root)
    meta = ckpt.read_meta(checkpoint)
    manifest = read_manifest(root)
    crop = manifest["config"].get("crop")
    spec = ImageFeatureSpec(int(manifest["channels"]), int(manifest["config"]["height_px"]),
                            int(manifest["config"]["width_px"]), str(manifest["config"]["color"]),
                            None if crop is None else tuple(float(v) for v in crop))
    ckpt.check_compatible(meta, spec, (), store=str(root))
    config = validate_config(meta.training, f"{checkpoint / ckpt.META_FILE}: training")
    return image_clip_data(root, config, for_prediction=for_prediction)
