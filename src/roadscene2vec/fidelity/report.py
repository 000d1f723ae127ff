"""How faithful image extraction is: compare its graphs with the ground-truth graphs of the same frames.

Per frame:

1. **Reference**: the ground-truth frame restricted to what the camera can see - actors, lights
   and signs with a ground-truth box that is less than ``max_occlusion`` hidden, at most
   ``max_truncation`` outside the image and at least ``min_box_px`` large, within the
   placement's ``max_distance_m`` - extracted with the same config. (Objects behind the ego, or
   hidden, cannot be asked of a camera.)
2. **Matching**: detections are matched to ground-truth boxes greedily by score at IoU >= 0.5.
   The frames of a clip are then placed together, as image extraction does (tracking and
   smoothing see the boxes only; the matched ids just name the nodes).
   A matched detection takes the actor's id, so its node id equals the reference's when the kind
   is right. A detection matching a box outside the reference (hidden or tiny) is ignored, as
   KITTI's "don't care" regions; the rest are false positives.
3. **Nodes**: recall and precision by kind (lanes and the road excluded); position error [m] of
   matched nodes, by the ground-truth distance band.
4. **Edges**: lane nodes are renamed by their offset from the ego's lane (``lane+1`` = one to the
   right), because the reference numbers the source's lanes and image extraction infers lanes
   around the ego; ``lane isIn road`` edges are structural and left out. Precision, recall and
   F1 of the ``(source, relation, target)`` triples, by relation and overall (micro).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from roadscene2vec.detect.box_matching import match_boxes
from roadscene2vec.detect.boxes_sidecar import BoxRecord
from roadscene2vec.detect.data import keep_box
from roadscene2vec.detect.detections import Detections
from roadscene2vec.types import Frame
from roadscene2vec.types.graph import FrameGraph

#: Upper bounds [m] of the position-error distance bands (the last band is open).
DISTANCE_BANDS_M: tuple[float, ...] = (10.0, 20.0, 40.0, 70.0)


def reference_frame(frame: Frame, visible_ids: Iterable[str], max_distance_m: float = float("inf")) -> Frame:
    """``frame`` with only the actors, lights and signs in ``visible_ids`` within ``max_distance_m``
    of the ego (the ego and the lanes are kept)."""
    ex, ey = frame.ego.position_m[:2]
    where = {a.actor_id: a.position_m for a in frame.actors}
    where.update({x.light_id: x.position_m for x in frame.lights})
    where.update({x.sign_id: x.position_m for x in frame.signs})
    ids = {i for i in visible_ids if i in where and np.hypot(where[i][0] - ex, where[i][1] - ey) <= max_distance_m}
    return replace(
        frame,
        actors=tuple(a for a in frame.actors if a.actor_id in ids),
        lights=tuple(x for x in frame.lights if x.light_id in ids),
        signs=tuple(x for x in frame.signs if x.sign_id in ids),
    )


def ego_lanes(extractor, frames: Sequence[Frame]) -> np.ndarray:
    """Row of the ego's (primary) lane among each frame's lane nodes, int64 ``[F]`` (-1 none)."""
    from roadscene2vec.extract.relations import assign_lanes

    if not frames:
        return np.zeros(0, dtype=np.int64)
    return assign_lanes(extractor.batch(frames), extractor.config, extractor.tables).primary[:, 0]


def canonical_edges(graph: FrameGraph, ego_lane: int, relations: Sequence[str], lane_kind: int,
                    road_kind: int, in_rel: int) -> set[tuple[str, str, str]]:
    """Edge triples with lanes named by their offset from the ego's lane (see the module docstring)."""
    names = list(graph.node_ids)
    kinds = graph.node_kind
    lane_rows = np.flatnonzero(kinds == lane_kind)
    for order, row in enumerate(lane_rows.tolist()):
        offset = order - ego_lane if ego_lane >= 0 else order
        names[row] = f"lane{offset:+d}" if ego_lane >= 0 else f"lane?{order}"
    out = set()
    src, dst = graph.edge_index
    for s, t, r in zip(src.tolist(), dst.tolist(), graph.edge_type.tolist(), strict=True):
        if r == in_rel and kinds[s] == lane_kind and kinds[t] == road_kind:
            continue
        out.add((names[s], relations[r], names[t]))
    return out


