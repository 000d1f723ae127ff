"""What a SUMO scenario provides: a network, traffic around the ego and the ego's own plan.

A scenario draws all its random choices up front from the clip's random generator (so a clip is
a pure function of its seed) into a JSON-compatible plan, then builds its traffic through libsumo
at time 0. The ego is always the SUMO vehicle :data:`~roadscene2vec.types.actor.EGO_ID`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from roadscene2vec.sources.sumo.network import NetworkSpec
from roadscene2vec.sources.sumo.roadmap import NetInfo


@dataclass(slots=True)
class EgoState:
    """What the scenario and the injections know about the ego at one step."""

    time_s: float
    edge_id: str
    lane_index: int
    lane_pos_m: float
    speed_mps: float
    lateral_m: float


@dataclass(slots=True)
class ScenarioRun:
    """Mutable per-clip state of a scenario (its plan plus what happened).

    Attributes:
        plan: JSON-compatible random choices of this clip.
        events: JSON-compatible log of what the scenario did (time [s] relative to recording).
        lane_change_direction: ``"left"``/``"right"`` when the ego has a planned lane change.
        state: Scenario-private bookkeeping (not recorded).
    """

    plan: dict[str, Any]
    events: list[dict[str, Any]] = field(default_factory=list)
    lane_change_direction: str | None = None
    state: dict[str, Any] = field(default_factory=dict)


class Scenario(ABC):
    """A SUMO scenario."""

    name: str = ""
    #: Injection kinds that make sense in this scenario.
    injection_kinds: tuple[str, ...] = ()

    @abstractmethod
    def plan(self, rng: np.random.Generator, options: Mapping[str, Any]) -> dict[str, Any]:
        """Draw every random choice of one clip (network size, traffic, ego manoeuvre)."""

    @abstractmethod
    def network(self, plan: Mapping[str, Any]) -> NetworkSpec:
        """The network this clip runs on."""

    @abstractmethod
    def populate(self, api, net: NetInfo, run: ScenarioRun, rng: np.random.Generator) -> None:
        """Add the ego (:data:`~roadscene2vec.types.actor.EGO_ID`) and the traffic at time 0."""

    def start(self, api, net: NetInfo, run: ScenarioRun) -> None:  # noqa: B027 (optional hook)
        """Called after the first simulation step (the traffic added at time 0 is on the road)."""

    def warmup_s(self, plan: Mapping[str, Any]) -> float:
        """Unrecorded simulated time before the first frame [s]."""
        return float(plan.get("warmup_s", 4.0))

    def control(self, api, net: NetInfo, run: ScenarioRun, ego: EgoState, t_s: float) -> None:  # noqa: B027
        """Called before every recorded step (``t_s`` = time since the first frame [s])."""

    def metadata(self, run: ScenarioRun) -> dict[str, Any]:
        """Entries for ``metadata.txt`` (the original's keys where they apply)."""
        return {"lane_change_direction": run.lane_change_direction}


def xml_element(tag: str, attrs: Mapping[str, Any], children: str = "") -> str:
    """One XML element with quoted attributes (values formatted with ``str``)."""
    text = " ".join(f"{k}={quoteattr(_fmt(v))}" for k, v in attrs.items())
    if children:
        return f"<{tag} {text}>{children}</{tag}>"
    return f"<{tag} {text}/>"


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


def plain_file(root: str, elements: list[str]) -> str:
    """A plain-XML file (``<nodes>``/``<edges>``) from element strings."""
    body = "\n".join(f"    {e}" for e in elements)
    return f'<?xml version="1.0" encoding="UTF-8"?>\n<{root}>\n{body}\n</{root}>\n'


def shape_attr(points: np.ndarray) -> str:
    """SUMO ``shape`` attribute from ``[K, 2]`` points [m]."""
    return " ".join(f"{x:.2f},{y:.2f}" for x, y in points)


def choose(rng: np.random.Generator, items, weights=None):
    """One item drawn with ``rng`` (weights need not be normalised)."""
    items = list(items)
    if weights is None:
        return items[int(rng.integers(len(items)))]
    p = np.asarray(weights, dtype=float)
    return items[int(rng.choice(len(items), p=p / p.sum()))]
