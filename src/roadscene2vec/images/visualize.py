"""Pictures of image extraction, headless: per frame the input image, the detections, the
bird's-eye projection and the scene graph in one PNG, and a clip as an animated GIF or MP4.

Panels (each 640×360, a 2×2 grid):

* **input** - the camera image as read;
* **detections** - boxes coloured by kind, with the score;
* **bird's-eye view** - with a camera model, the image warped onto the ground (forward to the
  right, 0-80 m; left up, ±22 m; 7.5 px per metre both ways), the lane lines found and every
  placed object as its footprint; the ego at the left edge;
* **scene graph** - the extracted graph drawn by :func:`roadscene2vec.viz.draw_frame`
  (Graphviz ``neato``, actors at their ego-frame positions).

The original's visualiser needed a GUI backend, ran the detector twice per frame and wrote one
600-dpi ``output.png`` that every frame overwrote; this one only draws what the pipeline made.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from roadscene2vec.detect.detections import Detections
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.types import Frame
from roadscene2vec.types.graph import FrameGraph

PANEL_W, PANEL_H = 640, 360
#: BGR colour per detection kind (the graph drawing's colours).
KIND_BGR: dict[str, tuple[int, int, int]] = {
    "car": (246, 181, 100), "truck": (210, 118, 25), "bus": (182, 182, 77), "motorcycle": (200, 104, 186),
    "bicycle": (132, 199, 129), "pedestrian": (101, 138, 255), "traffic_light": (118, 241, 255),
    "sign": (177, 143, 244), "ego": (79, 213, 255),
}
_BEV_PX_PER_M = 7.5
_BEV_ORIGIN_PX = (24.0, PANEL_H / 2)  # where the ego's centre is drawn


def _fit(image: np.ndarray, width: int = PANEL_W, height: int = PANEL_H) -> np.ndarray:
    """``image`` scaled to fit ``width × height`` on a white canvas."""
    import cv2

    h, w = image.shape[:2]
    scale = min(width / w, height / h)
    resized = cv2.resize(image, (max(int(w * scale), 1), max(int(h * scale), 1)), interpolation=cv2.INTER_AREA)
    canvas = np.full((height, width, 3), 255, dtype=np.uint8)
    y0, x0 = (height - resized.shape[0]) // 2, (width - resized.shape[1]) // 2
    canvas[y0:y0 + resized.shape[0], x0:x0 + resized.shape[1]] = resized
    return canvas


def _title(panel: np.ndarray, text: str) -> np.ndarray:
    import cv2

    cv2.rectangle(panel, (0, 0), (min(12 + 11 * len(text), PANEL_W), 26), (40, 40, 40), -1)
    cv2.putText(panel, text, (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


def detections_panel(image: np.ndarray, detections: Detections) -> np.ndarray:
    """The image with coloured, labelled boxes."""
    import cv2

    out = image.copy()
    for (x0, y0, x1, y1), label, score in zip(detections.boxes_xyxy_px.tolist(), detections.labels,
                                              detections.scores.tolist(), strict=True):
        colour = KIND_BGR.get(label, (255, 255, 255))
        cv2.rectangle(out, (int(x0), int(y0)), (int(x1), int(y1)), colour, 2, cv2.LINE_AA)
        if x1 - x0 < 14 and y1 - y0 < 14:
            continue  # no label on tiny boxes: it would hide its neighbours
        text = label.replace("traffic_light", "light") + ("" if score >= 0.995 else f" {score:.2f}")
        org = (int(x0), max(int(y0) - 3, 10))
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.38, colour, 1, cv2.LINE_AA)
    return _fit(out)


def _to_px(xy_m: np.ndarray) -> np.ndarray:
    """Ego-frame ground points ``[P, 2]`` -> bird's-eye panel pixels ``[P, 2]`` (forward = right)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([_BEV_ORIGIN_PX[0] + xy[:, 0] * _BEV_PX_PER_M, _BEV_ORIGIN_PX[1] - xy[:, 1] * _BEV_PX_PER_M])


