"""The contract between the clip generator and the simulators that feed it.

A simulator adapter (SUMO, highway-env, CARLA) turns a :class:`ClipRequest` into a
:class:`SimulatedClip`; the generator (``roadscene2vec.generate``) schedules requests over
processes, renders camera images from the simulated state, scores risk and writes clips.

The contract lives in ``sources`` (not in ``generate``) so that the adapters, which sit below the
generator, never import upwards.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from roadscene2vec.types import Clip
from roadscene2vec.types.road import RoadMap


@dataclass(frozen=True, slots=True)
class ClipRequest:
    """What to simulate for one clip.

    Attributes:
        clip_number: Integer id of the clip (folder ``<clip_number>_<scenario>``).
        scenario: Scenario name understood by the simulator (``"highway-lanechange"``).
        seed: Seed of everything random in this clip (derived from the run seed and the number).
        fps_hz: Recorded frame rate [Hz].
        duration_s: Recorded length [s].
        options: Scenario options (risky share, injection kind and severity, traffic density...).
    """

    clip_number: int
    scenario: str
    seed: int
    fps_hz: float = 10.0
    duration_s: float = 10.0
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True, eq=False)
class SimulatedClip:
    """The simulated ground truth of one clip, before rendering and writing.

    Attributes:
        clip: Frames, labels (collision flag/frame and risk) and metadata; no images yet.
        road_map: Lane geometry for the renderers.
        scenario_record: JSON-compatible record of what was injected, when and to whom.
    """

    clip: Clip
    road_map: RoadMap
    scenario_record: Mapping[str, Any] = field(default_factory=dict)


@runtime_checkable
class ClipSimulator(Protocol):
    """A simulator adapter."""

    name: str

    def scenarios(self) -> tuple[str, ...]:
        """Names of the scenarios this simulator can run."""
        ...

    def simulate(self, request: ClipRequest) -> SimulatedClip:
        """Run one clip. Deterministic for a given request."""
        ...
