"""The sparse pair sweep gives exactly the dense gate's pairs, values and edges, whatever the budget."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import GraphExtractor
from roadscene2vec.extract.relations.pairs import dense_close_pairs, sparse_close_pairs
from roadscene2vec.types import Actor, ActorKind, Frame

from .scenes import carla_frames, random_frames

SETTINGS = settings(max_examples=60, deadline=None)
BUDGETS = st.sampled_from([1, 2, 3, 7, 64, 10**9])
HUGE = 10**12  # every frame's pairs fit: the dense path only


def dense_frame(x, y, kind, valid, gate2, num_kinds):
    M = x.shape[0]
    ii, jj = np.triu_indices(M, 1)
    _, *out = dense_close_pairs(x[None], y[None], kind[None], valid[None], gate2, num_kinds, (ii, jj))
    return out


def assert_same(sparse, dense):
    for a, b, name in zip(sparse, dense, ("i", "j", "dx", "dy", "d2", "code"), strict=True):
        assert a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)


@st.composite
def pair_scenes(draw):
    """Slots on a lattice of pitch ``reach`` (so many pairs sit exactly at the gate) plus jitter.

    Returns ``(x, y, kind, valid, gate2, num_kinds)`` as the rules see them (float32 positions).
    """
    num_kinds = draw(st.integers(1, 3))
    reach = draw(st.sampled_from([1.0, 2.5, 7.62, 0.3048 * 25]))
    gates = draw(st.lists(st.one_of(st.just(reach), st.floats(0.1, reach), st.just(-1.0)),
                          min_size=num_kinds * num_kinds, max_size=num_kinds * num_kinds))
    table = np.asarray(gates, dtype=np.float64).reshape(num_kinds, num_kinds)
    table = np.maximum(table, table.T)  # symmetric, as the default rules build it
    gate2 = np.where(table > 0, table * table, -1.0).astype(np.float32).ravel()
    M = draw(st.integers(0, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    cells = rng.integers(-3, 4, size=(M, 2)).astype(np.float64) * reach
    jitter = np.where(rng.random((M, 2)) < 0.5, 0.0, rng.normal(0.0, reach / 3, (M, 2)))
    xy = (cells + jitter).astype(np.float32)
    if M and draw(st.booleans()):
        xy[rng.random(M) < 0.3, 1] = xy[0, 1]  # a row of slots level with slot 0: ties in the sort
    kind = rng.integers(0, num_kinds, M).astype(np.int64)
    valid = rng.random(M) < 0.85
    if M and draw(st.booleans()):
        valid[rng.integers(0, M)] = True
        xy[rng.integers(0, M), rng.integers(0, 2)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    return xy[:, 0].copy(), xy[:, 1].copy(), kind, valid, gate2, num_kinds


@SETTINGS
@given(scene=pair_scenes(), budget=BUDGETS)
def test_sparse_sweep_equals_dense_gate(scene, budget):
    assert_same(sparse_close_pairs(*scene, budget), dense_frame(*scene))


@pytest.mark.parametrize("budget", [1, 5, 10**6])
def test_pairs_exactly_at_the_gate_and_one_ulp_inside(budget):
    # Along x and along y: d2 == gate2 exactly is out (d2 < gate2), one float32 step below is in.
    reach = np.float32(7.62)
    gate2 = np.asarray([reach * reach], dtype=np.float32)
    inside = np.nextafter(reach, np.float32(0))
    x = np.asarray([0, reach, 0, 0, -inside, 3 * reach], dtype=np.float32)
    y = np.asarray([0, 0, reach, -inside, 0, 3 * reach], dtype=np.float32)
    kind, valid = np.zeros(6, np.int64), np.ones(6, bool)
    sparse = sparse_close_pairs(x, y, kind, valid, gate2, 1, budget)
    assert_same(sparse, dense_frame(x, y, kind, valid, gate2, 1))
    close = set(zip(sparse[0].tolist(), sparse[1].tolist(), strict=True))
    assert (0, 3) in close and (0, 4) in close
    assert (0, 1) not in close and (0, 2) not in close


def test_no_gate_no_pairs():
    x = y = np.zeros(5, dtype=np.float32)
    out = sparse_close_pairs(x, y, np.zeros(5, np.int64), np.ones(5, bool), np.asarray([-1.0], np.float32), 1, 3)
    assert all(a.size == 0 for a in out)


def assert_same_graphs(a, b):
    assert a.node_ids == b.node_ids
    for name in ("frame_index", "node_ptr", "node_kind", "edge_ptr", "edge_index", "edge_type"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name, column in a.node_values.items():
        np.testing.assert_array_equal(column, b.node_values[name], err_msg=name)


@settings(max_examples=30, deadline=None)
@given(frames=st.lists(random_frames(max_actors=14), min_size=1, max_size=4), budget=BUDGETS)
def test_extractor_edges_do_not_depend_on_the_pair_budget(frames, budget, default_config):
    frames = [Frame(k, 0.1 * k, f.ego, f.actors, f.lights, f.signs, f.lanes, f.ego_orig_lane_index,
                    f.ego_invading_lane) for k, f in enumerate(frames)]  # fmt: skip
    dense = GraphExtractor(default_config, pair_budget=HUGE).extract_frames(frames)
    assert_same_graphs(GraphExtractor(default_config, pair_budget=budget).extract_frames(frames), dense)


def crowded_frame(index: int, actors: int, spacing_m: float) -> Frame:
    """A grid of cars, 40 lanes wide, at ``spacing_m`` along the road (many pairs at the gate)."""
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0, (20.0, 0.0, 0.0), lane_index=0)
    cars = tuple(Actor(f"car_{i}", ActorKind.CAR, (spacing_m * (i // 40) - 60.0, 3.5 * (i % 40) - 68.25, 0.0),
                       0.1 * (i % 7), (19.0 + i % 3, 0.0, 0.0), lane_index=i % 40) for i in range(actors))  # fmt: skip
    return Frame(index, 0.1 * index, ego, cars)


@pytest.mark.parametrize("spacing_m", [7.62, 4.0, 0.3048 * 16])
def test_crowded_frames_swept_sparsely_give_the_dense_graphs(spacing_m, default_config):
    frames = [crowded_frame(k, 600, spacing_m) for k in range(2)]
    dense = GraphExtractor(default_config, pair_budget=HUGE).extract_frames(frames)
    assert dense.edge_type.size > 0
    for budget in (1000, 600 * 601 // 2 - 1):  # below one frame's pairs: the sweep
        assert_same_graphs(GraphExtractor(default_config, pair_budget=budget).extract_frames(frames), dense)


@pytest.mark.parametrize("budget", [0, -3, 2.5, True, "10"])
def test_pair_budget_is_checked(budget, default_config):
    with pytest.raises(ConfigError, match="pair_budget"):
        GraphExtractor(default_config, pair_budget=budget)


def test_reach_window_is_wide_enough_far_from_the_ego():
    # Float64 round-off of ``coordinate + reach`` must not drop a pair at the gate 1e7 m away.
    reach = np.float32(7.5)
    gate2 = np.asarray([reach * reach], dtype=np.float32)
    base = np.float32(1e7)
    x = np.asarray([base, base + np.float32(7.0), base + np.float32(8.0)], dtype=np.float32)
    y = np.zeros(3, dtype=np.float32)
    kind, valid = np.zeros(3, np.int64), np.ones(3, bool)
    assert math.isfinite(float(x.max()))
    assert_same(sparse_close_pairs(x, y, kind, valid, gate2, 1, 1), dense_frame(x, y, kind, valid, gate2, 1))


@pytest.mark.parametrize("M", [*range(0, 12), 57, 1000])
def test_triangle_rows_invert_the_row_major_pair_index(M):
    from roadscene2vec.extract.compat import _triangle_rows

    ii, jj = np.triu_indices(M, 1)
    i, j = _triangle_rows(M, np.arange(ii.size))
    np.testing.assert_array_equal(i, ii)
    np.testing.assert_array_equal(j, jj)


@pytest.fixture(scope="module")
def compat_all_pairs_config(tmp_path_factory):
    """Compat rules relating every vehicle pair within 25 m, not only the ego's (memory grows with M^2)."""
    from roadscene2vec.extract import load_extraction_config

    path = tmp_path_factory.mktemp("cfg") / "compat_all.yaml"
    path.write_text("rules: compat\npairs:\n"
                    "  - {kinds: [ego_car, car], relations: [proximity, directional], max_distance: 25}\n"
                    "  - {kinds: [car, car], relations: [proximity, directional], max_distance: 12}\n"
                    "  - {kinds: [car, road], relations: [proximity, directional], max_distance: 25}\n")
    return load_extraction_config(path)


