"""Image extraction: a clip folder's images -> detections -> frames -> scene graphs.

The graphs come from the same :class:`~roadscene2vec.extract.GraphExtractor` as ground-truth
extraction; only the frames differ (built by :mod:`.to_frames` from detections). Two entry
points:

* :func:`run_image_clip` / :func:`extract_image_clip` - one folder, in this process, returning
  the intermediate results (detections, frames, timings) or just the graphs;
* :func:`read_image_clip` - a ``Clip`` whose frames come from detections, for the store's
  extraction pipeline (``rs2v extract --source images``): it plugs in as its ``read_clip``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from roadscene2vec.detect.detections import Detections, Detector, ImageFrame
from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.ego_speed import EgoSpeedMode, check_mode, ego_motion_for
from roadscene2vec.images.lane_markings import LaneLines, find_lane_lines
from roadscene2vec.images.to_frames import ToFramesConfig, detections_to_frames
from roadscene2vec.types import Clip, Frame
from roadscene2vec.types.graph import GraphBatch

#: Frames decoded and detected at once (bounds memory for long clips).
CHUNK_FRAMES = 32


@dataclass(frozen=True, slots=True, eq=False)
class ImageClipResult:
    """Everything image extraction made for one clip.

    Attributes:
        frames: The image frames that were detected (after subsampling).
        detections: Detections of each frame.
        lane_lines: Lane lines found in each frame (``None`` where none were found or looked for).
        scene_frames: The :class:`Frame` built from each frame's detections.
        graphs: The scene graphs (``None`` when no extractor was given).
        seconds: Wall time per stage: ``detect`` (decoding, detection and lane lines),
            ``project``, ``graphs`` [s].
        ego_speed: Where the ego's speed came from: ``"recorded"`` (the clip's recorded ego
            state) or ``"none"`` (unknown: relative velocities only; see :mod:`.ego_speed`).
    """

    frames: tuple[ImageFrame, ...]
    detections: tuple[Detections, ...]
    lane_lines: tuple[LaneLines | None, ...]
    scene_frames: tuple[Frame, ...]
    graphs: GraphBatch | None
    seconds: dict[str, float] = field(default_factory=dict)
    ego_speed: str = "none"


def list_image_frames(folder: str | Path, frames_limit: int | None = None) -> list[ImageFrame]:
    """The frames of ``<folder>/raw_images`` (optionally subsampled as the original does).

    Raises:
        SourceFormatError: No images, or a malformed image folder.
    """
    from roadscene2vec.extract.subsample import subsample
    from roadscene2vec.sources.original import list_images
    from roadscene2vec.sources.original.images import RAW_IMAGES

    folder = Path(folder)
    images = list_images(folder / RAW_IMAGES)
    if not images:
        raise SourceFormatError(f"expected images in {RAW_IMAGES}/, found none", path=folder)
    frames = [ImageFrame(frame_index=k, path=p, clip_folder=folder) for k, p in images.items()]
    return list(subsample(frames, frames_limit)) if frames_limit else frames


def detect_frames(detector: Detector, frames: list[ImageFrame], *, lanes_bev: CameraBev | None = None
                  ) -> tuple[list[Detections], list[LaneLines | None]]:
    """Run ``detector`` on ``frames`` in chunks of :data:`CHUNK_FRAMES`; with ``lanes_bev``, also
    look for lane lines in each image (detection boxes blanked).

    Returns:
        Detections and lane lines (all ``None`` without ``lanes_bev``) of every frame.
    """
    detections: list[Detections] = []
    lines: list[LaneLines | None] = []
    needs_pixels = lanes_bev is not None or getattr(detector, "name", "") != "oracle"
    for start in range(0, len(frames), CHUNK_FRAMES):
        chunk = frames[start:start + CHUNK_FRAMES]
        if needs_pixels:
            chunk = [f if f.image is not None else ImageFrame(f.frame_index, f.path, f.pixels(), f.clip_folder)
                     for f in chunk]
        found = detector.detect(chunk)
        detections.extend(found)
        for frame, det in zip(chunk, found, strict=True):
            lines.append(None if lanes_bev is None else find_lane_lines(frame.pixels(), lanes_bev, det.boxes_xyxy_px))
    return detections, lines


def lanes_bev_for(bev, config: ToFramesConfig | None) -> CameraBev | None:
    """The camera model to look for lane lines with, or ``None`` (offsets mode or no camera model)."""
    config = config or ToFramesConfig()
    if config.lanes == "offsets" or not isinstance(bev, CameraBev):
        if config.lanes == "markings" and not isinstance(bev, CameraBev):
            raise ConfigError("lanes='markings' needs a camera model BEV (a camera JSON), not the original bev.json")
        return None
    return bev


def _timestamps(folder: Path, frames: list[ImageFrame]) -> list[float]:
    from roadscene2vec.sources.original.reader import ORIGINAL_FRAME_PERIOD_S
    from roadscene2vec.sources.original.sidecar import read_clip_sidecar

    record = read_clip_sidecar(folder)
    first = frames[0].frame_index if frames else 0
    if record is not None and record.timestamps_s is not None:
        return [record.timestamps_s.get(f.frame_index, 0.0) for f in frames]
    period = record.frame_period_s if record is not None else ORIGINAL_FRAME_PERIOD_S
    return [(f.frame_index - first) * period for f in frames]


def run_image_clip(folder: str | Path, detector: Detector, bev, extractor=None, *,
                   config: ToFramesConfig | None = None, frames_limit: int | None = None,
                   every: int = 1, max_frames: int | None = None,
                   only_frames: set[int] | None = None, ego_speed: str = "auto") -> ImageClipResult:
    """Detect, project and (with an extractor) build the graphs of one clip folder.

    Args:
        folder: Clip folder with ``raw_images/``.
        detector: Any :class:`Detector`.
        bev: Ground projection (:func:`~roadscene2vec.images.bev_loader.load_bev`).
        extractor: A ``GraphExtractor``; ``None`` stops after the frames.
        config: Placement options.
        frames_limit: Keep at most this many frames (the original's subsampling); ``None``
            uses the extractor config's ``frames_limit``.
        every: Then keep every ``every``-th frame (previews).
        max_frames: Then keep at most this many (previews).
        only_frames: Then keep only these frame numbers (pictures of chosen moments).
        ego_speed: ``"auto"``, ``"recorded"`` or ``"none"`` (:mod:`.ego_speed`).

    Raises:
        SourceFormatError: No images; with ``ego_speed`` ``"recorded"``, no readable recorded
            ego state (also with ``"auto"`` when ``scene_raw/`` exists but cannot be read).
        ConfigError: An unknown ``ego_speed``.
    """
    check_mode(ego_speed)
    folder = Path(folder)
    if frames_limit is None and extractor is not None:
        frames_limit = extractor.config.frames_limit
    frames = list_image_frames(folder, frames_limit)[::every][:max_frames]
    if only_frames is not None:
        frames = [f for f in frames if f.frame_index in only_frames]
        if not frames:
            raise SourceFormatError(f"none of the frames {sorted(only_frames)} is in the clip", path=folder)
    motion = ego_motion_for(folder, [f.frame_index for f in frames], ego_speed)
    t0 = time.perf_counter()
    detections, lines = detect_frames(detector, frames, lanes_bev=lanes_bev_for(bev, config))
    t1 = time.perf_counter()
    scene = detections_to_frames(detections, bev, [f.frame_index for f in frames], _timestamps(folder, frames),
                                 config, lines, motion.speeds_mps, motion.yaw_rates_radps)
    t2 = time.perf_counter()
    graphs = extractor.extract_frames(scene) if extractor is not None else None
    t3 = time.perf_counter()
    return ImageClipResult(tuple(frames), tuple(detections), tuple(lines), tuple(scene), graphs,
                           {"detect": t1 - t0, "project": t2 - t1, "graphs": t3 - t2}, motion.source)


def extract_image_clip(folder: str | Path, detector: Detector, bev, extractor, *,
                       config: ToFramesConfig | None = None, ego_speed: str = "auto") -> GraphBatch:
    """The scene graphs of one clip folder's images (subsampled by the extractor's ``frames_limit``)."""
    result = run_image_clip(folder, detector, bev, extractor, config=config, ego_speed=ego_speed)
    assert result.graphs is not None
    return result.graphs


# --------------------------------------------------------------------------- store integration

@dataclass(frozen=True, slots=True)
class ImageSource:
    """Picklable description of image extraction, for worker processes.

    Attributes:
        detector: Detector name or path (:func:`~roadscene2vec.detect.detectors.build_detector`).
        bev: BEV file or clip-relative camera sidecar; ``None`` reads each clip's own
            ``rs2v/camera.json``.
        score_threshold: Minimum detection confidence (``None``: the detector's recommended one).
        device: Inference device.
        batch_size: Images per forward pass.
        frames_limit: Subsample before detecting (the extractor's ``frames_limit``).
        lanes: Lane assignment (:attr:`ToFramesConfig.lanes`): ``"auto"``, ``"markings"`` or
            ``"offsets"``.
        threads: Torch CPU threads of the process that runs the detector (``None``: torch's
            choice, one per core). With several worker processes each should get its share of
            the cores, or they slow each other down.
        ego_speed: The ego's own speed (:mod:`.ego_speed`): ``"auto"`` (default: the clip's
            recorded ego state when it has one, else none), ``"recorded"`` (required) or
            ``"none"`` (relative velocities only: TTC but no headway). Each clip's metadata
            records which it got (``image_ego_speed``).

    Raises:
        ConfigError: A field out of range (named in the message).
    """

    detector: str
    bev: str | None = None
    score_threshold: float | None = None
    device: str = "cpu"
    batch_size: int = 1
    frames_limit: int | None = None
    lanes: str = "auto"
    threads: int | None = None
    ego_speed: EgoSpeedMode = "auto"

    def __post_init__(self) -> None:
        ToFramesConfig(lanes=self.lanes)  # validates lanes
        check_mode(self.ego_speed)
        if self.threads is not None and (isinstance(self.threads, bool) or int(self.threads) < 1):
            raise ConfigError(f"threads: expected >= 1 or None, found {self.threads!r}")
        if self.score_threshold is not None and not 0.0 <= float(self.score_threshold) <= 1.0:
            raise ConfigError(f"score_threshold: expected a value in [0, 1], found {self.score_threshold!r}")
        if self.batch_size < 1:
            raise ConfigError(f"batch_size: expected >= 1, found {self.batch_size!r}")

    def resolved(self) -> ImageSource:
        """Copy with the detector's and the BEV's file paths made absolute (workers may run elsewhere)."""
        from dataclasses import replace

        spec = self.detector
        prefix, sep, rest = spec.partition(":")
        if sep and prefix in ("precomputed", "yolo"):
            spec = f"{prefix}:{Path(rest).resolve()}"
        elif not sep and spec != "oracle" and Path(spec).exists():
            spec = str(Path(spec).resolve())
        bev = None if self.bev is None else str(Path(self.bev).resolve())
        return replace(self, detector=spec, bev=bev)

    def provenance(self) -> dict[str, object]:
        """What a store records about the images' extraction (``manifest.json`` ``sources``).

        Device and batch size are left out: they do not change the graphs. Files (detector,
        BEV) are recorded with their content hash, so a retrained detector or a recalibrated
        BEV counts as another source.
        """
        prefix, sep, rest = self.detector.partition(":")
        detector_file = Path(rest) if sep and prefix in ("precomputed", "yolo") else (
            None if sep or self.detector == "oracle" else Path(self.detector))
        return {
            "kind": "images",
            "detector": self.detector,
            "detector_sha256": _file_sha256(detector_file),
            "bev": self.bev,
            "bev_sha256": _file_sha256(None if self.bev is None else Path(self.bev)),
            "score_threshold": self.score_threshold,
            "lanes": self.lanes,
            "ego_speed": self.ego_speed,
        }


def _file_sha256(path: Path | None) -> str | None:
    """Content hash of a file (of ``detector.json`` / ``rs2v/camera.json`` for a folder); ``None`` if unreadable.

    A detector JSON is hashed together with its ``.safetensors`` weights beside it, so new weights
    under an unchanged description count as another detector.
    """
    import hashlib

    if path is None:
        return None
    if path.is_dir():
        path = next((p for p in (path / "detector.json", path / "rs2v" / "camera.json") if p.is_file()), path)
    parts = [path]
    if path.suffix == ".json" and path.with_suffix(".safetensors").is_file():
        parts.append(path.with_suffix(".safetensors"))
    digest = hashlib.sha256()
    try:
        for part in parts:
            with open(part, "rb") as handle:
                for block in iter(lambda handle=handle: handle.read(1 << 20), b""):
                    digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


_DETECTORS: dict[ImageSource, Detector] = {}


def detector_for(source: ImageSource) -> Detector:
    """The detector of ``source``, built once per process (later calls with the same source reuse it).

    Raises:
        ConfigError: An unknown detector form.
        SourceFormatError: Unreadable detector files.
        MissingExtraError: A detector whose optional dependency is missing.
    """
    from roadscene2vec.detect.detectors import DetectorOptions, build_detector

    if source not in _DETECTORS:  # one model per process
        _DETECTORS.clear()
        if source.threads is not None:
            import torch

            torch.set_num_threads(int(source.threads))
        _DETECTORS[source] = build_detector(source.detector, DetectorOptions(source.score_threshold, source.device,
                                                                            source.batch_size))
    return _DETECTORS[source]


_detector_for = detector_for


def read_image_clip(folder: Path, source: ImageSource) -> Clip:
    """A :class:`Clip` of a folder's images whose frames are built from detections.

    Labels, metadata and the ignore flag are read as for any clip folder; ``scene_raw/`` is not
    needed (with ``ego_speed`` ``"auto"`` its ego speed is used when it is there), and the
    metadata gets ``image_ego_speed``: ``"recorded"`` or ``"none"``. With ``frames_limit``, a collision frame that subsampling dropped moves to the next
    kept frame (the last one if none follows), so the label survives.

    Use it as the store pipeline's reader: ``functools.partial(read_image_clip, source=...)``.
    """
    from dataclasses import replace

    from roadscene2vec.images.bev_loader import load_bev
    from roadscene2vec.images.ego_speed import METADATA_KEY as EGO_SPEED_KEY
    from roadscene2vec.sources.original import labels as label_files
    from roadscene2vec.sources.original.sidecar import read_clip_sidecar
    from roadscene2vec.sources.original.trim import trim_clip

    folder = Path(folder)
    bev = load_bev(source.bev if source.bev is not None else folder)
    result = run_image_clip(folder, detector_for(source), bev, None, config=ToFramesConfig(lanes=source.lanes),
                            frames_limit=source.frames_limit, ego_speed=source.ego_speed)
    record = read_clip_sidecar(folder)
    labels = label_files.read_labels(folder, **({"risky_threshold": record.risky_threshold} if record else {}))
    if record is not None and record.collision is not None:
        labels = replace(labels, collision=record.collision, collision_frame=record.collision_frame)
    kept = [f.frame_index for f in result.scene_frames]
    if labels.collision_frame is not None and labels.collision_frame not in kept:
        later = [k for k in kept if k >= labels.collision_frame]
        labels = replace(labels, collision_frame=later[0] if later else kept[-1])
    period = record.frame_period_s if record is not None else 0.05
    return trim_clip(Clip(
        clip_id=folder.name,
        frames=result.scene_frames,
        frame_period_s=period,
        labels=labels,
        metadata={**label_files.read_metadata(folder), EGO_SPEED_KEY: result.ego_speed},
        ignored=label_files.read_ignore(folder),
        image_paths={f.frame_index: f.path for f in result.frames if f.path is not None},
    ), path=folder / label_files.METADATA_FILE)  # rs2v app's non-destructive trim
