"""What the app knows about a clip folder without reading its frames: files, labels, events.

Everything comes from small files (``label.txt``, ``ignore.txt``, ``metadata.txt``,
``rs2v/clip.json``, ``rs2v/scenario.json``) and the image listings, so the clips table of a
large dataset loads quickly. Frame numbers are the source frame numbers (image file stems).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from roadscene2vec.errors import RoadScene2VecError
from roadscene2vec.sources.original import labels as label_files
from roadscene2vec.sources.original import list_images
from roadscene2vec.sources.original.reader import ORIGINAL_FRAME_PERIOD_S, SCENE_RAW
from roadscene2vec.sources.original.sidecar import read_clip_sidecar
from roadscene2vec.sources.original.trim import trim_range
from roadscene2vec.types import DEFAULT_RISKY_THRESHOLD

RAW_IMAGES = "raw_images"
TOPDOWN_IMAGES = "topdown_images"
_RANGE_NAME = re.compile(r"^(\d+)-(\d+)\.json$")


def _images(folder: Path, name: str) -> dict[int, Path]:
    path = folder / name
    if not path.is_dir():
        return {}
    try:
        return list_images(path, check=False)
    except (RoadScene2VecError, OSError):
        return {}


def frame_numbers(folder: Path) -> list[int]:
    """Source frame numbers of a clip: its dash-cam images, else the range in ``scene_raw/<a>-<b>.json``."""
    images = _images(folder, RAW_IMAGES)
    if images:
        return sorted(images)
    scene = folder / SCENE_RAW
    names = sorted(p.name for p in scene.glob("*.json")) if scene.is_dir() else []
    match = _RANGE_NAME.match(names[0]) if len(names) == 1 else None
    return list(range(int(match.group(1)), int(match.group(2)) + 1)) if match else []


def _scenario(folder: Path) -> dict[str, Any]:
    path = folder / "rs2v" / "scenario.json"
    if not path.is_file():
        return {}
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def _safe(read, default, errors: list[str]):
    try:
        return read()
    except (RoadScene2VecError, OSError, ValueError) as exc:
        errors.append(str(exc))
        return default


def summary(folder: Path, labellers: list[str] | None = None) -> dict[str, Any]:
    """One row of the clips table (JSON-compatible; a broken file is reported in ``errors``)."""
    errors: list[str] = []
    record = _safe(lambda: read_clip_sidecar(folder), None, errors)
    labels = _safe(lambda: label_files.read_labels(folder), None, errors)
    metadata = _safe(lambda: label_files.read_metadata(folder), {}, errors)
    trim = _safe(lambda: trim_range(metadata, path=folder / label_files.METADATA_FILE), None, errors)
    ignored = _safe(lambda: label_files.read_ignore(folder), False, errors)
    scenario = _scenario(folder)
    frames = frame_numbers(folder)
    threshold = record.risky_threshold if record is not None else DEFAULT_RISKY_THRESHOLD
    mean = labels.risk_mean if labels is not None else None
    period = record.frame_period_s if record is not None else ORIGINAL_FRAME_PERIOD_S
    injection = scenario.get("injection") if isinstance(scenario.get("injection"), dict) else None
    thumb = frames[len(frames) // 2] if frames and _images(folder, RAW_IMAGES) else None
    return {
        "clip_id": folder.name,
        "scenario": str(scenario.get("scenario") or metadata.get("scenario") or folder.name.partition("_")[2]),
        "frames": len(frames),
        "first_frame": frames[0] if frames else None,
        "last_frame": frames[-1] if frames else None,
        "fps": round(1.0 / period, 6) if period > 0 else None,
        "frame_period_s": period,
        "risk_mean": mean,
        "risk_count": labels.risk_count if labels is not None else 0,
        "labellers": labellers or [],
        "risky": None if mean is None else bool(mean >= threshold),
        "risky_threshold": threshold,
        "collision": record.collision if record is not None else None,
        "collision_frame": record.collision_frame if record is not None else None,
        "injection": injection.get("kind") if injection else None,
        "ignored": ignored,
        "trim": None if trim is None else {"first_frame": trim[0], "last_frame": trim[1]},
        "thumbnail": None if thumb is None else f"{folder.name}/{RAW_IMAGES}/{_images(folder, RAW_IMAGES)[thumb].name}",
        "errors": errors,
    }


def _frame_of(time_s: Any, first: int, period: float) -> int | None:
    if isinstance(time_s, bool) or not isinstance(time_s, int | float) or not math.isfinite(time_s) or period <= 0:
        return None
    return first + int(round(time_s / period))


def events(folder: Path, first: int, period: float) -> list[dict[str, Any]]:
    """Timeline events of ``rs2v/scenario.json``: the injection's planned trigger and what happened.

    The collision frame comes from ``rs2v/clip.json`` (the summary's ``collision_frame``).
    """
    scenario = _scenario(folder)
    out: list[dict[str, Any]] = []
    injection = scenario.get("injection")
    if isinstance(injection, dict):
        kind = str(injection.get("kind", "injection"))
        frame = _frame_of(injection.get("trigger_s"), first, period)
        if frame is not None:
            out.append({"frame": frame, "kind": "injection", "label": f"{kind} planned (severity "
                        f"{injection.get('severity', '?')}{'' if injection.get('applied') else ', not applied'})"})
        for item in injection.get("events") or []:
            if isinstance(item, dict) and (frame := _frame_of(item.get("time_s"), first, period)) is not None:
                out.append({"frame": frame, "kind": "injection", "label": f"{kind}: {item.get('event', '')}"})
    for item in scenario.get("scenario_events") or []:
        if isinstance(item, dict) and (frame := _frame_of(item.get("time_s"), first, period)) is not None:
            out.append({"frame": frame, "kind": "scenario", "label": str(item.get("event", ""))})
    return sorted(out, key=lambda e: e["frame"])


def detail(folder: Path) -> dict[str, Any]:
    """The player's view of a clip: the summary plus frame images and timeline events."""
    row = summary(folder)
    raw, top = _images(folder, RAW_IMAGES), _images(folder, TOPDOWN_IMAGES)
    numbers = frame_numbers(folder)
    row["frame_list"] = [{"frame": n,
                          "dashcam": f"{folder.name}/{RAW_IMAGES}/{raw[n].name}" if n in raw else None,
                          "topdown": f"{folder.name}/{TOPDOWN_IMAGES}/{top[n].name}" if n in top else None}
                         for n in numbers]
    row["events"] = events(folder, numbers[0], row["frame_period_s"]) if numbers else []
    row["has_boxes"] = (folder / "rs2v" / "boxes.json").is_file()
    return row
