"""One clip end to end: simulate, score (if the adapter did not), render, write atomically."""

from __future__ import annotations

import dataclasses
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from roadscene2vec.generate.config import GenerateConfig
from roadscene2vec.generate.report import ClipOutcome
from roadscene2vec.safety.risk import safety_record, score_clip
from roadscene2vec.sources.protocol import ClipRequest, ClipSimulator, SimulatedClip

TOPDOWN_FOLDER = "topdown_images"


def retry_seed(seed: int, attempt: int) -> int:
    """The seed of retry ``attempt`` (>= 1) of a clip whose own seed is ``seed`` (31-bit)."""
    import numpy as np

    state = np.random.SeedSequence(seed, spawn_key=(7, attempt)).generate_state(1, dtype=np.uint32)
    return int(state[0] >> 1)


def clip_folder_name(request: ClipRequest) -> str:
    """Folder name of a request's clip: ``<number>_<scenario>`` (the original's contract)."""
    return f"{request.clip_number}_{request.scenario}"


class ClipProducer:
    """Turns requests into clip folders (one per process; holds the simulator and camera).

    Args:
        config: The run configuration.
        simulator: The simulator adapter.
    """

    def __init__(self, config: GenerateConfig, simulator: ClipSimulator) -> None:
        self.config = config
        self.simulator = simulator
        self.camera = None
        if config.images:
            from roadscene2vec.render import CameraModel

            width, height = config.image_size
            self.camera = CameraModel(width_px=width, height_px=height)
        # With a core to spare (fewer worker processes than cores, e.g. the default single
        # worker), images are encoded in a thread beside the rendering: OpenCV releases the GIL
        # while it encodes. With a worker per core the thread would only take turns with them.
        self._encoder: ThreadPoolExecutor | None = None
        if config.images and (os.cpu_count() or 1) > config.workers:
            self._encoder = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rs2v-encode")

    def produce(self, request: ClipRequest) -> ClipOutcome:
        """Generate and write one clip; an existing folder is left alone (``status="existing"``).

        Raises:
            SimulationError, ConfigError: From the simulator (the runner records them).
        """
        started = time.perf_counter()
        clip_id = clip_folder_name(request)
        severity = int(request.options.get("severity", 0))
        if (self.config.out_dir / clip_id).is_dir():
            return ClipOutcome(request.clip_number, clip_id, request.scenario, "existing", severity)
        simulated = self._simulate(request)
        clip, safety = self._labelled(simulated)
        if clip.clip_id != clip_id:
            clip = dataclasses.replace(clip, clip_id=clip_id)
        images, extra, sidecars = self._render(simulated, clip)
        record = {k: v for k, v in simulated.scenario_record.items() if k != "safety"}
        sidecars.update(scenario=record, safety=safety)
        from roadscene2vec.sources.original import write_clip

        try:
            write_clip(clip, self.config.out_dir, images=images, extra_images=extra, sidecars=sidecars,
                       image_format=self.config.image_format, jpeg_quality=self.config.jpeg_quality)
        except FileExistsError:  # another run wrote it meanwhile: keep theirs (same seed, same data)
            return ClipOutcome(request.clip_number, clip_id, request.scenario, "existing", severity)
        injection = record.get("injection") or {}
        return ClipOutcome(
            number=request.clip_number,
            clip_id=clip_id,
            scenario=request.scenario,
            status="written",
            severity=severity,
            injection=str(injection.get("kind", "") if isinstance(injection, dict) else ""),
            risk_score=clip.labels.risk_mean,
            collision=clip.labels.collision,
            seconds=time.perf_counter() - started,
        )

    def _simulate(self, request: ClipRequest) -> SimulatedClip:
        """Simulate ``request``; a clip asked to collide is retried with derived seeds until it does.

        ``collision_retries`` (set by the runner for collision-level clips) is a generator option,
        not a scenario option, so it is taken out of the request the simulator sees. Attempt ``k``
        uses :func:`retry_seed` of the clip's seed, so the outcome stays a function of the request.
        """
        retries = int(request.options.get("collision_retries", 0))
        options = {k: v for k, v in request.options.items() if k != "collision_retries"}
        attempt_request = dataclasses.replace(request, options=options)
        simulated = self.simulator.simulate(attempt_request)
        attempt = 0
        while attempt < retries and not simulated.clip.labels.collision:
            attempt += 1
            simulated = self.simulator.simulate(dataclasses.replace(attempt_request, seed=retry_seed(request.seed, attempt)))
        if retries:
            record = {**simulated.scenario_record, "collision_attempts": attempt + 1}
            simulated = dataclasses.replace(simulated, scenario_record=record)
        return simulated

    @staticmethod
    def _labelled(simulated: SimulatedClip):
        """The clip with risk labels, and the safety sidecar (scored here if the adapter did not)."""
        clip = simulated.clip
        saved = simulated.scenario_record.get("safety")
        if clip.labels.risk_mean is not None and isinstance(saved, dict) and "measures" in saved:
            return clip, saved
        assessment = score_clip(clip.frames, collision_frame=clip.labels.collision_frame,
                                frame_period_s=clip.frame_period_s)
        if clip.labels.risk_mean is None:
            clip = dataclasses.replace(clip, labels=assessment.labels)
        return clip, safety_record(assessment)

    def _render(self, simulated: SimulatedClip, clip) -> tuple[dict[int, Any], dict[str, Any], dict[str, Any]]:
        """Render and encode every frame's images; the boxes and camera sidecars.

        Each image is encoded as soon as it is drawn (in the encoder thread, if there is one), so
        a clip holds its JPEG (or PNG) bytes, not 100 frames of pixel arrays (~70 MB at 640x360,
        plus the bird's-eye views).
        """
        if self.camera is None:
            return {}, {}, {}
        from roadscene2vec.render import render_camera, render_topdown
        from roadscene2vec.sources.original import EncodedImage

        fmt, quality = self.config.image_format, self.config.jpeg_quality
        encoder = self._encoder

        def encoded(image) -> EncodedImage | Future[EncodedImage]:
            if encoder is None:
                return EncodedImage.encode(image, fmt, quality)
            return encoder.submit(EncodedImage.encode, image, fmt, quality)

        images: dict[int, Any] = {}
        topdown: dict[int, Any] = {}
        boxes: dict[str, list[dict[str, Any]]] = {}
        for frame in clip.frames:
            view = render_camera(frame, simulated.road_map, self.camera)
            images[frame.frame_index] = encoded(view.image)
            boxes[str(frame.frame_index)] = [box.to_json() for box in view.boxes]
            if self.config.topdown:
                topdown[frame.frame_index] = encoded(render_topdown(frame, simulated.road_map))
        if encoder is not None:  # in frame order; an encoding error surfaces here
            images = {index: pending.result() for index, pending in images.items()}
            topdown = {index: pending.result() for index, pending in topdown.items()}
        extra = {TOPDOWN_FOLDER: topdown} if topdown else {}
        return images, extra, {"boxes": {"frames": boxes}, "camera": self.camera.to_json()}


def existing_clip(out_dir: Path, request: ClipRequest) -> bool:
    """Whether the request's clip folder is already complete on disk (folders appear atomically)."""
    return (Path(out_dir) / clip_folder_name(request)).is_dir()
