"""Write a :class:`Clip` as a clip folder of the original (newer) layout, atomically.

The folder ``<dataset_root>/<clip_id>/`` is built in a temporary sibling and renamed into place
in one step (:func:`roadscene2vec.util.atomic.atomic_dir`), so readers never see a partial clip
and an interrupted write leaves only a ``.<clip_id>.tmp-*`` folder that loaders ignore. Inside
the temporary folder files are written with plain writes (the rename publishes them all).

Contents: ``scene_raw/<first>-<last>.json`` (:mod:`.frame_encode`), ``raw_images/<frame:08d>.<fmt>``,
``label.txt`` (rated clips only), ``ignore.txt``, ``metadata.txt`` (always, as the original CARLA
extractor requires it), ``rs2v/clip.json`` (:mod:`.sidecar`), ``rs2v/frames.safetensors`` (the
exact frame columns bound to the scene JSON, :mod:`.exact_sidecar`), one folder per ``extra_images``
entry and ``rs2v/<name>.json`` per sidecar. Reading the folder back with :func:`.reader.read_clip`
gives a clip equal to the one written (``image_paths`` then point into the new folder).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.sources.original.exact_sidecar import (
    EXACT_SIDECAR,
    encode_exact_sidecar,
    stamp_exact_sidecar,
)
from roadscene2vec.sources.original.frame_encode import encode_frame
from roadscene2vec.sources.original.images import IMAGE_SUFFIXES, RAW_IMAGES, EncodedImage, encode_image
from roadscene2vec.sources.original.labels import (
    IGNORE_FILE,
    LABEL_FILE,
    METADATA_FILE,
    format_label_text,
)
from roadscene2vec.sources.original.reader import SCENE_RAW
from roadscene2vec.sources.original.sidecar import (
    CLIP_FORMAT,
    CLIP_SIDECAR,
    SCHEMA_VERSION,
    SIDECAR_DIR,
    check_name,
)
from roadscene2vec.types import Clip
from roadscene2vec.types.columns import FrameColumns
from roadscene2vec.util.atomic import atomic_dir

_FORMATS = {"jpg": "jpg", "jpeg": "jpg", "png": "png"}
_RESERVED = {SCENE_RAW, RAW_IMAGES, SIDECAR_DIR, "ss_images", "gt_data"}

ImageData = np.ndarray | EncodedImage | Path | str


def _dumps(value: Any, what: str) -> str:
    try:
        return json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"{what}: expected JSON-compatible data without NaN/inf ({exc})") from exc


def _check_array(image: np.ndarray, what: str) -> np.ndarray:
    if image.dtype != np.uint8:
        raise ValidationError(f"{what}: expected a uint8 BGR array, found dtype {image.dtype}")
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (1, 3, 4))) or 0 in image.shape:
        raise ValidationError(
            f"{what}: expected an [H, W, 3] BGR (or [H, W] grey) array, found shape {image.shape}"
        )
    return image


def _write_images(
    folder: Path, images: Mapping[int, ImageData], frames: set[int], fmt: str, quality: int, what: str
) -> None:
    folder.mkdir()
    for frame, source in sorted(images.items()):
        if frame not in frames:
            raise ValidationError(f"{what}[{frame}]: the clip has no frame {frame}")
        if isinstance(source, np.ndarray):
            data = encode_image(_check_array(source, f"{what}[{frame}]"), fmt, quality)
            (folder / f"{frame:08d}.{fmt}").write_bytes(data)
            continue
        if isinstance(source, EncodedImage):
            (folder / f"{frame:08d}.{source.image_format}").write_bytes(source.data)
            continue
        path = Path(source)
        suffix = path.suffix.lower()
        if suffix not in IMAGE_SUFFIXES or not path.is_file():
            raise ValidationError(f"{what}[{frame}]: expected an existing .jpg/.jpeg/.png file, found {path}")
        shutil.copyfile(path, folder / f"{frame:08d}{suffix}")


def _clip_record(clip: Clip) -> dict[str, Any]:
    first = clip.frames[0].frame_index
    derived = all(
        frame.timestamp_s == (frame.frame_index - first) * clip.frame_period_s for frame in clip.frames
    )
    labels = clip.labels
    return {
        "format": CLIP_FORMAT,
        "schema_version": SCHEMA_VERSION,
        "frame_period_s": clip.frame_period_s,
        "timestamps_s": None if derived else {str(fr.frame_index): fr.timestamp_s for fr in clip.frames},
        "labels": {
            "risk_mean": labels.risk_mean,
            "risk_count": labels.risk_count,
            "risky_threshold": labels.risky_threshold,
            "collision": labels.collision,
            "collision_frame": labels.collision_frame,
        },
    }


def _exact_sidecar(clip: Clip, scene_file: str, scene_bytes: bytes) -> bytes | None:
    """``rs2v/frames.safetensors`` of the clip (``None`` for the rare clip whose integers exceed
    64 bits: readers then take the JSON, which holds the same values)."""
    try:
        columns = FrameColumns.from_frames(clip.frames)
    except ValidationError:
        return None
    return encode_exact_sidecar(columns, scene_file, scene_bytes)


def _check_options(image_format: str, jpeg_quality: int) -> str:
    fmt = _FORMATS.get(str(image_format).lower())
    if fmt is None:
        raise ValidationError(f"image_format: expected 'jpg' or 'png', found {image_format!r}")
    if isinstance(jpeg_quality, bool) or not isinstance(jpeg_quality, int) or not 0 <= jpeg_quality <= 100:
        raise ValidationError(f"jpeg_quality: expected an integer 0..100, found {jpeg_quality!r}")
    return fmt


def write_clip(
    clip: Clip,
    dataset_root: Path,
    *,
    images: Mapping[int, ImageData] | None = None,
    extra_images: Mapping[str, Mapping[int, ImageData]] | None = None,
    sidecars: Mapping[str, Any] | None = None,
    image_format: str = "jpg",
    jpeg_quality: int = 90,
    replace: bool = False,
) -> Path:
    """Write ``clip`` to ``<dataset_root>/<clip.clip_id>/`` in one atomic step.

    Args:
        clip: The clip.
        dataset_root: Dataset folder (created if missing).
        images: Camera image per frame index: a BGR ``uint8`` array (encoded with OpenCV), an
            :class:`~.images.EncodedImage` (written as is, with its own format's extension) or an
            existing image file (copied as is, keeping its extension). ``None`` copies the files
            of ``clip.image_paths``.
        extra_images: Further per-frame views, written to ``<clip>/<name>/<frame:08d>.<fmt>``
            (e.g. ``{"topdown_images": {...}}``); arrays, encoded images or files as for ``images``.
        sidecars: JSON-compatible values written to ``<clip>/rs2v/<name>.json``.
        image_format: ``"jpg"`` or ``"png"`` for encoded arrays.
        jpeg_quality: JPEG quality 0..100.
        replace: Replace an existing clip folder instead of failing.

    Returns:
        The clip folder.

    Raises:
        ValidationError: Bad options, images for frames the clip lacks, non-JSON metadata or
            sidecars, a reserved or invalid folder/sidecar name. Nothing is written then.
        FileExistsError: The clip folder exists and ``replace`` is false.
    """
    fmt = _check_options(image_format, jpeg_quality)
    extra_images = dict(extra_images or {})
    sidecars = dict(sidecars or {})
    for name in extra_images:
        if check_name(name, "extra_images") in _RESERVED:
            raise ValidationError(f"extra_images name: {name!r} is reserved; expected another folder name")
    for name in sidecars:
        if check_name(name, "sidecar") == CLIP_SIDECAR:
            raise ValidationError(f"sidecar name: {CLIP_SIDECAR!r} is written by write_clip itself")
    frames = clip.frames
    scene_file = f"{SCENE_RAW}/{frames[0].frame_index}-{frames[-1].frame_index}.json"
    scene_bytes = _dumps({str(frame.frame_index): encode_frame(frame) for frame in frames}, "clip frames").encode()
    binaries = {scene_file: scene_bytes}
    exact = _exact_sidecar(clip, scene_file, scene_bytes)
    if exact is not None:
        binaries[f"{SIDECAR_DIR}/{EXACT_SIDECAR}"] = exact
    texts = {
        METADATA_FILE: _dumps(dict(clip.metadata), "clip.metadata"),
        IGNORE_FILE: "1\n" if clip.ignored else "0\n",
        f"{SIDECAR_DIR}/{CLIP_SIDECAR}.json": _dumps(_clip_record(clip), "rs2v/clip.json"),
    }
    label_text = format_label_text(clip.labels)
    if label_text is not None:
        texts[LABEL_FILE] = label_text
    for name, value in sidecars.items():
        texts[f"{SIDECAR_DIR}/{name}.json"] = _dumps(value, f"sidecar {name!r}")
    indices = {frame.frame_index for frame in frames}
    raw = clip.image_paths if images is None else images
    target = Path(dataset_root) / clip.clip_id
    with atomic_dir(target, replace=replace) as tmp:
        for relative, data in (*((k, v.encode("utf-8")) for k, v in texts.items()), *binaries.items()):
            path = tmp / relative
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        if exact is not None:  # bound to the JSON by its modification time: readers need not read it
            stamp_exact_sidecar(tmp, scene_file)
        _write_images(tmp / RAW_IMAGES, raw, indices, fmt, jpeg_quality, "images")
        for name, views in extra_images.items():
            _write_images(tmp / name, views, indices, fmt, jpeg_quality, f"extra_images[{name!r}]")
    return target
