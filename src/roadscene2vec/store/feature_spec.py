"""Declared node features: which columns a model sees, in which order, with which units.

The original built its one-hot columns from a Python ``set`` (column order changed between
processes, §8.1.7) and silently zeroed unknown kinds. Here the column order is the extraction
config's node vocabulary, saved in the store's manifest and beside every checkpoint, and a kind
outside the vocabulary is an error.

Feature layout of ``build`` (``F = len(node_kinds) + len(kinematics)``)::

    [one-hot of node kind (node_kinds order) | kinematic columns (kinematics order)]

A kinematic column is ``value / scale`` (``"linear"``) or ``sin(value)`` / ``cos(value)``;
NaN (quantities a node does not have, e.g. a lane's velocity) becomes ``missing_value``.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from roadscene2vec.errors import ConfigError, SceneGraphError, SchemaVersionError
from roadscene2vec.types.graph import NODE_COLUMNS

#: Version of the JSON written by :meth:`FeatureSpec.to_json`.
FEATURE_SPEC_VERSION = 1

TRANSFORMS = ("linear", "sin", "cos")


@dataclass(frozen=True, slots=True)
class KinematicFeature:
    """One kinematic feature column.

    Attributes:
        column: Source column, one of ``types.graph.NODE_COLUMNS`` (``"x_ego_m"``).
        unit: Unit of the source column (``"m"``, ``"m/s"``, ``"rad"``).
        scale: Normalisation: the feature is ``value / scale`` (linear transform only) [unit].
        transform: ``"linear"``, ``"sin"`` or ``"cos"`` (for angles).
    """

    column: str
    unit: str
    scale: float = 1.0
    transform: str = "linear"

    def __post_init__(self) -> None:
        if self.column not in NODE_COLUMNS:
            raise ConfigError(f"KinematicFeature.column: expected one of {NODE_COLUMNS}, found {self.column!r}")
        if self.transform not in TRANSFORMS:
            raise ConfigError(f"KinematicFeature.transform: expected one of {TRANSFORMS}, found {self.transform!r}")
        scale = float(self.scale)
        if not math.isfinite(scale) or scale <= 0:
            raise ConfigError(f"KinematicFeature.scale ({self.column}): expected a positive number, found {self.scale!r}")
        object.__setattr__(self, "scale", scale)

    @property
    def name(self) -> str:
        """Column name (``"x_ego_m/50"``, ``"sin(heading_ego_rad)"``)."""
        if self.transform == "linear":
            return f"{self.column}/{self.scale:g}"
        return f"{self.transform}({self.column})"

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Transformed float32 values (NaN kept)."""
        values = np.asarray(values, dtype=np.float32)
        if self.transform == "sin":
            return np.sin(values)
        if self.transform == "cos":
            return np.cos(values)
        return values / np.float32(self.scale)

    def to_json(self) -> dict[str, Any]:
        """JSON object."""
        return {"column": self.column, "unit": self.unit, "scale": self.scale, "transform": self.transform}


#: Kinematics relative to the ego, scaled to roughly [-1, 1] on highways.
DEFAULT_KINEMATICS: tuple[KinematicFeature, ...] = (
    KinematicFeature("x_ego_m", "m", 50.0),
    KinematicFeature("y_ego_m", "m", 10.0),
    KinematicFeature("vx_ego_mps", "m/s", 10.0),
    KinematicFeature("vy_ego_mps", "m/s", 5.0),
    KinematicFeature("heading_ego_rad", "rad", 1.0, "sin"),
    KinematicFeature("heading_ego_rad", "rad", 1.0, "cos"),
    KinematicFeature("distance_m", "m", 50.0),
)


