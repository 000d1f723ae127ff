"""Conversions between CARLA's left-handed frame and roadscene2vec's world frame.

CARLA (Unreal Engine) uses a **left-handed** frame: ``x`` forward/east, ``y`` right/south, ``z``
up, metres. Rotations are in degrees; seen from above the yaw grows **clockwise**. The original
recorder stores ``rotation`` as ``[yaw, roll, pitch]`` (yaw first), velocities in m/s,
``velocity_abs`` in km/h and ``ang_velocity`` in deg/s, all truncated toward zero with ``int()``.

roadscene2vec's world frame is right-handed (``x`` east, ``y`` north, ``z`` up, metres; headings
counter-clockwise from ``+x`` in radians). The two frames differ by the mirror ``y -> -y``:

* positions, velocities, accelerations: ``(x, y, z) -> (x, -y, z)``;
* heading: ``heading_rad = -radians(yaw_deg)`` (the mirror turns clockwise into counter-clockwise);
* pitch: unchanged sign, ``pitch_rad = radians(pitch_deg)`` (positive = nose up in both frames);
* roll: ``roll_rad = -radians(roll_deg)`` (a mirror in ``y`` reverses rotations about ``x`` and ``z``);
* angular velocity (a pseudo-vector): ``(wx, wy, wz) -> radians(-wx, wy, -wz)``.

Each map is its own inverse up to the degree/radian scaling, so :func:`world_to_carla` and friends
invert these exactly in real arithmetic (and to within one ulp in floating point; the writer keeps
full-precision copies for exact round trips, see :mod:`.frame_encode`).
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]

#: km/h per m/s (the recorder's ``velocity_abs`` unit).
KMH_PER_MPS = 3.6


def carla_to_world(vector: tuple[float, ...]) -> Vec3:
    """A position, velocity or acceleration from CARLA's frame to the world frame (flip ``y``)."""
    x, y, z = vector
    return (float(x), -float(y), float(z))


def world_to_carla(vector: tuple[float, ...]) -> Vec3:
    """Inverse of :func:`carla_to_world` (the same mirror)."""
    return carla_to_world(vector)


def yaw_deg_to_heading_rad(yaw_deg: float) -> float:
    """CARLA yaw [deg, clockwise from above] to heading [rad, counter-clockwise from +x]."""
    return -math.radians(yaw_deg)


def heading_rad_to_yaw_deg(heading_rad: float) -> float:
    """Heading [rad] to CARLA yaw [deg], wrapped to ``[-180, 180]`` as CARLA reports it."""
    return math.remainder(-math.degrees(heading_rad), 360.0)


def roll_deg_to_rad(roll_deg: float) -> float:
    """CARLA roll [deg] to world roll [rad] (sign reversed by the mirror)."""
    return -math.radians(roll_deg)


def roll_rad_to_deg(roll_rad: float) -> float:
    """World roll [rad] to CARLA roll [deg]."""
    return -math.degrees(roll_rad)


def pitch_deg_to_rad(pitch_deg: float) -> float:
    """CARLA pitch [deg] to world pitch [rad] (nose up positive in both)."""
    return math.radians(pitch_deg)


def pitch_rad_to_deg(pitch_rad: float) -> float:
    """World pitch [rad] to CARLA pitch [deg]."""
    return math.degrees(pitch_rad)


def angular_velocity_to_world(omega_degps: tuple[float, ...]) -> Vec3:
    """CARLA angular velocity [deg/s] to world angular velocity [rad/s]."""
    wx, wy, wz = omega_degps
    return (-math.radians(wx), math.radians(wy), -math.radians(wz))


def angular_velocity_to_carla(omega_radps: tuple[float, ...]) -> Vec3:
    """World angular velocity [rad/s] to CARLA angular velocity [deg/s]."""
    wx, wy, wz = omega_radps
    return (-math.degrees(wx), math.degrees(wy), -math.degrees(wz))


def truncate(values: tuple[float, ...]) -> list[int]:
    """Truncate toward zero like the original recorder's ``int()``.

    Values are first rounded to 9 decimals so that conversion noise does not push an exact
    integer below itself (``degrees(radians(30))`` is ``29.999999999999996``, which would
    truncate to 29).
    """
    return [int(round(v, 9)) for v in values]