#: Summary rows of :meth:`FidelityReport.edge_scores` besides the relations and ``"all"``; they
#: split "all" in three. The ego's own lane edge (``ego isIn lane+0``) comes first: lanes are
#: named by their offset from the ego's lane, so it is right whenever the ego is in a lane at
#: all, and its share (one edge per frame) would hide how the informative edges fare.
PAIR_GROUPS = ("all: ego's lane", "all: ego, other", "all: between others")


def _pair_group(edge: tuple[str, str, str]) -> str:
    """The :data:`PAIR_GROUPS` row of an edge triple ``(subject, relation, object)``."""
    if edge[0] == "ego" and edge[2] == "lane+0":
        return PAIR_GROUPS[0]
    return PAIR_GROUPS[1] if "ego" in (edge[0], edge[2]) else PAIR_GROUPS[2]


@dataclass
class FidelityReport:
    """Accumulated counts (add frames with :meth:`add_frame`).

    Attributes:
        detector: Name of the detector.
        frames: Frames compared.
        node_tp: Matched nodes with the right kind, by kind.
        node_gt: Reference nodes, by kind.
        node_pred: Predicted nodes (ignored ones excluded), by kind.
        position_errors_m: Per distance band label, the errors [m] of matched nodes.
        edge_tp, edge_gt, edge_pred: Edge triple counts, by relation.
        pair_tp, pair_gt, pair_pred: The same, by :data:`PAIR_GROUPS` (the ego's own lane edge,
            the ego's other edges, which risk depends on most, and edges between two other nodes).
        ego_lane_right: Frames whose ego lane, counted from the left, is the reference's (the
            edges name lanes relative to the ego, so this is where the absolute lane is checked).
        lane_count_right: Frames with the reference's number of lanes.
    """

    detector: str
    frames: int = 0
    node_tp: Counter = field(default_factory=Counter)
    node_gt: Counter = field(default_factory=Counter)
    node_pred: Counter = field(default_factory=Counter)
    position_errors_m: dict[str, list[float]] = field(default_factory=dict)
    edge_tp: Counter = field(default_factory=Counter)
    edge_gt: Counter = field(default_factory=Counter)
    edge_pred: Counter = field(default_factory=Counter)
    pair_tp: Counter = field(default_factory=Counter)
    pair_gt: Counter = field(default_factory=Counter)
    pair_pred: Counter = field(default_factory=Counter)
    ego_lane_right: int = 0
    lane_count_right: int = 0

    @staticmethod
    def band(distance_m: float) -> str:
        """Label of the distance band of ``distance_m``."""
        lo = 0.0
        for hi in DISTANCE_BANDS_M:
            if distance_m < hi:
                return f"{lo:g}-{hi:g} m"
            lo = hi
        return f">={lo:g} m"

    def add_nodes(self, truth: FrameGraph, pred: FrameGraph, kind_names: Sequence[str], actor_kinds: set[int]) -> None:
        """Count the nodes of one frame (actors, lights and signs; not the ego, lanes, road)."""
        t_rows = {n: i for i, n in enumerate(truth.node_ids) if int(truth.node_kind[i]) in actor_kinds}
        p_rows = {n: i for i, n in enumerate(pred.node_ids) if int(pred.node_kind[i]) in actor_kinds}
        self.node_gt.update(kind_names[int(truth.node_kind[i])] for i in t_rows.values())
        self.node_pred.update(kind_names[int(pred.node_kind[i])] for i in p_rows.values())
        for name in t_rows.keys() & p_rows.keys():
            i, j = t_rows[name], p_rows[name]
            self.node_tp[kind_names[int(truth.node_kind[i])]] += 1
            tx, ty = truth.node_values["x_ego_m"][i], truth.node_values["y_ego_m"][i]
            px, py = pred.node_values["x_ego_m"][j], pred.node_values["y_ego_m"][j]
            error = float(np.hypot(tx - px, ty - py))
            self.position_errors_m.setdefault(self.band(float(np.hypot(tx, ty))), []).append(error)

    def add_edges(self, truth: set[tuple[str, str, str]], pred: set[tuple[str, str, str]]) -> None:
        """Count the edge triples of one frame."""
        self.edge_gt.update(r for _, r, _ in truth)
        self.edge_pred.update(r for _, r, _ in pred)
        self.edge_tp.update(r for _, r, _ in truth & pred)
        self.pair_gt.update(_pair_group(e) for e in truth)
        self.pair_pred.update(_pair_group(e) for e in pred)
        self.pair_tp.update(_pair_group(e) for e in truth & pred)

    def add_lanes(self, truth_ego_lane: int, pred_ego_lane: int, truth_lanes: int, pred_lanes: int) -> None:
        """Count one frame's ego lane (index from the left, -1 none) and lane count."""
        self.ego_lane_right += int(truth_ego_lane >= 0 and truth_ego_lane == pred_ego_lane)
        self.lane_count_right += int(truth_lanes == pred_lanes)

    # ------------------------------------------------------------------ summaries
    @staticmethod
    def prf(tp: int, gt: int, pred: int) -> tuple[float, float, float]:
        """``(precision, recall, F1)``; NaN where undefined."""
        p = tp / pred if pred else float("nan")
        r = tp / gt if gt else float("nan")
        f = 2 * p * r / (p + r) if pred and gt and (p + r) > 0 else (0.0 if pred and gt else float("nan"))
        return p, r, f

    def edge_scores(self) -> dict[str, tuple[float, float, float, int]]:
        """Per relation (and ``"all"``): precision, recall, F1, reference count."""
        rels = sorted(set(self.edge_gt) | set(self.edge_pred))
        out = {r: (*self.prf(self.edge_tp[r], self.edge_gt[r], self.edge_pred[r]), self.edge_gt[r]) for r in rels}
        tp, gt, pr = sum(self.edge_tp.values()), sum(self.edge_gt.values()), sum(self.edge_pred.values())
        out["all"] = (*self.prf(tp, gt, pr), gt)
        for group in PAIR_GROUPS:
            out[group] = (*self.prf(self.pair_tp[group], self.pair_gt[group], self.pair_pred[group]), self.pair_gt[group])
        return out

    def node_scores(self) -> dict[str, tuple[float, float, int]]:
        """Per kind (and ``"all"``): precision, recall, reference count."""
        kinds = sorted(set(self.node_gt) | set(self.node_pred))
        out = {k: (*self.prf(self.node_tp[k], self.node_gt[k], self.node_pred[k])[:2], self.node_gt[k]) for k in kinds}
        tp, gt, pr = sum(self.node_tp.values()), sum(self.node_gt.values()), sum(self.node_pred.values())
        out["all"] = (*self.prf(tp, gt, pr)[:2], gt)
        return out

    def position_scores(self) -> dict[str, tuple[float, float, int]]:
        """Per distance band: median and 90th-percentile error [m], count."""
        def key(label: str) -> float:
            return float(label.lstrip(">=").split("-")[0].split(" ")[0])

        return {b: (float(np.median(v)), float(np.percentile(v, 90)), len(v))
                for b, v in sorted(self.position_errors_m.items(), key=lambda kv: key(kv[0]))}

    def to_json(self) -> dict:
        """JSON-compatible summary (NaN written as ``null``)."""
        def clean(values):
            return [None if isinstance(v, float) and not np.isfinite(v) else v for v in values]

        return {
            "detector": self.detector,
            "frames": self.frames,
            "nodes": {k: dict(zip(("precision", "recall", "count"), clean(v), strict=True))
                      for k, v in self.node_scores().items()},
            "position_error_m": {k: dict(zip(("median", "p90", "count"), clean(v), strict=True))
                                 for k, v in self.position_scores().items()},
            "edges": {k: dict(zip(("precision", "recall", "f1", "count"), clean(v), strict=True))
                      for k, v in self.edge_scores().items()},
            "lanes": {"ego_lane_from_left_accuracy": self.ego_lane_right / self.frames if self.frames else None,
                      "lane_count_accuracy": self.lane_count_right / self.frames if self.frames else None},
        }


