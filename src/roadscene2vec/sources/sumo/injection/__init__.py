"""Unsafe behaviour injected through libsumo, at graded severity.

SUMO's drivers never crash on their own, so risk is injected by switching off safety checks
(``setSpeedMode``/``setLaneChangeMode``) and commanding speeds and lane changes. The scenario
places key vehicles around the ego in every clip (a leader, a neighbour, a follower in the lane
the ego may change into); an injection *stages* its key vehicle from the start of the warm-up
(steers it, by speed commands with safety checks still on, to a severity-dependent position
relative to the ego), then *triggers* the unsafe act at a random time in the clip (waiting up
to 3 s longer if the key vehicle is not in place yet):

==================  ==================================  ==================================  ======================================
kind                severity 1 (mild)                   severity 2 (near miss)              severity 3 (collision level)
==================  ==================================  ==================================  ======================================
hard_brake          leader 1.5 s ahead brakes 4.5 m/s²  leader 1.6 s ahead brakes 7 m/s²    leader brakes 8 m/s² to a stop, the
                    to 45% of its speed                 to 20%, the ego reacts 1.2 s late   ego does not react
cut_in              neighbour cuts in 0.9 s ahead,      cuts in 0.45 s ahead, 5 m/s slower, neighbour alongside swerves into the
                    2 m/s slower                        then brakes 4 m/s² to 60%           ego, neither driver looks
unsafe_lane_change  ego changes 0.9 s ahead of a        ego changes 0.35 s ahead of a       ego changes into the vehicle alongside
                    follower 2 m/s faster               follower 6 m/s faster
speeding            ego 25% over the limit              ego 40% over, tailgating (tau 0.4)  ego 60% over, blind, onto a leader
                                                                                            slowed to 60%
red_light           ego runs a red light; cross         a cross vehicle is timed to pass    a cross vehicle that ignores its light
                    traffic behaves normally            right behind the ego (it may brake) is timed to meet the ego
==================  ==================================  ==================================  ======================================

Severity 0 injects nothing. Whether a collision really happened is never assumed: labels come
from SUMO's collision reports only; the injection's record says what was attempted and on whom.
"""


from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.sources.sumo.injection.base import KINDS, LC_MODE_EGO, TRIGGER_WINDOWS, Injection
from roadscene2vec.sources.sumo.injection.cut_in import CutIn
from roadscene2vec.sources.sumo.injection.hard_brake import HardBrake
from roadscene2vec.sources.sumo.injection.red_light import RedLight
from roadscene2vec.sources.sumo.injection.speeding import Speeding
from roadscene2vec.sources.sumo.injection.unsafe_lane_change import UnsafeLaneChange

__all__ = [
    "KINDS",
    "LC_MODE_EGO",
    "TRIGGER_WINDOWS",
    "CutIn",
    "HardBrake",
    "Injection",
    "RedLight",
    "Speeding",
    "UnsafeLaneChange",
    "make_injection",
]

#: Injection class of every kind (the keys are :data:`KINDS`).
INJECTIONS: dict[str, type[Injection]] = {
    "hard_brake": HardBrake,
    "cut_in": CutIn,
    "unsafe_lane_change": UnsafeLaneChange,
    "speeding": Speeding,
    "red_light": RedLight,
}


def make_injection(kind: str, severity: int, trigger_s: float, options: Mapping[str, Any] | None = None) -> Injection:
    """Build an injection by kind name.

    Raises:
        ConfigError: Unknown kind or severity outside 1..3.
    """
    if kind not in INJECTIONS:
        raise ConfigError(f"injection: expected one of {', '.join(KINDS)}, found {kind!r}")
    if isinstance(severity, bool) or not isinstance(severity, int) or not 1 <= severity <= 3:
        raise ConfigError(f"severity: expected an integer 1..3 for an injection, found {severity!r}")
    injection = INJECTIONS[kind](severity=severity, trigger_s=float(trigger_s))
    injection.configure(dict(options or {}))
    return injection
