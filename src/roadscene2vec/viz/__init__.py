"""Pure renderers: data in, figure out."""

from roadscene2vec.viz.graph_draw import KIND_COLORS, draw_frame, frame_to_networkx, to_dot

__all__ = ["KIND_COLORS", "draw_frame", "frame_to_networkx", "to_dot"]
