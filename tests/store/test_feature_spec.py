"""FeatureSpec: column layout, known values, JSON round trip, compatibility report."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import ConfigError, SceneGraphError, SchemaVersionError
from roadscene2vec.store import DEFAULT_KINEMATICS, FeatureSpec, KinematicFeature
from roadscene2vec.types.graph import NODE_COLUMNS

KINDS = ("ego", "car", "lane", "road")


def test_one_hot_known_answer():
    x = FeatureSpec.one_hot(KINDS).build(np.array([0, 3, 1, 1]), {})
    assert x.dtype == np.float32 and x.tolist() == [[1, 0, 0, 0], [0, 0, 0, 1], [0, 1, 0, 0], [0, 1, 0, 0]]


def test_kinematics_known_answer():
    spec = FeatureSpec.with_kinematics(KINDS)
    assert spec.num_features == 4 + 7
    assert spec.columns[4:] == (
        "x_ego_m/50", "y_ego_m/10", "vx_ego_mps/10", "vy_ego_mps/5",
        "sin(heading_ego_rad)", "cos(heading_ego_rad)", "distance_m/50",
    )  # fmt: skip
    values = {c: np.array([0.0, np.nan], np.float32) for c in NODE_COLUMNS}
    values["x_ego_m"] = np.array([25.0, np.nan], np.float32)
    values["heading_ego_rad"] = np.array([math.pi / 2, np.nan], np.float32)
    x = spec.build(np.array([1, 2]), values)
    assert x[0, :4].tolist() == [0, 1, 0, 0]
    assert x[0, 4] == pytest.approx(0.5) and x[0, 8] == pytest.approx(1.0) and x[0, 9] == pytest.approx(0.0, abs=1e-6)
    assert x[1, 4:].tolist() == [0.0] * 7  # a lane has no kinematics: NaN -> missing_value


def test_unknown_kind_is_an_error_not_a_zero_row():
    with pytest.raises(SceneGraphError, match="kind index 4 outside"):
        FeatureSpec.one_hot(KINDS).build(np.array([0, 4]), {})


def test_json_round_trip_and_version():
    spec = FeatureSpec.with_kinematics(KINDS)
    text = json.dumps(spec.to_json())
    back = FeatureSpec.from_json(json.loads(text))
    assert back == spec and back.sha256 == spec.sha256
    with pytest.raises(SchemaVersionError):
        FeatureSpec.from_json({**spec.to_json(), "version": 2})


def test_compatible_with_lists_differences():
    a = FeatureSpec.with_kinematics(KINDS)
    assert a.compatible_with(FeatureSpec.with_kinematics(KINDS)) == []
    problems = FeatureSpec.one_hot(("ego", "lane", "car", "road")).compatible_with(a)
    assert len(problems) == 2 and problems[0].startswith("node_kinds: expected ['ego', 'lane', 'car', 'road']")
    other = FeatureSpec(KINDS, (*DEFAULT_KINEMATICS[:-1], KinematicFeature("distance_m", "ft", 50.0)))
    assert a.compatible_with(other) == [
        "kinematic column distance_m/50: expected {'column': 'distance_m', 'unit': 'm', 'scale': 50.0, "
        "'transform': 'linear'}, found {'column': 'distance_m', 'unit': 'ft', 'scale': 50.0, 'transform': 'linear'}"
    ]


def test_invalid_specs():
    with pytest.raises(ConfigError, match="duplicate"):
        FeatureSpec(("car", "car"))
    with pytest.raises(ConfigError, match="speed"):
        KinematicFeature("speed", "m/s")
    with pytest.raises(ConfigError, match="positive"):
        KinematicFeature("x_ego_m", "m", 0.0)


@given(st.lists(st.integers(0, 3), max_size=30))
def test_one_hot_rows_sum_to_one(kinds):
    x = FeatureSpec.with_kinematics(KINDS).build(np.array(kinds, dtype=np.int64), {c: np.full(len(kinds), np.nan) for c in NODE_COLUMNS})
    assert x.shape == (len(kinds), 11)
    assert np.array_equal(x[:, :4].sum(axis=1), np.ones(len(kinds)))
    assert np.array_equal(x[:, :4].argmax(axis=1), np.array(kinds, dtype=np.int64))
