"""Per-frame image folders of a clip (``raw_images/`` and extra views such as ``topdown_images/``).

Files are named by frame number (the recorder writes ``%08d.jpg`` with CARLA's frame id; any
integer stem is accepted, e.g. ``12.png``). ``.DS_Store``, ``Thumbs.db``, ``desktop.ini``, other
hidden files and leftovers of interrupted atomic writes are skipped. Everything else must be a
JPEG or PNG with an integer stem; a second file for the same frame, a non-integer stem, another
extension, or an unreadable file is a :class:`~roadscene2vec.errors.SourceFormatError`.

Checking cost: images are not decoded when a clip is read (that would dominate loading a
100-frame clip). Each file's first and last bytes are checked instead: a JPEG must start with
``FF D8 FF`` and end with the ``FF D9`` end-of-image marker, a PNG must start with its 8-byte
signature and end with the ``IEND`` chunk. This catches empty, truncated and mislabelled files
for two small reads per image; a file with an intact head and tail but corrupt data in the
middle is only detected when it is decoded (:func:`decode_image`).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadscene2vec.errors import SourceFormatError, ValidationError
from roadscene2vec.util.atomic import is_temporary

RAW_IMAGES = "raw_images"
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
_JUNK = {".ds_store", "thumbs.db", "desktop.ini"}
_STEM = re.compile(r"^\d+$")
_JPEG_HEAD, _JPEG_TAIL = b"\xff\xd8\xff", b"\xff\xd9"
_PNG_HEAD, _PNG_TAIL = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"


def _skipped(name: str) -> bool:
    return name.lower() in _JUNK or name.startswith(".") or is_temporary(name)


def check_image_file(path: Path) -> None:
    """Check the magic bytes at both ends of an image file (see the module docstring).

    Raises:
        SourceFormatError: The file is empty, truncated, not a JPEG/PNG, or cannot be read.
    """
    try:
        size = path.stat().st_size
        with open(path, "rb") as handle:
            head = handle.read(8)
            handle.seek(max(0, size - 16))
            tail = handle.read(16).rstrip(b"\x00")
    except OSError as exc:
        raise SourceFormatError(f"cannot read the image ({exc.strerror or exc})", path=path) from exc
    if size == 0:
        raise SourceFormatError("expected a JPEG or PNG image, found an empty file", path=path)
    if head.startswith(_JPEG_HEAD):
        if not tail.endswith(_JPEG_TAIL):
            raise SourceFormatError("truncated JPEG: no end-of-image marker (FF D9)", path=path)
        return
    if head.startswith(_PNG_HEAD):
        if not tail.endswith(_PNG_TAIL):
            raise SourceFormatError("truncated PNG: no IEND chunk at the end", path=path)
        return
    raise SourceFormatError(
        f"expected a JPEG or PNG image, found a file starting with bytes {head[:8].hex(' ')}", path=path
    )


def list_images(folder: Path, *, check: bool = True) -> dict[int, Path]:
    """Frame number -> image file of an image folder (``{}`` when the folder does not exist).

    Args:
        folder: ``<clip>/raw_images`` or another per-frame image folder.
        check: Check each file's magic bytes (:func:`check_image_file`).

    Raises:
        SourceFormatError: An entry with a non-integer stem or an unsupported extension, two
            files for one frame, or an unreadable image.
    """
    if not folder.is_dir():
        return {}
    images: dict[int, Path] = {}
    with os.scandir(folder) as entries:
        names = sorted(entry.name for entry in entries)
    for name in names:
        if _skipped(name):
            continue
        path = folder / name
        stem, suffix = os.path.splitext(name)
        if not _STEM.match(stem):
            raise SourceFormatError(
                f"expected image files named by integer frame number (e.g. 00000042.jpg), found {name!r}",
                path=path,
            )
        if suffix.lower() not in IMAGE_SUFFIXES:
            raise SourceFormatError(
                f"expected a .jpg, .jpeg or .png image, found extension {suffix!r}",
                path=path,
                frame=int(stem),
            )
        frame = int(stem)
        if frame in images:
            raise SourceFormatError(
                f"two images for frame {frame}: {images[frame].name} and {name}", path=path, frame=frame
            )
        if check:
            check_image_file(path)
        images[frame] = path
    return dict(sorted(images.items()))


def decode_image(path: Path) -> np.ndarray:
    """Decode an image file to a BGR ``uint8`` array ``[H, W, 3]`` (OpenCV).

    Raises:
        SourceFormatError: OpenCV cannot decode the file.
    """
    import cv2

    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise SourceFormatError(f"cannot read the image ({exc.strerror or exc})", path=path) from exc
    image = cv2.imdecode(data, cv2.IMREAD_COLOR)
    if image is None:
        raise SourceFormatError("the image cannot be decoded (corrupt or unsupported data)", path=path)
    return image


@dataclass(frozen=True, slots=True, eq=False)
class EncodedImage:
    """One image already encoded as a JPEG or PNG file's bytes (written as they are).

    A generator encodes each frame as soon as it is rendered and keeps only these bytes (a
    100-frame clip is ~5 MB of JPEG instead of ~100 MB of pixel arrays).

    Attributes:
        data: The whole file: JPEG (starts ``FF D8 FF``) or PNG (starts with its signature).
        image_format: ``"jpg"`` or ``"png"``; must match ``data`` (checked).
    """

    data: bytes
    image_format: str

    def __post_init__(self) -> None:
        heads = {"jpg": _JPEG_HEAD, "png": _PNG_HEAD}
        head = heads.get(self.image_format)
        if head is None:
            raise ValidationError(f"EncodedImage.image_format: expected 'jpg' or 'png', found {self.image_format!r}")
        if not isinstance(self.data, bytes) or not self.data.startswith(head):
            start = self.data[:8].hex(" ") if isinstance(self.data, bytes) else type(self.data).__name__
            raise ValidationError(
                f"EncodedImage.data: expected the bytes of a {self.image_format.upper()} file, found {start!r}"
            )

    @classmethod
    def encode(cls, image: np.ndarray, image_format: str, jpeg_quality: int) -> EncodedImage:
        """Encode a BGR (or grey) ``uint8`` array ``[H, W, 3]`` (or ``[H, W]``) with OpenCV."""
        return cls(encode_image(image, image_format, jpeg_quality), image_format)


def encode_image(image: np.ndarray, image_format: str, jpeg_quality: int) -> bytes:
    """Encode a BGR (or grey) ``uint8`` array as JPEG or PNG bytes with OpenCV."""
    import cv2

    params = [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)] if image_format == "jpg" else []
    ok, buffer = cv2.imencode(f".{image_format}", image, params)
    if not ok:  # pragma: no cover - cv2 fails only on shapes rejected before
        raise ValueError(f"OpenCV could not encode an image of shape {image.shape} as {image_format}")
    return buffer.tobytes()
