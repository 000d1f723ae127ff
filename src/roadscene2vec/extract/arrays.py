"""`FrameBatch`: many frames as padded structure-of-arrays, the extractor's input.

Each frame holds ``M`` entity slots: slot 0 is the ego, then the actors that become nodes (in the
frame's order), then traffic lights and signs (default rules only). Slots are packed: the valid
slots of a frame are ``0 .. num_entities - 1``. Positions, velocities and headings are in the
ego frame (``x`` along the ego heading, ``y`` to its left; metres, m/s, radians) as float32.
Compat additionally keeps float64 copies in the original's CARLA frame (see :mod:`.compat`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from roadscene2vec.extract.actor_types import ActorTyper
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.types import Frame


@dataclass(frozen=True, slots=True, eq=False)
class CarlaArrays:
    """The original's coordinates, for compat: CARLA's left-handed frame, degrees, float64.

    Values within 1e-9 of an integer are snapped to it, undoing the round-off of our unit
    conversion (the original's data are integers).

    Attributes:
        xyz_m: ``[F, M, 3]`` positions, ``y_carla = -y``.
        yaw_cos, yaw_sin: ``[F, M]`` cos/sin of ``radians(yaw_deg)``, ``yaw_deg = -degrees(heading)``.
        yaw_term_deg: ``[F, M]`` ``degrees(atan2(yaw_sin, yaw_cos))``, the original's heading angle.
    """

    xyz_m: np.ndarray
    yaw_cos: np.ndarray
    yaw_sin: np.ndarray
    yaw_term_deg: np.ndarray


@dataclass(frozen=True, slots=True, eq=False)
class FrameBatch:
    """Padded arrays of ``F`` frames with ``M`` entity slots and ``L`` lane-layout slots.

    Attributes:
        config_sha256: Hash of the config the kinds and ids were made with.
        rules: Rule set of that config.
        clip_id: Clip the frames come from, if known (for messages).
        frame_index: int64 ``[F]`` source frame numbers.
        num_entities: int64 ``[F]`` valid slots per frame.
        valid: bool ``[F, M]``.
        kind: int64 ``[F, M]`` node-kind index (-1 in padding).
        xy_ego_m: float32 ``[F, M, 2]`` position in the ego frame [m].
        heading_ego_rad: float32 ``[F, M]`` heading relative to the ego's, in (-pi, pi] [rad].
        v_ego_mps: float32 ``[F, M, 2]`` velocity relative to the ego, ego frame [m/s]; NaN for
            a road user whose velocity is unknown (image tracks too short to measure one).
        width_m: float32 ``[F, M]`` body width [m].
        length_m: float32 ``[F, M]`` body length [m] (lights and signs: 0.5).
        speed_mps: float32 ``[F, M]`` ground speed, world frame [m/s] (the ego's own speed too,
            which ``v_ego_mps`` cannot give: time headways need it); NaN where unknown, and in
            every slot of a frame whose ego velocity is unknown (see :func:`to_ego_frame`).
        lane_index: int64 ``[F, M]`` source lane index (0 = leftmost), -1 unknown.
        lane_count: int64 ``[F]`` lanes of the frame's layout, 0 without a layout.
        lane_center_y_m: float32 ``[F, L]`` lateral position of each lane centre level with the
            ego, ego frame [m] (NaN beyond ``lane_count``).
        lane_width_m: float32 ``[F, L]`` lane widths [m].
        ego_lane: int64 ``[F]`` ego lane index (layout's, else the ego actor's), -1 unknown.
        ego_invading_lane: int64 ``[F]`` lane the ego is changing into, -1 none.
        blinker: int8 ``[F, M]`` +1 signalling left (only), -1 right (only), 0 otherwise.
        carla: Compat coordinates (``None`` for default rules).
        node_code: int64 ``[F, M]`` code of each slot's node name (-1 in padding), when the
            batch builder kept them: ``node_names[node_code[f, m]] == node_id[f, m]`` (passed on
            to the graphs' :class:`~roadscene2vec.types.graph.NodeIdCodes`).
        node_names: The names ``node_code`` indexes.
        padded_node_id: object ``[F, M]`` node names (``""`` in padding), when the builder made
            them; else :attr:`node_id` looks them up from the codes.
    """

    config_sha256: str
    rules: str
    clip_id: str | None
    frame_index: np.ndarray
    num_entities: np.ndarray
    valid: np.ndarray
    kind: np.ndarray
    xy_ego_m: np.ndarray
    heading_ego_rad: np.ndarray
    v_ego_mps: np.ndarray
    width_m: np.ndarray
    lane_index: np.ndarray
    lane_count: np.ndarray
    lane_center_y_m: np.ndarray
    lane_width_m: np.ndarray
    ego_lane: np.ndarray
    ego_invading_lane: np.ndarray
    carla: CarlaArrays | None = None
    length_m: np.ndarray | None = None
    speed_mps: np.ndarray | None = None
    blinker: np.ndarray | None = None
    node_code: np.ndarray | None = None
    node_names: tuple[str, ...] = ()
    padded_node_id: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.padded_node_id is None and self.node_code is None:
            raise ValueError("FrameBatch: give the node names (padded_node_id) or their codes (node_code, node_names)")

    @property
    def node_id(self) -> np.ndarray:
        """object ``[F, M]`` node names (``""`` in padding).

        Built from :attr:`node_code` when the batch has no padded names: the columnar builder keeps
        only the codes, since the padded object array of names was its costliest field (1.9 of
        19 ms for a batch of 12,800 frames, 2026-12-25), and the default rules name nodes from
        the codes.
        """
        if self.padded_node_id is not None:
            return self.padded_node_id
        assert self.node_code is not None  # (__post_init__)
        return np.asarray([*self.node_names, ""], dtype=object)[self.node_code]  # code -1: padding

    @property
    def num_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.frame_index.shape[0])

    @property
    def num_slots(self) -> int:
        """Entity slots per frame ``M``."""
        return int(self.valid.shape[1])

    @staticmethod
    def from_frames(frames: Sequence[Frame], config: ExtractionConfig, *, clip_id: str | None = None) -> FrameBatch:
        """Collect ``frames`` into arrays (the only per-object Python loop of extraction).

        Args:
            frames: Frames in output order.
            config: Extraction config (decides which actors are nodes and their kinds).
            clip_id: Clip name for error messages.

        Raises:
            roadscene2vec.errors.SceneGraphError: Compat cannot type an actor's display name (the original's NameError).
        """
        typer = ActorTyper(config)
        cache, missing = typer.cache, ActorTyper.MISSING
        light = None if config.light_kind is None or config.rules == "compat" else config.kind_index(config.light_kind)
        sign = None if config.sign_kind is None or config.rules == "compat" else config.kind_index(config.sign_kind)
        ego_kind = config.kind_index(config.ego_kind)
        names = config.node_kinds
        prefix = f"clip {clip_id!r}, " if clip_id else ""
        # Flat columns: one Python list per kind of value keeps the conversion to numpy cheap.
        ids: list[str] = []
        kinds: list[int] = []
        numbers: list[float] = []  # x, y, z, heading, vx, vy, width, lane, length, blinker per entity
        counts, lanes_per_frame = [], []
        for frame in frames:
            e = frame.ego
            ids.append("ego")
            kinds.append(ego_kind)
            numbers += (*e.position_m, e.heading_rad, *e.velocity_mps[:2], e.size_m[1],
                        -1 if e.lane_index is None else e.lane_index, e.size_m[0], _blinker(e.signals))
            n = 1
            for a in frame.actors:
                kind = cache.get((a.kind._value_, a.name), missing)
                if kind is missing:
                    kind = typer(a, where=f"{prefix}frame {frame.frame_index}: ")
                if kind is None:
                    continue
                ids.append(f"{names[kind]}_{a.actor_id}")
                kinds.append(kind)
                numbers += (*a.position_m, a.heading_rad, *a.velocity_mps[:2], a.size_m[1],
                            -1 if a.lane_index is None else a.lane_index, a.size_m[0], _blinker(a.signals))
                n += 1
            if light is not None:
                for item in frame.lights:
                    ids.append(f"{names[light]}_{item.light_id}")
                    kinds.append(light)
                    numbers += (*item.position_m, item.heading_rad, 0.0, 0.0, 0.5, -1, 0.5, 0)
                n += len(frame.lights)
            if sign is not None:
                for sign_item in frame.signs:
                    ids.append(f"{names[sign]}_{sign_item.sign_id}")
                    kinds.append(sign)
                    numbers += (*sign_item.position_m, sign_item.heading_rad, 0.0, 0.0, 0.5, -1, 0.5, 0)
                n += len(frame.signs)
            counts.append(n)
            lanes_per_frame.append(frame.lanes.lanes if frame.lanes is not None else ())
        return _assemble(frames, config, ids, kinds, numbers, counts, lanes_per_frame, clip_id)


def to_ego_frame(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray, heading: np.ndarray,
                 static: np.ndarray | None = None, *,
                 dtype: type = np.float64) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """World positions and velocities ``[F, M]`` (slot 0 = the ego) in each frame's ego frame.

    Unknown velocities are NaN (``types.UNKNOWN_VELOCITY``) and stay NaN relative to the ego. A
    frame whose *ego* velocity is unknown (a dash-cam clip without a recorded speed) holds the
    other velocities relative to the ego already (``types.Actor.velocity_mps``): they are used as
    they are, and the ego's own relative velocity is 0. Only the ``static`` slots (bool ``[F, M]``,
    lights and signs: world velocity 0) have an unknown relative velocity (NaN) there.

    Returns:
        ``(xy [F, M, 2], v [F, M, 2], cos [F, 1], sin [F, 1])``: position [m] and velocity [m/s]
        relative to the ego, ``x`` along its heading and ``y`` to its left, as ``dtype``
        (computed in float64 and rounded once, as ``astype`` would), and the cosine/sine of the
        ego heading used for the rotation.
    """
    cos_e, sin_e = np.cos(heading[:, :1]), np.sin(heading[:, :1])
    dx, dy = x - x[:, :1], y - y[:, :1]
    dvx, dvy = vx - vx[:, :1], vy - vy[:, :1]
    ego_unknown = np.isnan(vx[:, 0]) | np.isnan(vy[:, 0])
    if ego_unknown.any():  # (ground truth never comes here: its values stay bit for bit)
        dvx[ego_unknown], dvy[ego_unknown] = vx[ego_unknown], vy[ego_unknown]
        dvx[ego_unknown, 0] = dvy[ego_unknown, 0] = 0.0
        if static is not None:
            lost = static & ego_unknown[:, None]
            dvx[lost] = dvy[lost] = np.nan
    # Each component written into the output as it is computed: no float64 [F, M, 2] stacks
    # beside it (two of them were the largest temporaries of a batch).
    xy: np.ndarray = np.empty((*x.shape, 2), dtype=dtype)
    v: np.ndarray = np.empty((*x.shape, 2), dtype=dtype)
    xy[..., 0], xy[..., 1] = cos_e * dx + sin_e * dy, -sin_e * dx + cos_e * dy
    v[..., 0], v[..., 1] = cos_e * dvx + sin_e * dvy, -sin_e * dvx + cos_e * dvy
    return xy, v, cos_e, sin_e


def static_slots(kind: np.ndarray, config: ExtractionConfig) -> np.ndarray:
    """bool ``[F, M]``: the slots of traffic lights and signs (kind indices ``[F, M]``)."""
    kinds = [config.kind_index(k) for k in (config.light_kind, config.sign_kind) if k is not None]
    return np.isin(kind, kinds) if kinds else np.zeros(kind.shape, dtype=bool)


def ground_speeds(vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """Horizontal ground speeds ``[F, M]`` [m/s] of world velocities ``[F, M]`` (slot 0 = the ego).

    NaN where the velocity is unknown, and in every slot of a frame whose ego velocity is
    unknown: its velocities are relative to the ego (:func:`to_ego_frame`), not ground speeds.
    """
    return unknown_where_ego_unknown(np.hypot(vx, vy))


def unknown_where_ego_unknown(speed: np.ndarray) -> np.ndarray:
    """``speed`` ``[F, M]`` (ground speeds, slot 0 = the ego) with every slot NaN in the frames whose
    ego speed is NaN (their velocities are relative to the ego); changed in place and returned."""
    ego_unknown = np.isnan(speed[:, 0])
    if ego_unknown.any():
        speed[ego_unknown] = np.nan
    return speed


def _lane(index: int | None) -> int:
    return -1 if index is None else index


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return -np.remainder(np.pi - angle, 2.0 * np.pi) + np.pi


def _assemble(frames: Sequence[Frame], config: ExtractionConfig, ids: list[str], kinds: list[int],
              numbers: list[float], counts: list[int], lanes_per_frame: list[tuple], clip_id: str | None) -> FrameBatch:
    F = len(frames)
    counts_a = np.asarray(counts, dtype=np.int64)
    M = int(counts_a.max()) if F else 1
    frame_of = np.repeat(np.arange(F), counts_a)
    slot_of = np.arange(len(ids)) - np.repeat(np.cumsum(counts_a) - counts_a, counts_a)
    num = np.asarray(numbers, dtype=np.float64).reshape(-1, 10).T

    def padded(values: np.ndarray, fill: float, dtype: type) -> np.ndarray:
        out: np.ndarray = np.full((F, M), fill, dtype=dtype)
        out[frame_of, slot_of] = values
        return out

    valid = padded(np.ones(len(ids), bool), False, bool)
    kind = padded(np.asarray(kinds, np.int64), -1, np.int64)
    node_id = np.full((F, M), "", dtype=object)
    node_id[frame_of, slot_of] = np.asarray(ids, dtype=object)
    x, y, z, heading, vx, vy, width = (padded(num[i], np.nan, np.float64) for i in range(7))
    lane_index = padded(num[7].astype(np.int64), -1, np.int64)
    length = padded(num[8], np.nan, np.float64)
    blinker = padded(num[9].astype(np.int8), 0, np.int8)
    xy, v, cos_e, sin_e = to_ego_frame(x, y, vx, vy, heading, static_slots(kind, config))
    L = max([len(lanes) for lanes in lanes_per_frame], default=0)
    centre = np.full((F, L), np.nan)
    lane_width = np.full((F, L), np.nan)
    for f, lanes in enumerate(lanes_per_frame):
        for k, lane in enumerate(lanes):
            px, py, _ = lane.current.position_m
            centre[f, k] = -sin_e[f, 0] * (px - x[f, 0]) + cos_e[f, 0] * (py - y[f, 0])
            lane_width[f, k] = lane.width_m
    ego_lane = np.asarray([
        fr.lanes.ego_lane_index if fr.lanes is not None and fr.lanes.ego_lane_index is not None
        else _lane(fr.ego.lane_index) for fr in frames], dtype=np.int64).reshape(F)
    invading = np.asarray([_lane(fr.ego_invading_lane) for fr in frames], dtype=np.int64).reshape(F)
    carla = _carla(x, y, z, heading, valid) if config.rules == "compat" else None
    return FrameBatch(
        config_sha256=config.sha256, rules=config.rules, clip_id=clip_id,
        frame_index=np.asarray([fr.frame_index for fr in frames], dtype=np.int64).reshape(F),
        num_entities=counts_a.reshape(F), valid=valid, kind=kind, padded_node_id=node_id,
        xy_ego_m=xy.astype(np.float32), heading_ego_rad=_wrap(heading - heading[:, :1]).astype(np.float32),
        v_ego_mps=v.astype(np.float32), width_m=width.astype(np.float32), lane_index=lane_index,
        lane_count=np.asarray([len(lanes) for lanes in lanes_per_frame], dtype=np.int64).reshape(F),
        lane_center_y_m=centre.astype(np.float32), lane_width_m=lane_width.astype(np.float32),
        ego_lane=ego_lane, ego_invading_lane=invading, carla=carla,
        length_m=length.astype(np.float32), speed_mps=ground_speeds(vx, vy).astype(np.float32), blinker=blinker,
    )


def _blinker(signals) -> int:
    """+1 signalling left only, -1 right only, 0 otherwise (both, neither or unknown)."""
    left, right = bool(signals.left_blinker), bool(signals.right_blinker)
    return int(left) - int(right) if left != right else 0


def _snap(values: np.ndarray) -> np.ndarray:
    nearest = np.round(values)
    return np.where(np.abs(values - nearest) < 1e-9, nearest, values)


def _carla(x: np.ndarray, y: np.ndarray, z: np.ndarray, heading: np.ndarray, valid: np.ndarray) -> CarlaArrays:
    xyz = _snap(np.stack([x, -y, z], axis=-1))
    yaw = _snap(-np.degrees(heading))
    cos, sin, term = (np.full(yaw.shape, np.nan) for _ in range(3))
    # math, not numpy: numpy's vectorised trigonometry may differ from libm by an ulp, which would
    # move the original's exact-boundary angles (integer yaws) across a range bound.
    for f, m in zip(*np.nonzero(valid), strict=True):
        r = math.radians(yaw[f, m])
        cos[f, m], sin[f, m] = math.cos(r), math.sin(r)
        term[f, m] = math.degrees(math.atan2(sin[f, m], cos[f, m]))
    return CarlaArrays(xyz_m=xyz, yaw_cos=cos, yaw_sin=sin, yaw_term_deg=term)
