"""CARLA 0.9.16 lane-change recorder (optional extra ``carla``); see :mod:`.recorder`.

The conversion of CARLA state to frames works on plain objects and needs no ``carla`` import;
:func:`.client.connect` and :class:`.recorder.CarlaRecorder` import it lazily.
"""

from roadscene2vec.sources.carla.client import Connection, connect
from roadscene2vec.sources.carla.convert import build_frame, signals_from_light_state
from roadscene2vec.sources.carla.recorder import CarlaRecorder
from roadscene2vec.sources.carla.settings import CameraSettings, RecorderSettings, TrafficSettings

__all__ = [
    "CameraSettings",
    "CarlaRecorder",
    "Connection",
    "RecorderSettings",
    "TrafficSettings",
    "build_frame",
    "connect",
    "signals_from_light_state",
]
