"""The ego's IDM guard and gap acceptance: closed-form values."""

from __future__ import annotations

import pytest

from roadscene2vec.sources.highway_env.policy import IdmParams, idm_acceleration, lane_change_is_safe


def test_free_road_at_desired_speed_is_zero_and_at_rest_is_max():
    assert idm_acceleration(30.0, 30.0, None) == pytest.approx(0.0)
    assert idm_acceleration(0.0, 30.0, None) == pytest.approx(3.0)


def test_following_at_the_desired_gap():
    # v = 20, v0 = 40, dv = 0, T = 1.5 s, s0 = 2 m: s* = 32 m; at s = 32 m a = 3 (1 - 1/16 - 1).
    assert idm_acceleration(20.0, 40.0, 32.0, 0.0) == pytest.approx(-3.0 / 16.0)


def test_braking_is_clipped_and_contact_is_full_brake():
    params = IdmParams(max_brake_mps2=4.0)
    assert idm_acceleration(30.0, 30.0, 1.0, 10.0, params) == -4.0
    assert idm_acceleration(30.0, 30.0, 0.0, 0.0, params) == -4.0


def test_inattentive_driver_ignores_a_far_leader():
    params = IdmParams(attention_m=20.0)
    assert idm_acceleration(30.0, 30.0, 25.0, 10.0, params) == pytest.approx(0.0)
    assert idm_acceleration(30.0, 30.0, 15.0, 10.0, params) < -1.0


def test_gap_acceptance():
    assert lane_change_is_safe(25.0, 25.0, None, None)
    assert lane_change_is_safe(25.0, 25.0, (60.0, 25.0), (60.0, 25.0, 25.0))
    assert not lane_change_is_safe(25.0, 25.0, (3.0, 20.0), None)  # leader too close
    assert not lane_change_is_safe(25.0, 25.0, None, (3.0, 30.0, 30.0))  # follower would brake hard
