"""The older ``scene_raw/`` layout: a clip's frames split over several ``*.txt`` JSON files.

sg-risk-assessment's recorders (CARLA 0.9.6 scenario-runner ``SceneGraphExtractor`` and the CARLA
0.9.8 ``lane_change_recorder.py``) flushed their frame dictionary every 50 (resp. 2) frames to
``scene_raw/<first>-<last>.txt``; each file is a JSON object ``{"<frame>": frame_dict, ...}`` in
the same frame schema as the newer recorder except for the ``lane`` entry (see
:mod:`.lanes` for its two older forms) and for missing ``lane_idx``/``orig_lane_idx`` keys.
The ``*.txt`` files are merged here in file-name order; a frame number found in two files, or
twice in one file, is an error naming both places.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original import _json
from roadscene2vec.sources.original._fields import Where, frame_number, obj

#: A frame number -> (its decoded frame dictionary, the file it came from).
RawFrames = dict[int, tuple[Any, Path]]


def frames_of_file(path: Path) -> RawFrames:
    """Decode one frame file (``{"<frame>": frame_dict, ...}``) into frame number -> record."""
    top = _json.load_file(path)
    repeated = _json.duplicates_of(top)
    if repeated:
        frame = frame_number(repeated[0])
        frame = repeated[0][:40] if frame is None else frame
        raise SourceFormatError(
            "duplicate frame number in the file; expected each frame once", path=path, frame=frame
        )
    top = obj(Where(path), top)
    frames: RawFrames = {}
    for key, value in top.items():
        number = frame_number(key)
        if number is None:
            raise SourceFormatError(
                f"expected frame numbers as top-level keys (1 to 18 ASCII digits), found {key[:40]!r}",
                path=path,
                key=key[:40],
            )
        if number in frames:
            raise SourceFormatError(
                f"frame number {number} appears twice (keys written differently, e.g. '7' and '07')",
                path=path,
                frame=number,
            )
        frames[number] = (value, path)
    return frames


def merge_frame_files(paths: list[Path]) -> RawFrames:
    """Merge the frames of several ``*.txt`` files; duplicates across files are an error."""
    merged: RawFrames = {}
    for path in sorted(paths):
        for number, (value, source) in frames_of_file(path).items():
            if number in merged:
                first = merged[number][1]
                raise SourceFormatError(
                    f"duplicate frame number: also in {first.name}; expected each frame in one file only",
                    path=source,
                    frame=number,
                )
            merged[number] = (value, source)
    return merged