@dataclass(frozen=True, slots=True)
class FeatureSpec:
    """Node feature columns: one-hot kind, then optional kinematic columns.

    Attributes:
        node_kinds: Node vocabulary, in one-hot order (from the extraction config).
        kinematics: Kinematic columns appended after the one-hot block.
        missing_value: Value that replaces NaN in kinematic columns.
    """

    node_kinds: tuple[str, ...]
    kinematics: tuple[KinematicFeature, ...] = field(default=())
    missing_value: float = 0.0

    def __post_init__(self) -> None:
        kinds = tuple(self.node_kinds)
        if not kinds or not all(isinstance(k, str) and k for k in kinds):
            raise ConfigError(f"FeatureSpec.node_kinds: expected non-empty strings, found {kinds!r}")
        if len(set(kinds)) != len(kinds):
            raise ConfigError(f"FeatureSpec.node_kinds: duplicate kinds in {kinds!r}")
        object.__setattr__(self, "node_kinds", kinds)
        kin = tuple(self.kinematics)
        if not all(isinstance(k, KinematicFeature) for k in kin):
            raise ConfigError("FeatureSpec.kinematics: expected KinematicFeature items")
        names = [k.name for k in kin]
        if len(set(names)) != len(names):
            raise ConfigError(f"FeatureSpec.kinematics: duplicate columns in {names}")
        object.__setattr__(self, "kinematics", kin)
        if not math.isfinite(float(self.missing_value)):
            raise ConfigError(f"FeatureSpec.missing_value: expected a finite number, found {self.missing_value!r}")
        object.__setattr__(self, "missing_value", float(self.missing_value))

    @staticmethod
    def one_hot(node_kinds: tuple[str, ...] | list[str]) -> FeatureSpec:
        """The original's features: a one-hot of the node kind only."""
        return FeatureSpec(tuple(node_kinds))

    @staticmethod
    def with_kinematics(
        node_kinds: tuple[str, ...] | list[str], kinematics: tuple[KinematicFeature, ...] = DEFAULT_KINEMATICS
    ) -> FeatureSpec:
        """One-hot kind plus kinematics relative to the ego (:data:`DEFAULT_KINEMATICS`)."""
        return FeatureSpec(tuple(node_kinds), tuple(kinematics))

    @property
    def columns(self) -> tuple[str, ...]:
        """Feature column names, ``F`` of them (``"kind=car"``, ..., ``"x_ego_m/50"``)."""
        return tuple(f"kind={k}" for k in self.node_kinds) + tuple(k.name for k in self.kinematics)

    @property
    def num_features(self) -> int:
        """Feature dimension ``F``."""
        return len(self.node_kinds) + len(self.kinematics)

    def build(self, node_kind: np.ndarray, node_values: Mapping[str, np.ndarray]) -> np.ndarray:
        """Feature matrix of ``N`` nodes.

        Args:
            node_kind: Kind index per node, int ``[N]``.
            node_values: Named float columns ``[N]`` (needs the columns of ``kinematics``).

        Returns:
            float32 ``[N, F]``.

        Raises:
            SceneGraphError: A kind index outside ``0..len(node_kinds)-1``, or a missing column.
        """
        kind = np.asarray(node_kind, dtype=np.int64).reshape(-1)
        n, k = kind.shape[0], len(self.node_kinds)
        if n and (kind.min() < 0 or kind.max() >= k):
            bad = int(kind[(kind < 0) | (kind >= k)][0])
            raise SceneGraphError(
                f"node kind index {bad} outside the feature spec's vocabulary of {k} kinds {self.node_kinds}; "
                "the store and the feature spec come from different extraction configs"
            )
        out = np.zeros((n, self.num_features), dtype=np.float32)
        out[np.arange(n), kind] = 1.0
        for j, feature in enumerate(self.kinematics, start=k):
            if feature.column not in node_values:
                raise SceneGraphError(f"node column {feature.column!r} missing (needed by feature {feature.name})")
            column = feature.apply(node_values[feature.column])
            out[:, j] = np.where(np.isnan(column), np.float32(self.missing_value), column)
        return out

    def to_json(self) -> dict[str, Any]:
        """JSON object (saved in the manifest and beside checkpoints)."""
        return {
            "version": FEATURE_SPEC_VERSION,
            "node_kinds": list(self.node_kinds),
            "kinematics": [k.to_json() for k in self.kinematics],
            "missing_value": self.missing_value,
            "columns": list(self.columns),
        }

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> FeatureSpec:
        """Inverse of :meth:`to_json`.

        Raises:
            SchemaVersionError: ``version`` is not :data:`FEATURE_SPEC_VERSION`.
            ConfigError: A field is missing or invalid.
        """
        version = data.get("version")
        if version != FEATURE_SPEC_VERSION:
            raise SchemaVersionError(
                f"feature spec version {version!r}, this release reads version {FEATURE_SPEC_VERSION}; "
                "re-extract the store or retrain with this release"
            )
        try:
            kinematics = tuple(KinematicFeature(**k) for k in data.get("kinematics", []))
            return FeatureSpec(tuple(data["node_kinds"]), kinematics, float(data.get("missing_value", 0.0)))
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"feature spec: missing or invalid field ({exc}); found keys {sorted(data)}") from exc

    @property
    def sha256(self) -> str:
        """Content hash of :meth:`to_json` (canonical JSON)."""
        text = json.dumps(self.to_json(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def compatible_with(self, other: FeatureSpec) -> list[str]:
        """Differences that make features built by ``other`` unusable for a model built on ``self``.

        Returns:
            One line per difference; empty when the two build identical columns.
        """
        problems = []
        if self.node_kinds != other.node_kinds:
            problems.append(f"node_kinds: expected {list(self.node_kinds)}, found {list(other.node_kinds)}")
        mine, theirs = [k.name for k in self.kinematics], [k.name for k in other.kinematics]
        if mine != theirs:
            problems.append(f"kinematic columns: expected {mine}, found {theirs}")
        else:
            for a, b in zip(self.kinematics, other.kinematics, strict=True):
                if a != b:
                    problems.append(f"kinematic column {a.name}: expected {a.to_json()}, found {b.to_json()}")
        if self.missing_value != other.missing_value:
            problems.append(f"missing_value: expected {self.missing_value}, found {other.missing_value}")
        return problems
