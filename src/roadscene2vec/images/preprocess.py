"""Image clips -> frame tensors for the CNN baselines (``rs2v preprocess``), without pickle.

Layout of a preprocessed dataset::

    OUT/manifest.json                  format, version, size, colour, subsampling, clip ids
    OUT/labels.json                    clip id -> labels and frame numbers (readable summary)
    OUT/clips/<clip_id>.safetensors    "frames" uint8 [T, C, H, W], "frame_index" int64 [T],
                                       "timestamp_s" float64 [T]; header metadata "labels" (JSON)

Frames are resized with area interpolation to ``width × height`` (the original: 128×72) and
kept in RGB, BGR (the original's OpenCV order) or grey, channel-first. The original's grey mode
crashed (it wrote "Grayscale" and read "Greyscale", then could not transpose a 2-D image); here
grey frames are ``[T, 1, H, W]``. Subsampling is the original's ``frames_limit`` (at most N
frames, evenly spaced) optionally after taking every ``every``-th frame. Clips may end up with
different lengths; the collate pads them.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.errors import ConfigError, SchemaVersionError, SourceFormatError
from roadscene2vec.util.atomic import atomic_path, write_json

FORMAT = "roadscene2vec.image-tensors"
VERSION = 1
COLORS = ("rgb", "bgr", "gray")


@dataclass(frozen=True, slots=True)
class PreprocessConfig:
    """How frames are turned into tensors.

    Attributes:
        width_px: Output width [px].
        height_px: Output height [px].
        color: ``"rgb"``, ``"bgr"`` or ``"gray"``.
        every: Keep every ``every``-th frame first.
        frames_limit: Then keep at most this many (the original's subsampling); ``None``: all.
        crop: ``(left, top, right, bottom)`` region of each image kept before resizing, as
            fractions of its width and height (``None``: the whole image). A crop of the road
            ahead gives the distant cars that carry the risk more pixels at the same input size.
    """

    width_px: int = 128
    height_px: int = 72
    color: str = "rgb"
    every: int = 1
    frames_limit: int | None = None
    crop: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px", "every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"preprocess.{name}: expected a positive integer, found {value!r}")
        if self.color not in COLORS:
            raise ConfigError(f"preprocess.color: expected one of {COLORS}, found {self.color!r}")
        if self.frames_limit is not None and (not isinstance(self.frames_limit, int) or self.frames_limit < 1):
            raise ConfigError(f"preprocess.frames_limit: expected a positive integer or None, found {self.frames_limit!r}")
        if self.crop is not None:
            check_crop(self.crop, "preprocess.crop")

    @property
    def channels(self) -> int:
        """Channels per frame."""
        return 1 if self.color == "gray" else 3

    def to_json(self) -> dict[str, Any]:
        """The manifest's ``config`` (``crop`` only when set, so earlier manifests still match)."""
        out = asdict(self)
        if self.crop is None:
            del out["crop"]
        else:
            out["crop"] = list(self.crop)
        return out


def check_crop(crop: object, field: str) -> tuple[float, float, float, float]:
    """``crop`` as ``(left, top, right, bottom)`` fractions with ``0 <= left < right <= 1`` (same for top/bottom).

    Raises:
        ConfigError: Naming ``field``, what was expected and what was found.
    """
    expected = "four fractions (left, top, right, bottom) with 0 <= left < right <= 1 and 0 <= top < bottom <= 1"
    try:
        left, top, right, bottom = (float(v) for v in crop)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected {expected}, found {crop!r}") from None
    if not (0.0 <= left < right <= 1.0 and 0.0 <= top < bottom <= 1.0):
        raise ConfigError(f"{field}: expected {expected}, found {crop!r}")
    return left, top, right, bottom


def crop_image(image: np.ndarray, crop: tuple[float, float, float, float] | None) -> np.ndarray:
    """The ``crop`` region of ``image`` ``[H0, W0, ...]`` (whole pixels, at least one each way)."""
    if crop is None:
        return image
    h, w = image.shape[:2]
    left, top, right, bottom = crop
    x0, y0 = min(int(round(left * w)), w - 1), min(int(round(top * h)), h - 1)
    x1, y1 = max(int(round(right * w)), x0 + 1), max(int(round(bottom * h)), y0 + 1)
    return image[y0:y1, x0:x1]


def frame_tensor(image: np.ndarray, config: PreprocessConfig) -> np.ndarray:
    """One BGR image ``[H0, W0, 3]`` -> uint8 ``[C, H, W]`` (cropped first when ``config.crop`` is set)."""
    import cv2

    small = cv2.resize(crop_image(image, config.crop), (config.width_px, config.height_px), interpolation=cv2.INTER_AREA)
    if config.color == "gray":
        return cv2.cvtColor(small, cv2.COLOR_BGR2GRAY)[None]
    if config.color == "rgb":
        small = small[:, :, ::-1]
    return np.ascontiguousarray(small.transpose(2, 0, 1))


def clip_labels(folder: Path) -> dict[str, Any]:
    """Labels of a clip folder (``label.txt``, ``rs2v/clip.json``), JSON-compatible."""
    from roadscene2vec.sources.original import labels as label_files
    from roadscene2vec.sources.original.sidecar import read_clip_sidecar

    record = read_clip_sidecar(folder)
    labels = label_files.read_labels(folder, **({"risky_threshold": record.risky_threshold} if record else {}))
    return {
        "risk_mean": labels.risk_mean, "risk_count": labels.risk_count, "risky_threshold": labels.risky_threshold,
        "risky": labels.risky,
        "collision": record.collision if record is not None else None,
        "collision_frame": record.collision_frame if record is not None else None,
        "frame_period_s": record.frame_period_s if record is not None else 0.05,
        "ignored": label_files.read_ignore(folder),
    }


def preprocess_clip(folder: Path, config: PreprocessConfig) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Tensors and labels of one clip folder (see the module docstring).

    Raises:
        SourceFormatError: No images, or an unreadable one.
    """
    from roadscene2vec.extract.subsample import subsample
    from roadscene2vec.sources.original import decode_image, list_images
    from roadscene2vec.sources.original.images import RAW_IMAGES
    from roadscene2vec.sources.original.trim import trim_folder_images

    images = trim_folder_images(Path(folder), list_images(Path(folder) / RAW_IMAGES))  # rs2v app's trim
    if not images:
        raise SourceFormatError(f"expected images in {RAW_IMAGES}/, found none", path=folder)
    kept = subsample(list(images.items())[::config.every], config.frames_limit)
    labels = clip_labels(Path(folder))
    first = next(iter(images))
    frames = np.stack([frame_tensor(decode_image(path), config) for _, path in kept])
    index = np.array([k for k, _ in kept], dtype=np.int64)
    labels["frame_index"] = index.tolist()
    tensors = {"frames": frames, "frame_index": index,
               "timestamp_s": (index - first).astype(np.float64) * float(labels["frame_period_s"])}
    return tensors, labels


def preprocess_dataset(folders: Sequence[Path], out: Path, config: PreprocessConfig, *,
                       progress: Callable[[int, int, str], None] | None = None,
                       source: str | None = None) -> dict[str, Any]:
    """Write the preprocessed dataset of ``folders`` to ``out``; returns the manifest.

    Existing clip files in ``out`` are overwritten; the manifest is written last, so a reader
    never sees a manifest listing a missing clip.
    """
    from safetensors.numpy import save_file

    out = Path(out)
    (out / "clips").mkdir(parents=True, exist_ok=True)
    summary, ids = {}, []
    for done, folder in enumerate(folders, start=1):
        tensors, labels = preprocess_clip(Path(folder), config)
        clip_id = Path(folder).name
        with atomic_path(out / "clips" / f"{clip_id}.safetensors") as tmp:
            save_file(tensors, str(tmp), metadata={"format": FORMAT, "labels": json.dumps(labels)})
        summary[clip_id] = labels
        ids.append(clip_id)
        if progress is not None:
            progress(done, len(folders), clip_id)
    write_json(out / "labels.json", summary)
    manifest = {"format": FORMAT, "version": VERSION, "config": config.to_json(), "channels": config.channels,
                "clips": ids, "source": source}
    write_json(out / "manifest.json", manifest)
    return manifest


def read_manifest(root: Path) -> dict[str, Any]:
    """The manifest of a preprocessed dataset.

    Raises:
        SourceFormatError: Missing or not ours.
        SchemaVersionError: Written by a newer release.
    """
    path = Path(root) / "manifest.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SourceFormatError(f"not a preprocessed image dataset: {exc}", path=path) from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SourceFormatError(f"expected format {FORMAT!r}", path=path, key="format")
    if int(data.get("version", 0)) > VERSION:
        raise SchemaVersionError(f"{path}: version {data['version']} is newer than this release reads ({VERSION})")
    return data


def read_clip_tensors(root: Path, clip_id: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Tensors and labels of one preprocessed clip (safetensors; nothing is unpickled)."""
    from safetensors import SafetensorError, safe_open

    path = Path(root) / "clips" / f"{clip_id}.safetensors"
    try:
        with safe_open(str(path), framework="numpy") as handle:
            tensors = {k: handle.get_tensor(k) for k in handle.keys()}  # noqa: SIM118 - safe_open has no iterator
            labels = json.loads((handle.metadata() or {}).get("labels", "{}"))
    except (SafetensorError, OSError, json.JSONDecodeError) as exc:
        raise SourceFormatError(f"cannot read clip tensors: {exc}", path=path) from exc
    frames = tensors.get("frames")
    if frames is None or frames.dtype != np.uint8 or frames.ndim != 4:
        raise SourceFormatError("expected 'frames' uint8 [T, C, H, W]", path=path, key="frames")
    return tensors, labels
