"""Extraction config: vocabularies, thresholds with explicit units, and which kinds relate.

One frozen pydantic model, :class:`ExtractionConfig`, describes both rule sets:

* ``rules: default`` - the corrected rules (docs/extraction-rules.md): distances converted from
  ``units`` to metres once, half-open bins and sectors, unordered kind pairs.
* ``rules: compat`` - the original tool's rules, including its defects (§3 of the behaviour
  spec): the numbers are applied to CARLA's integer metres whatever ``units`` says, ranges are
  inclusive, kind pairs are ordered.

Fields that only one rule set reads are optional; the cross-field checks below say which.
Distances in this model are in ``units``; :meth:`ExtractionConfig.metres` converts.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from functools import cached_property
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from roadscene2vec.extract._checks import FieldProblem, check_config

#: Metres per unit of distance in the config.
METRES_PER_UNIT: dict[str, float] = {"feet": 0.3048, "metres": 1.0}

#: Relation families a kind pair can be given.
Family = Literal["proximity", "directional", "lateral", "timing"]


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ProximityBin(_Frozen):
    """One distance bin: ``relation`` holds below ``max_distance`` (in the config's units)."""

    relation: str
    max_distance: float = Field(gt=0)


class Sector(_Frozen):
    """A directional relation and the angle ranges where it holds.

    ``ranges_deg`` are ``[from, to]`` pairs in degrees within ``[0, 360]``. Default rules: the
    angle is measured in the reference actor's frame, 0 = straight ahead, counter-clockwise
    (left) positive, and each range is half-open ``[from, to)``. Compat: the original's angle
    convention and inclusive ranges.
    """

    relation: str
    ranges_deg: tuple[tuple[float, float], ...] = Field(min_length=1)


class DirectionalConfig(_Frozen):
    """Directional relations.

    Attributes:
        sectors: Relations with their angle ranges.
        gate_relation: Default rules: directional edges only for pairs closer than the upper
            bound of this proximity relation (the paper gates them by ``Near``); ``None`` = only
            the kind-pair distance applies. Compat ignores it (must be ``None``).
    """

    sectors: tuple[Sector, ...]
    gate_relation: str | None = None


class LateralConfig(_Frozen):
    """Names of the lane-order relations (``B toLeftOf A`` when B's lane index is smaller)."""

    left: str = "toLeftOf"
    right: str = "toRightOf"


class LaneConfig(_Frozen):
    """Belonging of actors to lanes and of lanes to the road.

    Attributes:
        relation: Relation of ``actor -> lane`` and ``lane -> road`` edges.
        width: Default rules: lane width used when a frame has no lane layout [config units].
        threshold: Compat: the original's ``LANE_THRESHOLD`` (exclusive, applied to metres).
        straddle: Default rules: an actor whose body crosses its lane's border is also in the
            neighbouring lane; the ego is also in its invading lane during a lane change.
        straddle_max_distance: Default rules: the border test only for actors closer to the ego
            than this [config units] (lane centres are extrapolated straight from the ego).
        max_lanes_each_side: Default rules without a lane layout: lanes inferred at most this
            many lane widths left and right of the ego's lane; actors further out get no lane.
        kinds: Default rules: node kinds that are placed in lanes.
    """

    relation: str = "isIn"
    width: float | None = Field(default=None, gt=0)
    threshold: float | None = Field(default=None, ge=0)
    straddle: bool = False
    straddle_max_distance: float | None = Field(default=None, gt=0)
    max_lanes_each_side: int = Field(default=3, ge=0, le=16)
    kinds: tuple[str, ...] = ()


class TimingBin(_Frozen):
    """One time bin: ``relation`` holds below ``max_s`` seconds."""

    relation: str
    max_s: float = Field(gt=0)


class TimingConfig(_Frozen):
    """Time-to-collision and time-headway relations (default rules; see ``relations/timing.py``).

    Distance bins say how close two road users are; at highway speed that is not what makes a
    situation risky. These relations say how soon they would touch at their current velocities
    (TTC) and how many seconds a follower drives behind its leader in the same lane (headway),
    the surrogate safety measures that risk ratings and collision labels rest on.

    Attributes:
        ttc: TTC bins [s], strictly ascending; the first bin with ``TTC < max_s`` holds.
        headway: Headway bins [s], strictly ascending.
        min_follow_speed_mps: Headway only while the follower drives faster than this [m/s].
        max_opening_speed_mps: ... and the gap does not open faster than this [m/s].
        max_heading_diff_deg: Headway only between road users heading within this angle [deg].
        ttc_model: ``contact``: TTC of every pair is the constant-velocity contact time of the two
            boxes. ``path``: the risk labeller's definitions (``safety/risk.py``): for vehicles
            heading within ``max_heading_diff_deg`` of each other, TTC (bumper gap over closing
            speed) and headway only while one is in the other's path (overlapping laterally, or
            one of them changing into the other's lane), none for a car merely beside; the
            contact time for every other pair (crossing traffic, pedestrians).
    """

    ttc: tuple[TimingBin, ...] = ()
    headway: tuple[TimingBin, ...] = ()
    min_follow_speed_mps: float = Field(default=5.0, ge=0)
    max_opening_speed_mps: float = Field(default=1.0, ge=0)
    max_heading_diff_deg: float = Field(default=45.0, gt=0, le=180)
    ttc_model: Literal["contact", "path"] = "contact"


class PairRule(_Frozen):
    """Relation families extracted between two kinds (or kind groups) up to a distance.

    Default rules: the pair is unordered. Compat: ordered as in the original (the first kind must
    come first in node insertion order: road, ego, lanes, actors).
    """

    kinds: tuple[str, str]
    relations: tuple[Family, ...] = Field(min_length=1)
    max_distance: float = Field(gt=0)


class ExtractionConfig(_Frozen):
    """The full, resolved extraction config (see the module docstring).

    Attributes:
        schema_version: Version of this schema.
        rules: Rule set, ``"default"`` or ``"compat"``.
        units: Unit of every distance in this config, ``"feet"`` or ``"metres"``.
        node_kinds: Node-kind vocabulary; the index is ``FrameGraph.node_kind`` and the one-hot
            position.
        ego_kind, lane_kind, road_kind: Kinds of the ego, lane and road nodes.
        light_kind, sign_kind: Kinds of traffic lights and signs (``None``: not turned into nodes;
            compat never turns them into nodes, as the original).
        actor_kinds: Default rules: node kind of each :class:`ActorKind` value (``None`` drops the
            actors of that kind).
        name_synonyms: Display-name words per node kind. Default rules: a whole-word,
            case-insensitive match overrides ``actor_kinds``. Compat: the original's
            ``<TYPE>_NAMES`` substring rule.
        kind_groups: Default rules: names for sets of kinds, usable in ``pairs``.
        relations: Relation vocabulary; the index is ``FrameGraph.edge_type``.
        relation_colors: Graphviz colour per relation (every relation the rules emit has one).
        proximity: Distance bins, strictly ascending.
        directional: Directional sectors.
        lateral: Lane-order relations.
        lanes: Lane belonging.
        timing: Time-to-collision and headway relations (family ``timing`` in ``pairs``).
        pairs: Which kind pairs get which relation families, up to which distance.
        frames_limit: Keep at most this many frames per clip (the original's subsampling).
    """

    schema_version: Literal[1] = 1
    rules: Literal["default", "compat"]
    units: Literal["feet", "metres"]
    node_kinds: tuple[str, ...] = Field(min_length=1)
    ego_kind: str
    lane_kind: str
    road_kind: str
    light_kind: str | None = None
    sign_kind: str | None = None
    actor_kinds: dict[str, str | None] = Field(default_factory=dict)
    name_synonyms: dict[str, tuple[str, ...]] = Field(default_factory=dict)
    kind_groups: dict[str, tuple[str, ...]] = Field(default_factory=dict)
    relations: tuple[str, ...] = Field(min_length=1)
    relation_colors: dict[str, str] = Field(default_factory=dict)
    proximity: tuple[ProximityBin, ...] = ()
    directional: DirectionalConfig = DirectionalConfig(sectors=())
    lateral: LateralConfig = LateralConfig()
    lanes: LaneConfig = LaneConfig()
    timing: TimingConfig = TimingConfig()
    pairs: tuple[PairRule, ...] = ()
    frames_limit: int | None = Field(default=None, ge=1)

    # ------------------------------------------------------------------ derived values

    @property
    def metres_per_unit(self) -> float:
        """Metres per config distance unit (1 for compat, which never converts)."""
        return 1.0 if self.rules == "compat" else METRES_PER_UNIT[self.units]

    def metres(self, value: float) -> float:
        """A config distance in the metres the rules compare against."""
        return float(value) * self.metres_per_unit

    def relation_index(self, name: str) -> int:
        """Index of relation ``name`` in :attr:`relations`."""
        return self.relations.index(name)

    def kind_index(self, name: str) -> int:
        """Index of node kind ``name`` in :attr:`node_kinds`."""
        return self.node_kinds.index(name)

    def expand_kinds(self, name: str) -> tuple[str, ...]:
        """The node kinds a pair entry names (a kind, or the members of a kind group)."""
        return tuple(self.kind_groups[name]) if name in self.kind_groups else (name,)

    def emitted_relations(self) -> tuple[str, ...]:
        """Every relation the rules can emit."""
        names = [self.lanes.relation, *(b.relation for b in self.proximity)]
        names += [s.relation for s in self.directional.sectors]
        if self.rules == "compat" or any("lateral" in p.relations for p in self.pairs):
            names += [self.lateral.left, self.lateral.right]
        if any("timing" in p.relations for p in self.pairs):
            names += [b.relation for b in (*self.timing.ttc, *self.timing.headway)]
        return tuple(dict.fromkeys(names))

    def to_json(self) -> dict[str, Any]:
        """The full resolved config as a JSON-compatible dict (saved in the store manifest)."""
        return self.model_dump(mode="json")

    @cached_property
    def sha256(self) -> str:
        """SHA-256 of the canonical JSON (sorted keys, no spaces).

        Computed once per config object: the model is frozen, and every clip of a run asks for it.
        """
        text = json.dumps(self.to_json(), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> ExtractionConfig:
        """As ``BaseModel.model_copy``; a copy with changed fields does not keep the cached :attr:`sha256`."""
        copy = super().model_copy(update=update, deep=deep)
        if update:
            copy.__dict__.pop("sha256", None)
        return copy

    # ------------------------------------------------------------------ validation

    @model_validator(mode="after")
    def _check(self) -> ExtractionConfig:
        check_config(self)
        return self


__all__ = [
    "METRES_PER_UNIT",
    "DirectionalConfig",
    "ExtractionConfig",
    "FieldProblem",
    "LaneConfig",
    "LateralConfig",
    "PairRule",
    "ProximityBin",
    "Sector",
    "TimingBin",
    "TimingConfig",
]
