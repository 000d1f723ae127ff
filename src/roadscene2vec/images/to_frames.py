"""Detections + bird's-eye projection -> :class:`~roadscene2vec.types.Frame` objects.

Image extraction builds ordinary frames so the same rule engine as ground-truth extraction makes
the graphs. Each frame is written in the ego frame: the ego sits at the origin with heading 0, so
world coordinates *are* ego coordinates (``x`` ahead, ``y`` left, metres).

* **Road users** (car ... pedestrian): the box's bottom edge is where the object meets the road,
  at its *nearest* footprint edge (the rear of a car ahead). With ``footprint_correction`` the
  object is modelled as a box of its kind's typical length and width aligned with the ego: the
  bottom corners of the 2-D box are projected to the ground, the outer side (the one away from
  the camera's centre line, or the other one when the image border cuts it) gives the lateral
  position, and the position moves ahead by half the typical length. For a vehicle aligned with
  the road this recovers the footprint centre the ground truth uses (the plain bottom-centre
  puts a 12 m truck 6 m too close and a car in the next lane ~1 m too close to the ego's lane).
  Without it, the original's bottom-centre point is used.
* **Velocities** (over a clip, :func:`detections_to_frames`): each track's line fit over
  ``velocity_frames`` frames either side gives the road user's velocity relative to the ego
  (:func:`~roadscene2vec.images.tracking.track_velocities`); with fewer than
  ``velocity_min_samples`` positions it is unknown (``types.UNKNOWN_VELOCITY``, NaN), and the
  timing relations leave the road user out. Given the ego's forward speed ``v`` (a recorded
  speed, :mod:`.ego_speed`), the ego moves at ``(v, 0)`` and a road user at ``relative + (v, 0)``
  (ego frame); without it the ego's velocity is unknown and the road users' velocities are the
  relative ones (``extract.arrays.to_ego_frame``): TTC is still computed, headway is not. A
  single image (:func:`detections_to_frame` alone) has no velocities.
* **Lanes**: given the frame's painted lane lines (:mod:`.lane_markings`, found with a camera
  model), the frame gets a lane layout, each road user the lane its position falls in and the
  road's direction as heading, and the ego an invading lane while it drifts across; without
  them (or with ``lanes="offsets"``), heading 0 and ``lane_index`` ``None``, so the extractor
  infers lanes from lateral offsets around the ego.
* **Traffic lights and signs** hang above the road, so their boxes do not touch the ground; they
  are ranged by their known height instead (``depth = f · height_m / box height``), which needs
  the camera model (:class:`CameraBev`). With the original's ``bev.json`` they are skipped.
* Detections whose bottom-centre lies above the horizon, beyond ``max_distance_m``, or (like the
  original's hood filter) whose top edge is within ``hood_margin_px`` of the bottom are dropped.
* Over a clip (:func:`detections_to_frames`) detections are tracked by box overlap and each
  track's positions are smoothed over ``smooth_frames`` frames either side (:mod:`.tracking`);
  without ids from the detector, nodes are named by track (``car_t12``), stable across frames.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from roadscene2vec.detect.detections import ACTOR_KINDS, Detections
from roadscene2vec.errors import ConfigError, ValidationError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.types import Actor, ActorKind, Frame, LightState, Sign, SignKind, TrafficLight
from roadscene2vec.types.actor import EGO_ID, UNKNOWN_VELOCITY

#: Typical ``(length, width, height)`` [m] per kind (the SUMO vehicle types of roadscene2vec).
TYPICAL_SIZES_M: Mapping[str, tuple[float, float, float]] = {
    "car": (4.5, 1.8, 1.5),
    "truck": (12.0, 2.5, 3.6),
    "bus": (12.0, 2.55, 3.2),
    "motorcycle": (2.2, 0.9, 1.5),
    "bicycle": (1.8, 0.65, 1.7),
    "pedestrian": (0.3, 0.5, 1.75),
}
#: Physical height [m] of what a light's / sign's box covers (the renderer's housing and plate).
OBJECT_HEIGHTS_M: Mapping[str, float] = {"traffic_light": 0.9, "sign": 0.8}


@dataclass(frozen=True, slots=True)
class ToFramesConfig:
    """How detections become actors.

    Attributes:
        footprint_correction: Fit the kind's typical footprint to the box (module docstring);
            ``False`` uses the original's bottom-centre point.
        max_distance_m: Drop objects projected farther than this from the ego [m].
        hood_margin_px: Drop boxes whose top edge lies within this many pixels of the image
            bottom (the original uses 100 for Honda's bonnet); 0 disables the filter.
        sizes_m: Typical ``(length, width, height)`` per kind [m].
        object_heights_m: Height of a light's or sign's box [m] (ranging by size).
        ego_size_m: The ego's ``(length, width, height)`` [m].
        adjacent_lane_m: Lateral offset [m] given to vehicles beside the ego whose near edge is
            out of view (the next lane's centre).
        lanes: ``"auto"`` (lane lines when a camera model gives them, else offsets),
            ``"markings"`` (the same; kept for explicitness) or ``"offsets"`` (never lane lines).
        box_fit: With a camera model, refine each road user's position by fitting its typical
            3-D box to the box edges (:mod:`.box_fit`).
        smooth_frames: Frames before and after each one used to smooth a track's positions
            (0: no smoothing).
        track_min_iou: Box overlap that continues a track from one frame to the next.
        velocity_frames: Frames before and after each one used to fit a track's velocity
            (0: no velocities, all unknown).
        velocity_min_samples: Fewest positions of the track within that window for a velocity
            (>= 2); fewer: unknown.
    """

    footprint_correction: bool = True
    max_distance_m: float = 100.0
    hood_margin_px: float = 0.0
    sizes_m: Mapping[str, tuple[float, float, float]] = field(default_factory=lambda: dict(TYPICAL_SIZES_M))
    object_heights_m: Mapping[str, float] = field(default_factory=lambda: dict(OBJECT_HEIGHTS_M))
    ego_size_m: tuple[float, float, float] = (4.6, 1.9, 1.5)
    adjacent_lane_m: float = 3.6
    lanes: str = "auto"
    box_fit: bool = True
    smooth_frames: int = 2
    track_min_iou: float = 0.3
    velocity_frames: int = 4
    velocity_min_samples: int = 3

    def __post_init__(self) -> None:
        if self.lanes not in ("auto", "markings", "offsets"):
            raise ConfigError(f"lanes: expected auto, markings or offsets, found {self.lanes!r}")
        if not self.max_distance_m > 0:
            raise ConfigError(f"max_distance_m: expected > 0, found {self.max_distance_m!r}")
        if self.hood_margin_px < 0:
            raise ConfigError(f"hood_margin_px: expected >= 0, found {self.hood_margin_px!r}")
        for name in ("smooth_frames", "velocity_frames"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{name}: expected an integer >= 0 [frames], found {value!r}")
        if isinstance(self.velocity_min_samples, bool) or not isinstance(self.velocity_min_samples, int) \
                or self.velocity_min_samples < 2:
            raise ConfigError(f"velocity_min_samples: expected an integer >= 2 (a slope needs two positions), "
                              f"found {self.velocity_min_samples!r}")
        missing = sorted(set(ACTOR_KINDS) - set(self.sizes_m))
        if missing:
            raise ConfigError(f"sizes_m: missing kinds {missing}")


def range_by_height(bev: CameraBev, boxes: np.ndarray, height_m: np.ndarray) -> np.ndarray:
    """Ego-frame ground positions ``[K, 2]`` of boxes ``[K, 4]`` whose physical height is known.

    The depth along the optical axis is ``fy · height_m / box height``; the box centre's ray at
    that depth gives the point, dropped to the ground.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    h_px = np.maximum(boxes[:, 3] - boxes[:, 1], 1.0)
    depth = bev.fy_px * np.asarray(height_m, dtype=np.float64) / h_px
    u = (boxes[:, 0] + boxes[:, 2]) / 2.0
    v = (boxes[:, 1] + boxes[:, 3]) / 2.0
    cam = np.stack([(u - bev.cx_px) / bev.fx_px * depth, (v - bev.cy_px) / bev.fy_px * depth, depth], axis=1)
    s, c = math.sin(bev.pitch_rad), math.cos(bev.pitch_rad)
    # Rows of the ego->camera rotation (render.camera.CameraModel.ego_to_camera); its transpose
    # maps camera axes back to the ego frame.
    rotation = np.array([[0.0, -1.0, 0.0], [-s, 0.0, -c], [c, 0.0, -s]])
    ego = cam @ rotation + np.array([bev.mount_forward_m, bev.mount_lateral_m, bev.mount_height_m])
    return ego[:, :2]


def footprint_centres(detections: Detections, bev, sizes_m: np.ndarray, adjacent_lane_m: float = 3.6) -> np.ndarray:
    """Footprint centres ``[D, 2]`` (ego frame, m) of road users of known ``(length, width)`` ``[D, 2]``.

    Pitch-0 pinhole geometry: the box's bottom row is the depth ``d`` of the nearest footprint
    edge; a box column ``u`` at that row projects to the lateral position ``y(u)``; the far
    corners (depth ``d + length``) project ``(d + length) / d`` times closer to the camera line.
    A box cut by its outer side may hide the near face: then (the near corner on the inner side
    would lie outside the image) the box's bottom corner on the border lies on the vehicle's inner
    side line, which gives the lateral position, and the inner edge is the front corner, which gives
    the distance. A box cut by the image bottom *and* by its outer side is a vehicle beside the ego
    whose bottom is out of view too: it is put ``adjacent_lane_m`` to the side (the next lane) and
    its depth comes from the inner edge.
    """
    boxes = detections.boxes_xyxy_px.astype(np.float64)
    width_px, height_px = detections.image_size_px
    n = len(boxes)
    corners = np.concatenate([boxes[:, [0, 3]], boxes[:, [2, 3]]])  # bottom-left, then bottom-right
    ground = np.asarray(bev.ground_offset_m(corners), dtype=np.float64)
    left, right = ground[:n], ground[n:]
    cam_x = float(getattr(bev, "mount_forward_m", 0.0))
    cam_y = float(getattr(bev, "mount_lateral_m", 0.0))
    x_near = (left[:, 0] + right[:, 0]) / 2.0
    depth = np.maximum(x_near - cam_x, 1e-6)
    length, width = sizes_m[:, 0], sizes_m[:, 1]
    yl, yr = left[:, 1] - cam_y, right[:, 1] - cam_y  # lateral of the box's left / right edge at depth
    far = (depth + length) / depth
    cut_left = boxes[:, 0] <= 1.0
    cut_right = boxes[:, 2] >= width_px - 2.0
    cut_bottom = boxes[:, 3] >= height_px - 2.0
    on_left, on_right = yr > 0, yl < 0
    y = (yl + yr) / 2.0  # straddling the camera line: both edges are the near face
    y = np.where(cut_left & ~cut_right, yr + width / 2, np.where(cut_right & ~cut_left, yl - width / 2, y))
    y = np.where(on_left, np.where(cut_left, yr * far + width / 2, yl - width / 2), y)
    y = np.where(on_right, np.where(cut_right, yl * far - width / 2, yr + width / 2), y)
    x = x_near + length / 2.0
    # Near face out of view (its inner corner, found as above, would be outside the border): the
    # bottom corner on the border is on the inner side line, the inner edge is the front corner.
    with np.errstate(divide="ignore", invalid="ignore"):
        side_l = on_left & cut_left & ~cut_bottom & (yr * far > yl)
        side_r = on_right & cut_right & ~cut_bottom & (yl * far < yr)
        y = np.where(side_l, yl + width / 2, np.where(side_r, yr - width / 2, y))
        x = np.where(side_l, cam_x + depth * yl / yr - length / 2,
                     np.where(side_r, cam_x + depth * yr / yl - length / 2, x))
    # Beside the ego: lateral from the lane prior, depth of the front corner from the inner edge
    # (its lateral-per-depth ratio is the one of the projected bottom corner on that column).
    beside_left = cut_bottom & cut_left & ~cut_right
    beside_right = cut_bottom & cut_right & ~cut_left
    with np.errstate(divide="ignore", invalid="ignore"):
        front_l = (adjacent_lane_m - width / 2) / (yr / depth)
        front_r = (-adjacent_lane_m + width / 2) / (yl / depth)
    use_l = beside_left & np.isfinite(front_l) & (front_l > 0)
    use_r = beside_right & np.isfinite(front_r) & (front_r > 0)
    y = np.where(use_l, adjacent_lane_m, np.where(use_r, -adjacent_lane_m, y))
    x = np.where(use_l, cam_x + front_l - length / 2, np.where(use_r, cam_x + front_r - length / 2, x))
    return np.column_stack([x, y + cam_y])


@dataclass(frozen=True, slots=True)
class Placement:
    """Where the detections of one image landed.

    Attributes:
        xy_ego_m: float64 ``[D, 2]`` position of each detection (NaN when dropped).
        kept: bool ``[D]``.
        v_ego_mps: float64 ``[D, 2]`` velocity relative to the ego, ego frame [m/s] (NaN when
            unknown); ``None``: all unknown.
    """

    xy_ego_m: np.ndarray
    kept: np.ndarray
    v_ego_mps: np.ndarray | None = None


def place_detections(detections: Detections, bev, config: ToFramesConfig, heading_rad: float = 0.0) -> Placement:
    """Ground positions of every detection (see the module docstring); ``heading_rad`` is the
    road's direction relative to the ego (for the box fit)."""
    n = len(detections)
    xy = np.full((n, 2), np.nan)
    if n == 0:
        return Placement(xy, np.zeros(0, dtype=bool))
    labels = np.array(detections.labels, dtype=object)
    road_user = np.isin(labels, ACTOR_KINDS)
    if road_user.any():
        dets = detections.select(road_user)
        if config.footprint_correction:
            sizes = np.array([config.sizes_m[k] for k in dets.labels], dtype=np.float64).reshape(-1, 3)
            start = footprint_centres(dets, bev, sizes[:, :2], config.adjacent_lane_m)
            if config.box_fit and isinstance(bev, CameraBev):
                from roadscene2vec.images.box_fit import fit_boxes

                start = fit_boxes(dets.boxes_xyxy_px, dets.image_size_px, bev, sizes, start, heading_rad)
            xy[road_user] = start
        else:
            xy[road_user] = np.asarray(bev.ground_offset_m(dets.bottom_centres_px()), dtype=np.float64)
    hanging = ~road_user
    if hanging.any() and isinstance(bev, CameraBev):
        heights = np.array([config.object_heights_m.get(k, math.nan) for k in labels[hanging]])
        xy[hanging] = range_by_height(bev, detections.boxes_xyxy_px[hanging], heights)
    kept = np.isfinite(xy).all(axis=1) & (np.hypot(xy[:, 0], xy[:, 1]) <= config.max_distance_m)
    if config.hood_margin_px > 0:
        kept &= detections.boxes_xyxy_px[:, 1] < detections.image_size_px[1] - config.hood_margin_px
    return Placement(np.where(kept[:, None], xy, np.nan), kept)


def detections_to_frame(detections: Detections, bev, frame_index: int, timestamp_s: float = 0.0,
                        config: ToFramesConfig | None = None, *, lane_lines=None,
                        previous_offset_m: float | None = None, placement: Placement | None = None,
                        ego_speed_mps: float = math.nan) -> Frame:
    """One :class:`Frame` from the detections of one image.

    Args:
        detections: The image's detections (``ids`` name the actors when given, else their
            index in ``detections`` does: ``car_3``).
        bev: Anything with ``ground_offset_m`` (:func:`~roadscene2vec.images.bev_loader.load_bev`).
        frame_index: Frame number.
        timestamp_s: Time in the clip [s].
        config: Placement options.
        lane_lines: The image's :class:`~roadscene2vec.images.lane_markings.LaneLines`, if found.
        previous_offset_m: The ego's lane offset in the previous frame (for the invading lane).
        placement: Positions (and velocities) computed beforehand over the clip; default: placed
            here, without velocities.
        ego_speed_mps: The ego's forward speed [m/s]; NaN: unknown (see the module docstring).

    Raises:
        ValidationError: Two detections share an id.
    """
    from roadscene2vec.images.lane_markings import assign_from_lines

    config = config or ToFramesConfig()
    use_lines = lane_lines is not None and config.lanes != "offsets"
    if placement is None:
        placement = place_detections(detections, bev, config, lane_lines.road_heading_rad if use_lines else 0.0)
    ids = detections.ids or tuple(str(i) for i in range(len(detections)))
    if len(set(ids)) != len(ids):
        raise ValidationError(f"frame {frame_index}: detections share ids {sorted(ids)}")
    kept = np.flatnonzero(placement.kept).tolist()
    users = [i for i in kept if detections.labels[i] in ACTOR_KINDS]
    lanes = heading = ego_lane = invading = None
    lane_of: dict[int, int | None] = {}
    if use_lines:
        assignment = assign_from_lines(lane_lines, placement.xy_ego_m[users], previous_offset_m=previous_offset_m)
        lanes, ego_lane, invading = assignment.layout, assignment.layout.ego_lane_index, assignment.invading_lane
        lane_of = dict(zip(users, assignment.actor_lanes, strict=True))
        heading = float(lane_lines.road_heading_rad)
    ego_known = math.isfinite(ego_speed_mps)
    ego = Actor(EGO_ID, ActorKind.CAR, (0.0, 0.0, 0.0), 0.0,
                velocity_mps=(float(ego_speed_mps), 0.0, 0.0) if ego_known else UNKNOWN_VELOCITY,
                size_m=config.ego_size_m, name="ego", lane_index=ego_lane)
    relative = placement.v_ego_mps if placement.v_ego_mps is not None else np.full((len(detections), 2), np.nan)
    actors, lights, signs = [], [], []
    for i in kept:
        label, (x, y) = detections.labels[i], placement.xy_ego_m[i]
        position = (float(x), float(y), 0.0)
        if label == "traffic_light":
            lights.append(TrafficLight(ids[i], position, LightState.UNKNOWN, math.pi))
        elif label == "sign":
            signs.append(Sign(ids[i], position, SignKind.OTHER, None, math.pi))
        else:
            rvx, rvy = (float(v) for v in relative[i])
            velocity = UNKNOWN_VELOCITY if not (math.isfinite(rvx) and math.isfinite(rvy)) else (
                (rvx + float(ego_speed_mps), rvy, 0.0) if ego_known else (rvx, rvy, 0.0))
            actors.append(Actor(ids[i], ActorKind(label), position, heading or 0.0, velocity_mps=velocity,
                                size_m=tuple(config.sizes_m[label]), lane_index=lane_of.get(i),
                                name=f"detection score {float(detections.scores[i]):.2f}"))
    return Frame(int(frame_index), float(timestamp_s), ego, tuple(actors), tuple(lights), tuple(signs),
                 lanes=lanes, ego_invading_lane=invading)


def ego_lane_offset(frame: Frame) -> float | None:
    """The ego's offset from its lane centre [m] in a frame made by :func:`detections_to_frame`."""
    if frame.lanes is None or frame.lanes.ego_lane_index is None:
        return None
    return -float(frame.lanes.lanes[frame.lanes.ego_lane_index].current.position_m[1])


def detections_to_frames(detections: Sequence[Detections], bev, frame_indices: Sequence[int],
                         timestamps_s: Sequence[float] | None = None, config: ToFramesConfig | None = None,
                         lane_lines: Sequence | None = None,
                         ego_speeds_mps: Sequence[float] | None = None,
                         ego_yaw_rates_radps: Sequence[float] | None = None) -> list[Frame]:
    """:func:`detections_to_frame` for every image of a clip, in order: positions are smoothed
    along tracks and velocities fitted to them, nodes named by track when the detector gives no
    ids, and the ego's lane offset of each frame informs the next one's invading lane.

    Args:
        ego_speeds_mps: The ego's forward speed in each frame [m/s] (NaN where unknown);
            ``None``: unknown throughout (relative velocities only).
        ego_yaw_rates_radps: The ego's yaw rate in each frame [rad/s] (NaN or ``None``: not
            corrected). The ego frame turns with the ego, so a track's slope in it is the relative
            velocity minus ``w x r``; ``w x r = (-w y, w x)`` at the smoothed position is added back.

    Raises:
        ValidationError: Detections, lane lines, ego speeds or yaw rates not one per frame.
    """
    from dataclasses import replace

    from roadscene2vec.images.tracking import smooth_tracks, track_detections, track_velocities

    config = config or ToFramesConfig()
    n = len(frame_indices)
    if len(detections) != n or (lane_lines is not None and len(lane_lines) != n):
        raise ValidationError(f"{len(detections)} detections (and lane lines) for {n} frames")
    if ego_speeds_mps is not None and len(ego_speeds_mps) != n:
        raise ValidationError(f"ego_speeds_mps: expected one speed per frame ({n}), found {len(ego_speeds_mps)}")
    speeds = [math.nan] * n if ego_speeds_mps is None else [float(v) for v in ego_speeds_mps]
    if ego_yaw_rates_radps is not None and len(ego_yaw_rates_radps) != n:
        raise ValidationError(f"ego_yaw_rates_radps: expected one yaw rate per frame ({n}), "
                              f"found {len(ego_yaw_rates_radps)}")
    stamps = list(timestamps_s) if timestamps_s is not None else [0.1 * k for k in range(n)]
    lines = list(lane_lines) if lane_lines is not None else [None] * n
    use = config.lanes != "offsets"
    placements = [place_detections(d, bev, config, ll.road_heading_rad if (use and ll is not None) else 0.0)
                  for d, ll in zip(detections, lines, strict=True)]
    tracks = track_detections(detections, config.track_min_iou)
    raw_xy = [p.xy_ego_m for p in placements]
    smoothed = smooth_tracks(raw_xy, tracks, stamps, config.smooth_frames)
    if config.velocity_frames > 0:
        velocities = track_velocities(raw_xy, tracks, stamps, config.velocity_frames, config.velocity_min_samples)
    else:
        velocities = [np.full((len(d), 2), np.nan) for d in detections]
    if ego_yaw_rates_radps is not None:
        for k, w in enumerate(ego_yaw_rates_radps):
            if math.isfinite(w):
                velocities[k] = velocities[k] + float(w) * np.column_stack([-smoothed[k][:, 1], smoothed[k][:, 0]])
    frames, previous = [], None
    for k in range(n):
        det = detections[k]
        if det.ids is None:
            det = replace(det, ids=tuple(f"t{t}" for t in tracks[k].tolist()))
        kept = placements[k].kept[:, None]
        placement = Placement(np.where(kept, smoothed[k], np.nan), placements[k].kept,
                              np.where(kept, velocities[k], np.nan))
        frame = detections_to_frame(det, bev, frame_indices[k], stamps[k], config, lane_lines=lines[k],
                                    previous_offset_m=previous, placement=placement, ego_speed_mps=speeds[k])
        previous = ego_lane_offset(frame)
        frames.append(frame)
    return frames