@dataclass(frozen=True, slots=True, eq=False)
class FidelityFrame:
    """One frame to compare: ground truth and what the detector saw.

    Attributes:
        truth: The ground-truth frame (world frame, all actors).
        boxes: Its ground-truth boxes.
        detections: The detections of its image (ids not needed).
        lane_lines: Lane lines found in its image, if looked for.
    """

    truth: Frame
    boxes: tuple[BoxRecord, ...]
    detections: Detections
    lane_lines: object | None = None


def evaluate_frames(items: Sequence[FidelityFrame], bev, extractor, report: FidelityReport, *,
                    to_frames_config=None, max_occlusion: float = 0.5, max_truncation: float = 0.8,
                    min_box_px: float = 4.0, iou_threshold: float = 0.5) -> FidelityReport:
    """Add the comparison of ``items`` (one clip, usually) to ``report``."""
    from roadscene2vec.detect.detections import DETECTION_KINDS
    from roadscene2vec.images.to_frames import ToFramesConfig, detections_to_frames

    to_frames_config = to_frames_config or ToFramesConfig()
    config = extractor.config
    refs, named = [], []
    for item in items:
        visible = [b for b in item.boxes if keep_box(b.kind, b.xyxy_px, b.occlusion, kinds=DETECTION_KINDS,
                                                     min_box_px=min_box_px, max_occlusion=max_occlusion,
                                                     truncation=b.truncation, max_truncation=max_truncation)]
        visible_ids = {b.actor_id for b in visible}
        match = match_boxes(item.detections, list(item.boxes), iou_threshold)
        keep, ids = [], []
        for d, g in enumerate(match.tolist()):
            if g >= 0 and item.boxes[g].actor_id not in visible_ids:
                continue  # matched something the reference does not ask for: don't care
            keep.append(d)
            ids.append(item.boxes[g].actor_id if g >= 0 else f"fp{d}")
        dets = item.detections.select(np.array(keep, dtype=np.int64))
        named.append(replace(dets, ids=tuple(ids)))
        refs.append(reference_frame(item.truth, visible_ids, to_frames_config.max_distance_m))
    if not refs:
        return report
    # The whole clip at once, as image extraction does (tracks, smoothing); the ids only name nodes.
    preds = detections_to_frames(named, bev, [i.truth.frame_index for i in items], [i.truth.timestamp_s for i in items],
                                 to_frames_config, [i.lane_lines for i in items])
    truth_graphs = extractor.extract_frames(refs).to_frame_graphs()
    pred_graphs = extractor.extract_frames(preds).to_frame_graphs()
    truth_lanes, pred_lanes = ego_lanes(extractor, refs), ego_lanes(extractor, preds)
    kinds = list(config.node_kinds)
    skip = {config.kind_index(k) for k in (config.ego_kind, config.lane_kind, config.road_kind)}
    actor_kinds = set(range(len(kinds))) - skip
    lane, road = config.kind_index(config.lane_kind), config.kind_index(config.road_kind)
    in_rel = config.relation_index(config.lanes.relation)
    for k, (tg, pg) in enumerate(zip(truth_graphs, pred_graphs, strict=True)):
        report.frames += 1
        report.add_nodes(tg, pg, kinds, actor_kinds)
        report.add_edges(canonical_edges(tg, int(truth_lanes[k]), config.relations, lane, road, in_rel),
                         canonical_edges(pg, int(pred_lanes[k]), config.relations, lane, road, in_rel))
        report.add_lanes(int(truth_lanes[k]), int(pred_lanes[k]), int((tg.node_kind == lane).sum()),
                         int((pg.node_kind == lane).sum()))
    return report
