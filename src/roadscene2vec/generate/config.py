"""The typed, validated configuration of a generation run (``rs2v generate``).

Every field that changes the generated data is saved in ``<out>/rs2v-generate.json``; a rerun
into the same folder must use the same values (it then resumes), only ``clips`` may grow and
``workers`` may change (output does not depend on it).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError

#: Fields that may differ between a run and the run it resumes.
RESUMABLE_FIELDS = frozenset({"clips", "workers", "out_dir", "cache_dir"})
_SIZE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_image_size(text: str) -> tuple[int, int]:
    """``"640x360"`` -> ``(640, 360)`` (width, height in pixels).

    Raises:
        ConfigError: Not ``<width>x<height>`` with positive integers.
    """
    match = _SIZE.match(str(text))
    if match is None or min(int(match.group(1)), int(match.group(2))) <= 0:
        raise ConfigError(f"image_size: expected '<width>x<height>' like '640x360', found {text!r}")
    return int(match.group(1)), int(match.group(2))


def _fail(name: str, expected: str, found: Any) -> None:
    raise ConfigError(f"{name}: expected {expected}, found {found!r}")


@dataclass(frozen=True, slots=True)
class GenerateConfig:
    """Settings of one generation run.

    Attributes:
        out_dir: Dataset folder the clips are written to.
        simulator: Registered simulator name (``"sumo"``, ``"highway-env"``).
        scenarios: Scenario names; clip ``n`` uses ``scenarios[n % len(scenarios)]``.
        clips: Number of clips.
        seed: Run seed; each clip's seed derives from (seed, clip number) only.
        workers: Worker processes (1 = in this process). Output is the same for any value.
        fps_hz: Recorded frame rate [Hz].
        duration_s: Clip length [s].
        image_size: Camera image ``(width, height)`` [px].
        images: Render camera images (and the ground-truth boxes that come with them).
        topdown: Also write bird's-eye views to ``topdown_images/`` (needs ``images``).
        risky_share: Fraction of clips of each scenario that get an injected unsafe behaviour.
        severity_weights: Relative frequency of severities 1, 2, 3 among risky clips.
        collision_share: Fraction of clips of each scenario asked to collide (severity 3). With
            ``collision_share`` or ``near_miss_share`` set, severities are planned by exact shares
            instead of ``severity_weights``: collision clips, then near-miss clips (severity 2),
            then mild ones (severity 1) up to ``risky_share``.
        near_miss_share: Fraction of clips of each scenario given a near-miss injection (severity 2).
        collision_retries: A clip asked to collide that did not is simulated again with another
            seed derived from its own, up to this many times (the last attempt is kept either way).
        injections: Injection kinds to draw from (empty = every kind the scenario supports).
        image_format: ``"jpg"`` or ``"png"``.
        jpeg_quality: JPEG quality 0..100.
        cache_dir: Cache for built road networks (see ``sources.sumo.network.resolve_cache_dir``).
        start_number: Number of the first clip (folder ``<number>_<scenario>``).
        options: Extra scenario options passed to every request (``{"lanes": 3}``).
    """

    out_dir: Path
    simulator: str = "sumo"
    scenarios: tuple[str, ...] = ("highway-lanechange",)
    clips: int = 10
    seed: int = 0
    workers: int = 1
    fps_hz: float = 10.0
    duration_s: float = 10.0
    image_size: tuple[int, int] = (640, 360)
    images: bool = True
    topdown: bool = True
    risky_share: float = 0.5
    severity_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    collision_share: float | None = None
    near_miss_share: float | None = None
    collision_retries: int = 0
    injections: tuple[str, ...] = ()
    image_format: str = "jpg"
    jpeg_quality: int = 90
    cache_dir: Path | None = None
    start_number: int = 0
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "out_dir", Path(self.out_dir))
        if self.cache_dir is not None:
            set_(self, "cache_dir", Path(self.cache_dir))
        if not isinstance(self.simulator, str) or not self.simulator:
            _fail("simulator", "a simulator name", self.simulator)
        scenarios = (self.scenarios,) if isinstance(self.scenarios, str) else tuple(self.scenarios)
        if not scenarios or not all(isinstance(s, str) and s for s in scenarios):
            _fail("scenarios", "one or more scenario names", self.scenarios)
        set_(self, "scenarios", scenarios)
        for name, low in (("clips", 0), ("workers", 1), ("start_number", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                _fail(name, f"an integer >= {low}", value)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            _fail("seed", "an integer >= 0", self.seed)
        for name in ("fps_hz", "duration_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (0 < value < math.inf):
                _fail(name, "a positive number", value)
            set_(self, name, float(value))
        size = parse_image_size(self.image_size) if isinstance(self.image_size, str) else tuple(self.image_size)
        if len(size) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in size):
            _fail("image_size", "(width, height) positive integers", self.image_size)
        set_(self, "image_size", (int(size[0]), int(size[1])))
        for name in ("images", "topdown"):
            if not isinstance(getattr(self, name), bool):
                _fail(name, "true or false", getattr(self, name))
        if not isinstance(self.risky_share, int | float) or not 0.0 <= self.risky_share <= 1.0:
            _fail("risky_share", "a number in [0, 1]", self.risky_share)
        set_(self, "risky_share", float(self.risky_share))
        weights = tuple(self.severity_weights)
        if len(weights) != 3 or any(not isinstance(w, int | float) or w < 0 for w in weights) or sum(weights) <= 0:
            _fail("severity_weights", "three non-negative numbers (severity 1, 2, 3), not all zero", self.severity_weights)
        set_(self, "severity_weights", tuple(float(w) for w in weights))
        for name in ("collision_share", "near_miss_share"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
                _fail(name, "a number in [0, 1] or null", value)
            set_(self, name, float(value))
        planned = (self.collision_share or 0.0) + (self.near_miss_share or 0.0)
        if planned > self.risky_share + 1e-9:
            _fail("risky_share", f"at least collision_share + near_miss_share = {planned:g}", self.risky_share)
        retries = self.collision_retries
        if isinstance(retries, bool) or not isinstance(retries, int) or not 0 <= retries <= 10:
            _fail("collision_retries", "an integer 0..10", retries)
        injections = (self.injections,) if isinstance(self.injections, str) else tuple(self.injections)
        if not all(isinstance(k, str) and k for k in injections):
            _fail("injections", "injection kind names", self.injections)
        set_(self, "injections", injections)
        if str(self.image_format).lower() not in ("jpg", "jpeg", "png"):
            _fail("image_format", "'jpg' or 'png'", self.image_format)
        set_(self, "image_format", "png" if str(self.image_format).lower() == "png" else "jpg")
        if isinstance(self.jpeg_quality, bool) or not isinstance(self.jpeg_quality, int) or not 0 <= self.jpeg_quality <= 100:
            _fail("jpeg_quality", "an integer 0..100", self.jpeg_quality)
        if not isinstance(self.options, Mapping):
            _fail("options", "a mapping of scenario options", self.options)
        set_(self, "options", dict(self.options))

    @property
    def frame_count(self) -> int:
        """Frames per clip."""
        return max(1, int(round(self.duration_s * self.fps_hz)))

    def to_json(self) -> dict[str, Any]:
        """JSON-compatible dict of every field (paths as strings)."""
        out = asdict(self)
        out["out_dir"] = str(self.out_dir)
        out["cache_dir"] = None if self.cache_dir is None else str(self.cache_dir)
        for name in ("scenarios", "image_size", "severity_weights", "injections"):
            out[name] = list(out[name])
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> GenerateConfig:
        """Build from a YAML/JSON mapping; unknown keys are an error.

        Raises:
            ConfigError: Unknown key or invalid value.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            _fail("generate config", f"keys among {', '.join(sorted(known))}", unknown)
        if "out_dir" not in data:
            _fail("out_dir", "a folder", None)
        return cls(**dict(data))

    def differences(self, saved: Mapping[str, Any]) -> list[str]:
        """Fields (other than :data:`RESUMABLE_FIELDS`) whose saved value differs from this one."""
        mine = self.to_json()
        return sorted(k for k in mine if k not in RESUMABLE_FIELDS and saved.get(k, mine[k]) != mine[k])
