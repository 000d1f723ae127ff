"""Image folders: integer stems, junk skipped, cheap magic-byte checks, decoding."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures import original_builders as builders
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original.images import check_image_file, decode_image, list_images


def test_list_images_sorted_by_integer_and_skips_junk(tmp_path):
    for name in ("10.jpg", "9.png", "00000011.jpeg"):
        (tmp_path / name).write_bytes(builders.PNG_BYTES if name.endswith("png") else builders.JPEG_BYTES)
    for junk in (".DS_Store", "Thumbs.db", ".00000012.jpg.tmp-abc", ".hidden"):
        (tmp_path / junk).write_bytes(b"x")
    images = list_images(tmp_path)
    assert list(images) == [9, 10, 11]
    assert images[11].name == "00000011.jpeg"
    assert list_images(tmp_path / "missing") == {}


def test_check_image_file_accepts_valid_and_rejects_renamed_text(tmp_path):
    good = tmp_path / "1.png"
    good.write_bytes(builders.PNG_BYTES)
    check_image_file(good)
    bad = tmp_path / "2.jpg"
    bad.write_text("hello")
    with pytest.raises(SourceFormatError, match="68 65 6c 6c 6f"):
        check_image_file(bad)


def test_decode_image(tmp_path):
    path = tmp_path / "1.png"
    path.write_bytes(builders.PNG_BYTES)
    image = decode_image(path)
    assert image.shape == (8, 8, 3) and image.dtype == np.uint8 and int(image[0, 0, 0]) == 64
    # Intact head and tail but corrupt middle: only decoding can tell.
    data = bytearray(builders.PNG_BYTES)
    data[40:60] = b"\x00" * 20
    path.write_bytes(bytes(data))
    check_image_file(path)
    with pytest.raises(SourceFormatError, match="cannot be decoded"):
        decode_image(path)
