"""The concrete hostile inputs of issue #16, each a function damaging one good clip folder of ours."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path


def _scene(folder: Path) -> Path:
    return next((folder / "scene_raw").glob("*.json"))


def _replace(path: Path, old: str, new: str, count: int = -1) -> None:
    text = path.read_text()
    assert old in text, (old, path)
    path.write_text(text.replace(old, new, count))


def _rename_first_frame(key: str) -> Callable[[Path], None]:
    def edit(folder: Path) -> None:
        _replace(_scene(folder), '{"0": {', '{"' + key + '": {', 1)

    return edit


def _clip_json(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def edit(folder: Path) -> None:
        path = folder / "rs2v" / "clip.json"
        record = json.loads(path.read_text())
        change(record)
        path.write_text(json.dumps(record))

    return edit


def _stamps(record: dict, stamps: dict) -> None:
    record["timestamps_s"] = stamps


#: name -> edit of a clip folder written by ``write_clip(synthetic_scene_clip(n, num_frames=4))``.
ISSUE_CASES: dict[str, Callable[[Path], None]] = {
    "actor id with a lone surrogate": lambda f: _replace(_scene(f), "car_0", "car_\\ud800"),
    "metadata with non-string keys": lambda f: (f / "metadata.txt").write_text("{1: 2, 'a': 3}"),
    "label count beyond int64": lambda f: (f / "label.txt").write_text("0.5, 99999999999999999999"),
    "label count beyond int32": lambda f: (f / "label.txt").write_text("0.5, 1e18"),
    "integer over 4,300 digits": lambda f: _replace(_scene(f), '"lane_index": 1', '"lane_index": 1' + "0" * 4400, 1),
    "1e400": lambda f: _replace(_scene(f), '"position_m": [0.0', '"position_m": [1e400', 1),
    "frame key 10^400": _rename_first_frame("1" + "0" * 400),
    "metadata nested 1,000 levels": lambda f: (f / "metadata.txt").write_text('{"a": ' * 1000 + "1" + "}" * 1000),
    "timestamps_s key '²'": _clip_json(lambda r: _stamps(r, {"\u00b2": 0.0, "0": 0.0, "1": 0.1, "2": 0.2, "3": 0.3})),
    "frame number 2^63": _rename_first_frame(str(2**63)),
    "coordinates of 1e308": lambda f: _replace(_scene(f), '"position_m": [0.0, 0.0', '"position_m": [1e308, -1e308', 1),
    "lane index 1e30": lambda f: _replace(_scene(f), '"lane_index": 1,', '"lane_index": 1e30,', 1),
    "decreasing timestamps": _clip_json(lambda r: _stamps(r, {"0": 0.3, "1": 0.2, "2": 0.1, "3": 0.0})),
    "Arabic-digit frame key": _rename_first_frame("\u0663"),
    "frame key '40\\n'": _rename_first_frame("40\\n"),
    "NaN coordinate": lambda f: _replace(_scene(f), '"position_m": [0.0', '"position_m": [NaN', 1),
    "binary scene file": lambda f: _scene(f).write_bytes(bytes(range(256)) * 4),
    "UTF-16 metadata": lambda f: (f / "metadata.txt").write_bytes('{"a": 1}'.encode("utf-16")),
    "clip.json collision_frame without collision": _clip_json(lambda r: r["labels"].update(collision_frame=1)),
    "frame period 0": _clip_json(lambda r: r.update(frame_period_s=0.0)),
}
