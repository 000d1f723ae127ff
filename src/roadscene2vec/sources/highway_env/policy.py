"""The ego's driving rules, as plain functions of gaps and speeds (no highway-env needed).

The ego of a highway-env clip tracks a cruise speed with highway-env's speed controller and
changes lane through meta-actions; on top of that an Intelligent Driver Model (IDM) "guard"
limits its acceleration behind the vehicle ahead. Safe clips use a cautious guard and accept a
lane change only into a gap that neither the ego nor the new follower must brake hard for
(MOBIL's safety criterion); risky clips use a short time gap and weak brakes and change lane
blindly, so collisions happen by themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class IdmParams:
    """Intelligent Driver Model parameters.

    Attributes:
        time_gap_s: Desired time headway ``T`` [s].
        min_gap_m: Jam distance ``s0``, bumper to bumper [m].
        max_accel_mps2: Maximum acceleration ``a`` [m/s²].
        comfort_brake_mps2: Comfortable deceleration ``b`` [m/s²] (positive).
        max_brake_mps2: Strongest deceleration the driver applies [m/s²] (positive).
        delta: Free-road exponent.
        attention_m: Leaders farther than this are not noticed (a distracted driver reacts
            late); ``None`` notices every leader.
    """

    time_gap_s: float = 1.5
    min_gap_m: float = 2.0
    max_accel_mps2: float = 3.0
    comfort_brake_mps2: float = 5.0
    max_brake_mps2: float = 8.0
    delta: float = 4.0
    attention_m: float | None = None


def idm_acceleration(
    speed_mps: float,
    desired_speed_mps: float,
    gap_m: float | None,
    closing_speed_mps: float = 0.0,
    params: IdmParams = IdmParams(),
) -> float:
    """IDM acceleration [m/s²], clipped to ``[-max_brake, max_accel]``.

    ``a = a_max (1 - (v / v0)^delta - (s* / s)^2)`` with
    ``s* = s0 + v T + v dv / (2 sqrt(a_max b))``.

    Args:
        speed_mps: Own speed ``v`` [m/s].
        desired_speed_mps: Desired speed ``v0`` [m/s] (> 0).
        gap_m: Bumper-to-bumper gap ``s`` to the leader [m]; ``None`` when there is none (or
            when it is beyond ``params.attention_m``, the leader is ignored).
        closing_speed_mps: ``dv`` = own speed minus leader speed [m/s] (positive = approaching).
        params: Model parameters.
    """
    p = params
    v = max(float(speed_mps), 0.0)
    free = 1.0 - (v / max(float(desired_speed_mps), 1e-6)) ** p.delta
    interaction = 0.0
    if gap_m is not None and (p.attention_m is None or gap_m <= p.attention_m):
        if gap_m <= 0.0:
            return -p.max_brake_mps2
        s_star = p.min_gap_m + max(
            0.0,
            v * p.time_gap_s
            + v * closing_speed_mps / (2.0 * math.sqrt(p.max_accel_mps2 * p.comfort_brake_mps2)),
        )
        interaction = (s_star / gap_m) ** 2
    accel = p.max_accel_mps2 * (free - interaction)
    return min(max(accel, -p.max_brake_mps2), p.max_accel_mps2)


def lane_change_is_safe(
    speed_mps: float,
    desired_speed_mps: float,
    front: tuple[float, float] | None,
    rear: tuple[float, float, float] | None,
    *,
    params: IdmParams = IdmParams(),
    safe_brake_mps2: float = 4.0,
) -> bool:
    """MOBIL's safety criterion for moving into a neighbouring lane.

    Args:
        speed_mps: Ego speed [m/s].
        desired_speed_mps: Ego desired speed [m/s].
        front: ``(gap_m, leader_speed_mps)`` of the new leader, or ``None``.
        rear: ``(gap_m, follower_speed_mps, follower_desired_speed_mps)`` of the new follower, or
            ``None``.
        params: IDM parameters used for both the ego and the new follower.
        safe_brake_mps2: Neither may need to brake harder than this [m/s²].
    """
    if front is not None:
        gap, leader_speed = front
        if (
            idm_acceleration(speed_mps, desired_speed_mps, gap, speed_mps - leader_speed, params)
            < -safe_brake_mps2
        ):
            return False
    if rear is not None:
        gap, follower_speed, follower_desired = rear
        if (
            idm_acceleration(follower_speed, follower_desired, gap, follower_speed - speed_mps, params)
            < -safe_brake_mps2
        ):
            return False
    return True
