"""Bird's-eye calibration from lane-line points clicked in the browser.

The same functions as ``rs2v calibrate-bev``: :func:`roadscene2vec.images.calibrate.calibrate`
derives the parameters, :func:`~roadscene2vec.images.calibrate_preview.preview_image` draws the
original next to the warped road, and ``OriginalBev.save`` writes ``bev.json`` atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

Segment = tuple[float, float, float, float]

#: File name of the calibration in the dataset root (what ``rs2v extract --bev`` reads).
BEV_FILE = "bev.json"


def _compute(image_path: Path, left: Segment, right: Segment, dash: Segment, lane_width_ft: float,
             dash_length_ft: float):
    from roadscene2vec.images.calibrate import calibrate
    from roadscene2vec.sources.original import decode_image

    pixels = decode_image(image_path)
    h, w = pixels.shape[:2]
    return pixels, calibrate(w, h, left, right, dash, lane_width_ft=lane_width_ft, dash_length_ft=dash_length_ft)


def calibrate_points(image_path: Path, left: Segment, right: Segment, dash: Segment, *, lane_width_ft: float = 12.0,
                     dash_length_ft: float = 10.0, save_to: Path | None = None) -> dict[str, Any]:
    """The calibration of one frame's points; with ``save_to`` also written as ``bev.json``.

    Raises:
        ConfigError: Points outside the image, lines that do not meet, a degenerate dash.
        SourceFormatError: An unreadable image.
    """
    _, result = _compute(image_path, left, right, dash, lane_width_ft, dash_length_ft)
    if save_to is not None:
        from roadscene2vec.images.bev_loader import load_bev

        result.bev.save(save_to)
        if load_bev(save_to) != result.bev:  # what we wrote must read back as the same parameters
            raise OSError(f"{save_to}: the written bev.json does not read back as written")
    return {"bev": result.bev.to_json(), "horizon_row_px": round(result.horizon_row_px, 2),
            "parallel_error_deg": round(result.parallel_error_deg, 3),
            "saved": None if save_to is None else save_to.name}


def preview_png(image_path: Path, left: Segment, right: Segment, dash: Segment, *, lane_width_ft: float = 12.0,
                dash_length_ft: float = 10.0) -> bytes:
    """PNG of the original | warped preview with the three segments drawn."""
    import cv2

    from roadscene2vec.images.calibrate_preview import preview_image

    pixels, result = _compute(image_path, left, right, dash, lane_width_ft, dash_length_ft)
    ok, data = cv2.imencode(".png", preview_image(pixels, result.bev, [left, right, dash]))
    if not ok:
        raise OSError(f"{image_path}: OpenCV could not encode the preview")
    return data.tobytes()