def bev_panel(image: np.ndarray, frame: Frame, bev, lane_lines=None) -> np.ndarray:
    """Bird's-eye view: the warped image (camera model only), lane lines, footprints, the ego."""
    import cv2

    far_m = (PANEL_W - _BEV_ORIGIN_PX[0]) / _BEV_PX_PER_M
    if isinstance(bev, CameraBev):
        # panel pixel (u, v) -> ground (x, y) = ((u - u0) / k, (v0 - v) / k) -> image through H
        k, (u0, v0) = _BEV_PX_PER_M, _BEV_ORIGIN_PX
        panel_to_ground = np.array([[1 / k, 0.0, -u0 / k], [0.0, -1 / k, v0 / k], [0, 0, 1.0]])
        warp = bev.ground_to_image() @ panel_to_ground
        out = cv2.warpPerspective(image, warp, (PANEL_W, PANEL_H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        out = cv2.addWeighted(out, 0.75, np.full_like(out, 255), 0.25, 0)
    else:
        out = np.full((PANEL_H, PANEL_W, 3), 235, dtype=np.uint8)
    for metres in range(10, int(far_m), 10):  # distance marks
        (u, _), = _to_px(np.array([[metres, 0.0]]))
        cv2.line(out, (int(u), 30), (int(u), PANEL_H), (200, 200, 200), 1)
        cv2.putText(out, f"{metres} m", (int(u) + 3, PANEL_H - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (60, 60, 60), 1,
                    cv2.LINE_AA)
    if lane_lines is not None:
        slope = np.tan(lane_lines.road_heading_rad)
        for offset in lane_lines.offsets_m:
            a, b = _to_px(np.array([[0.0, offset], [far_m, offset + far_m * slope]]))
            cv2.line(out, tuple(int(v) for v in a), tuple(int(v) for v in b), (0, 200, 255), 2, cv2.LINE_AA)
    things = [(a.kind.value, a.actor_id, a.position_m, a.size_m, a.heading_rad) for a in frame.actors]
    things += [("traffic_light", x.light_id, x.position_m, (0.6, 0.6, 1.0), 0.0) for x in frame.lights]
    things += [("sign", x.sign_id, x.position_m, (0.6, 0.6, 1.0), 0.0) for x in frame.signs]
    things.append(("ego", "ego", frame.ego.position_m, frame.ego.size_m, frame.ego.heading_rad))
    for kind, ident, (x, y, _), (length, width, _), heading in things:
        c, s = np.cos(heading), np.sin(heading)
        corners = np.array([[dx * length / 2, dy * width / 2] for dx, dy in ((1, 1), (1, -1), (-1, -1), (-1, 1))])
        world = corners @ np.array([[c, s], [-s, c]]) + np.array([x, y])
        poly = _to_px(world).astype(np.int32)
        colour = KIND_BGR.get(kind, (255, 255, 255))
        cv2.fillConvexPoly(out, poly, colour, cv2.LINE_AA)
        cv2.polylines(out, [poly], True, (30, 30, 30), 1, cv2.LINE_AA)
        if kind != "ego":
            (u, v), = _to_px(np.array([[x, y]]))
            cv2.putText(out, ident, (int(u) - 8, int(v) - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (20, 20, 20), 1, cv2.LINE_AA)
    return out


def graph_panel(graph: FrameGraph, config) -> np.ndarray:
    """The scene graph drawn by :func:`roadscene2vec.viz.draw_frame`, fitted into a panel."""
    from roadscene2vec.sources.original import decode_image
    from roadscene2vec.viz import draw_frame

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "graph.png"
        draw_frame(graph, path, node_kinds=config.node_kinds, relations=config.relations,
                   relation_colors=dict(config.relation_colors), ego_kind=config.ego_kind, layout="dot",
                   title=f"frame {graph.frame_index}: {graph.num_nodes} nodes, {graph.num_edges} edges")
        return _fit(decode_image(path))


def frame_picture(image: np.ndarray, detections: Detections, frame: Frame, graph: FrameGraph, bev, config,
                  lane_lines=None) -> np.ndarray:
    """The four panels of one frame, ``[2·360 + 4, 2·640 + 4, 3]`` uint8 BGR."""
    top = [_title(_fit(image), "input"), _title(detections_panel(image, detections), f"detections ({len(detections)})")]
    bottom = [_title(bev_panel(image, frame, bev, lane_lines), "bird's-eye projection"),
              _title(graph_panel(graph, config), "scene graph")]
    gap_v = np.full((PANEL_H, 4, 3), 255, dtype=np.uint8)
    rows = [np.concatenate([a, gap_v, b], axis=1) for a, b in (top, bottom)]
    return np.concatenate([rows[0], np.full((4, rows[0].shape[1], 3), 255, dtype=np.uint8), rows[1]], axis=0)


def write_animation(pictures: list[np.ndarray], path: str | Path, *, fps: float = 5.0, scale: float = 0.5) -> Path:
    """Write BGR pictures as an animated GIF (Pillow) or an MP4 (OpenCV), by ``path``'s suffix."""
    import cv2

    from roadscene2vec.errors import ConfigError
    from roadscene2vec.util.atomic import atomic_path

    path = Path(path)
    if not pictures:
        raise ConfigError(f"{path}: no frames to animate")
    small = [cv2.resize(p, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) for p in pictures]
    suffix = path.suffix.lower()
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            from PIL import Image

            frames = [Image.fromarray(p[:, :, ::-1]).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
                      for p in small]
            frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                           duration=int(1000 / fps), loop=0, optimize=True)
        elif suffix == ".mp4":
            h, w = small[0].shape[:2]
            writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
            if not writer.isOpened():
                raise ConfigError(f"{path}: OpenCV cannot write MP4 here; use a .gif")
            for p in small:
                writer.write(p)
            writer.release()
        else:
            raise ConfigError(f"{path}: expected a .gif or .mp4 file name")
    return path