@settings(max_examples=30, deadline=None)
@given(frames=st.lists(carla_frames(max_actors=9), min_size=1, max_size=3), budget=BUDGETS)
def test_compat_edges_do_not_depend_on_the_pair_budget(frames, budget, compat_config):
    from roadscene2vec.errors import SceneGraphError

    frames = [Frame(k, 0.1 * k, f.ego, f.actors, f.lights, f.signs, f.lanes, f.ego_orig_lane_index,
                    f.ego_invading_lane) for k, f in enumerate(frames)]  # fmt: skip
    try:
        dense = GraphExtractor(compat_config, pair_budget=HUGE).extract_frames(frames)
    except SceneGraphError as exc:
        with pytest.raises(SceneGraphError) as info:
            GraphExtractor(compat_config, pair_budget=budget).extract_frames(frames)
        assert str(info.value) == str(exc)
        return
    assert_same_graphs(GraphExtractor(compat_config, pair_budget=budget).extract_frames(frames), dense)


@pytest.mark.parametrize("spacing_m", [12.0, 6.0])
def test_compat_crowded_frames_in_pair_blocks_give_the_dense_graphs(spacing_m, compat_all_pairs_config):
    frames = [crowded_frame(k, 300, spacing_m) for k in range(2)]
    dense = GraphExtractor(compat_all_pairs_config, pair_budget=HUGE).extract_frames(frames)
    assert dense.edge_type.size > 1000
    for budget in (997, 300 * 301 // 2 - 1, 2 * 300 * 301 // 2):
        assert_same_graphs(GraphExtractor(compat_all_pairs_config, pair_budget=budget).extract_frames(frames), dense)
