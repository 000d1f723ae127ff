"""Scene graphs as notebook objects: a clip's graphs with their vocabularies, one frame, a picture."""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from roadscene2vec.types.graph import FrameGraph, GraphBatch
from roadscene2vec.util import atomic


@dataclass(frozen=True, eq=False)
class Picture:
    """An image (PNG or SVG bytes); Jupyter shows it inline.

    Attributes:
        data: The encoded image.
        format: ``"png"`` or ``"svg"``.
    """

    data: bytes
    format: str = "png"

    def save(self, path: str | Path) -> Path:
        """Write the image (atomically) and return the path."""
        atomic.write_bytes(path, self.data)
        return Path(path)

    def _repr_png_(self) -> bytes | None:
        return self.data if self.format == "png" else None

    def _repr_svg_(self) -> str | None:
        return self.data.decode("utf-8") if self.format == "svg" else None


@dataclass(frozen=True, eq=False)
class FrameScene:
    """One frame's scene graph with the vocabularies needed to read and draw it.

    Attributes:
        graph: The frame graph (nodes, kinds, ego-frame values [m, m/s, rad], typed edges).
        node_kinds: Node vocabulary (``graph.node_kind`` indexes it).
        relations: Relation vocabulary (``graph.edge_type`` indexes it).
        relation_colors: Drawing colour per relation.
        clip_id: The clip it belongs to.
    """

    graph: FrameGraph
    node_kinds: tuple[str, ...]
    relations: tuple[str, ...]
    relation_colors: Mapping[str, str] = field(default_factory=dict)
    clip_id: str = ""

    @property
    def frame_index(self) -> int:
        """Source frame number."""
        return self.graph.frame_index

    def edges(self) -> list[tuple[str, str, str]]:
        """``(source id, relation, target id)`` of every edge, in edge order."""
        ids = self.graph.node_ids
        return [(ids[s], self.relations[r], ids[t])
                for s, t, r in zip(*self.graph.edge_index.tolist(), self.graph.edge_type.tolist(), strict=True)]

    def to_networkx(self) -> Any:
        """The frame as a ``networkx.MultiDiGraph``."""
        from roadscene2vec.viz.graph_draw import frame_to_networkx

        return frame_to_networkx(self.graph, self.node_kinds, self.relations)

    def draw(self, out: str | Path | None = None, *, layout: Literal["dot", "neato"] = "dot") -> Picture:
        """A drawing of the frame (see ``rs2v graph``); also written to ``out`` if given."""
        from roadscene2vec.viz.graph_draw import draw_frame

        fmt = "png" if out is None else Path(out).suffix.lower().lstrip(".")
        with tempfile.TemporaryDirectory(prefix="rs2v-draw-") as tmp:
            path = draw_frame(self.graph, Path(tmp) / f"frame.{fmt}", node_kinds=self.node_kinds,
                              relations=self.relations, relation_colors=self.relation_colors, layout=layout,
                              title=f"{self.clip_id} frame {self.frame_index}".strip())
            picture = Picture(path.read_bytes(), fmt)
        if out is not None:
            picture.save(out)
        return picture

    def _repr_png_(self) -> bytes:
        return self.draw().data

    def __repr__(self) -> str:
        return (f"FrameScene(clip={self.clip_id!r}, frame={self.frame_index}, nodes={self.graph.num_nodes}, "
                f"edges={self.graph.num_edges})")


@dataclass(frozen=True, eq=False)
class ClipScene:
    """The scene graphs of one clip (what :func:`roadscene2vec.extract` returns).

    Attributes:
        clip_id: Clip id.
        graphs: The frame graphs, concatenated (``types.graph.GraphBatch``).
        node_kinds, relations, relation_colors: Vocabularies of the extraction config.
        config: The ``ExtractionConfig`` used (``None`` when read from a store).
    """

    clip_id: str
    graphs: GraphBatch
    node_kinds: tuple[str, ...]
    relations: tuple[str, ...]
    relation_colors: Mapping[str, str] = field(default_factory=dict)
    config: Any = None

    @property
    def num_frames(self) -> int:
        """Number of frame graphs."""
        return self.graphs.num_frames

    @property
    def frame_index(self) -> list[int]:
        """Source frame numbers, in order."""
        return self.graphs.frame_index.tolist()

    def __len__(self) -> int:
        return self.num_frames

    def frame(self, position: int | None = None, *, frame_index: int | None = None) -> FrameScene:
        """One frame, by 0-based position (negative counts from the end) or by source frame number.

        Raises:
            IndexError: No such position or frame (the message gives the range).
        """
        if (position is None) == (frame_index is None):
            raise ValueError("frame: give exactly one of position and frame_index")
        if frame_index is not None:
            if frame_index not in self.frame_index:
                raise IndexError(f"clip {self.clip_id!r} has no frame {frame_index}; frames "
                                 f"{self.frame_index[0]}..{self.frame_index[-1]}")
            position = self.frame_index.index(frame_index)
        assert position is not None  # one of the two was given (checked above)
        n = self.num_frames
        if not -n <= position < n:
            raise IndexError(f"clip {self.clip_id!r}: position {position} outside 0..{n - 1}")
        return FrameScene(self.graphs.frame(position % n), self.node_kinds, self.relations,
                          self.relation_colors, self.clip_id)

    def __iter__(self) -> Iterator[FrameScene]:
        return (self.frame(i) for i in range(self.num_frames))

    def __repr__(self) -> str:
        nodes, edges = int(self.graphs.node_ptr[-1]), int(self.graphs.edge_ptr[-1])
        return f"ClipScene(clip={self.clip_id!r}, frames={self.num_frames}, nodes={nodes}, edges={edges})"
