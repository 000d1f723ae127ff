"""Scene graphs and boxes of a clip as JSON for the player (read through the store's public API)."""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from roadscene2vec.store import SceneGraphStore

_CACHE_SIZE = 16


def _number(value: Any) -> float | None:
    value = float(value)
    return round(value, 3) if math.isfinite(value) else None


class GraphSource:
    """Frame graphs of a store, a few clips cached.

    Args:
        root: Store folder.
    """

    def __init__(self, root: Path) -> None:
        self.store = SceneGraphStore(root)
        self._cache: OrderedDict[str, Any] = OrderedDict()
        self._lock = threading.Lock()

    def vocabulary(self) -> dict[str, Any]:
        """Node kinds, relations and their colours."""
        ext = self.store.extraction
        return {"node_kinds": list(ext.node_kinds), "relations": list(ext.relations),
                "relation_colors": dict(ext.relation_colors)}

    def graphs(self, clip_id: str) -> Any | None:
        """The clip's ``GraphBatch``, ``None`` when the store does not have the clip."""
        if clip_id not in self.store:
            return None
        with self._lock:
            if clip_id in self._cache:
                self._cache.move_to_end(clip_id)
                return self._cache[clip_id]
        graphs = self.store.graphs(clip_id)
        with self._lock:
            self._cache[clip_id] = graphs
            while len(self._cache) > _CACHE_SIZE:
                self._cache.popitem(last=False)
        return graphs

    def frames(self, clip_id: str) -> list[int]:
        """Source frame numbers the store has graphs for."""
        graphs = self.graphs(clip_id)
        return [] if graphs is None else [int(f) for f in graphs.frame_index]

    def frame(self, clip_id: str, frame: int) -> dict[str, Any] | None:
        """Nodes (kind, ego-frame position [m], velocity [m/s]) and edges of one frame, or ``None``."""
        graphs = self.graphs(clip_id)
        if graphs is None:
            return None
        positions = [i for i, f in enumerate(graphs.frame_index) if int(f) == frame]
        if not positions:
            return None
        g = graphs.frame(positions[0])
        kinds, relations = self.store.node_kinds, self.store.relations
        colors = self.store.extraction.relation_colors
        values = g.node_values
        nodes = []
        names = {"x_m": "x_ego_m", "y_m": "y_ego_m", "vx_mps": "vx_ego_mps", "vy_mps": "vy_ego_mps",
                 "heading_rad": "heading_ego_rad", "distance_m": "distance_m"}
        for r, node_id in enumerate(g.node_ids):
            node = {"id": node_id, "kind": kinds[int(g.node_kind[r])]}
            node.update({key: _number(values[col][r]) if col in values else None for key, col in names.items()})
            nodes.append(node)
        edges = [{"source": int(s), "target": int(t), "relation": relations[int(k)],
                  "color": colors.get(relations[int(k)], "gray")}
                 for (s, t), k in zip(g.edge_index.T.tolist(), g.edge_type.tolist(), strict=True)]
        return {"frame": frame, "position": positions[0], "nodes": nodes, "edges": edges}


def boxes_json(folder: Path) -> dict[str, list[dict[str, Any]]]:
    """``rs2v/boxes.json`` of a clip as ``{frame: [{kind, actor_id, xyxy_px, occlusion}]}`` (``{}`` if none)."""
    from roadscene2vec.detect.boxes_sidecar import read_boxes

    boxes = read_boxes(folder) or {}
    return {str(frame): [{"kind": b.kind, "actor_id": b.actor_id, "xyxy_px": [round(v, 1) for v in b.xyxy_px],
                          "occlusion": round(b.occlusion, 3)} for b in items]
            for frame, items in sorted(boxes.items())}
