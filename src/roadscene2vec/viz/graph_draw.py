"""Draw one frame's scene graph (Graphviz; matplotlib when ``dot`` is absent) or export it.

Pure renderer: a :class:`~roadscene2vec.types.graph.FrameGraph` and its vocabularies in, a file
out. Node colour = kind (the ego is highlighted), edge colour and label = relation (the
extraction config's colours), a legend lists the kinds and relations present, and parallel
edges of the multigraph are all drawn. Layouts: ``dot`` (layered: actors, lanes, road) or
``neato`` (actors pinned at their ego-frame positions, ego at the centre, forward up).
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types.graph import NODE_COLUMNS, FrameGraph
from roadscene2vec.util import atomic
from roadscene2vec.viz.figure import figure_bytes, new_figure

Layout = Literal["dot", "neato"]
IMAGE_FORMATS = ("png", "svg", "pdf")
EXPORT_FORMATS = ("graphml", "json", "dot")

#: Fill colour per common node kind; other kinds get colours of :data:`_PALETTE`.
KIND_COLORS: dict[str, str] = {
    "ego": "#ffd54f", "car": "#64b5f6", "truck": "#1976d2", "bus": "#4db6ac", "motorcycle": "#ba68c8",
    "bicycle": "#81c784", "pedestrian": "#ff8a65", "lane": "#e0e0e0", "road": "#9e9e9e",
    "light": "#fff176", "traffic_light": "#fff176", "sign": "#f48fb1", "traffic_sign": "#f48fb1",
}  # fmt: skip
_PALETTE = ("#a1887f", "#90a4ae", "#aed581", "#ce93d8", "#80deea", "#ffcc80", "#bcaaa4")
_EDGE_PALETTE = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666")
# neato: ego-frame metres per drawing inch; lateral spacing exaggerated so lanes stay apart.
_LONGITUDINAL_M_PER_IN = 6.0
_LATERAL_M_PER_IN = 1.5
_ROW_GAP_IN = 1.4


def kind_color(kind: str, index: int) -> str:
    """Fill colour of a node kind."""
    return KIND_COLORS.get(kind.lower(), _PALETTE[index % len(_PALETTE)])


def relation_color(relation: str, index: int, colors: Mapping[str, str] | None) -> str:
    """Edge colour of a relation (config colour, else a palette colour)."""
    return (colors or {}).get(relation) or _EDGE_PALETTE[index % len(_EDGE_PALETTE)]


def _value(graph: FrameGraph, name: str, row: int) -> float | None:
    v = float(graph.node_values[name][row])
    return None if math.isnan(v) else v


def frame_to_networkx(graph: FrameGraph, node_kinds: Sequence[str], relations: Sequence[str]) -> Any:
    """The frame as a ``networkx.MultiDiGraph`` (node attributes: kind, known kinematics).

    Nodes are keyed by node id; edge keys are the edge's row in the frame (so parallel edges stay).
    """
    import networkx as nx

    out = nx.MultiDiGraph(frame_index=graph.frame_index)
    for row, node_id in enumerate(graph.node_ids):
        attrs: dict[str, Any] = {"kind": node_kinds[int(graph.node_kind[row])], "row": row}
        for name in NODE_COLUMNS:
            value = _value(graph, name, row)
            if value is not None:
                attrs[name] = value
        out.add_node(node_id, **attrs)
    for k, (s, t, r) in enumerate(zip(*graph.edge_index.tolist(), graph.edge_type.tolist(), strict=True)):
        out.add_edge(graph.node_ids[s], graph.node_ids[t], key=k, relation=relations[r], relation_index=r)
    return out


def _node_label(graph: FrameGraph, row: int, kind: str) -> str:
    label = graph.node_ids[row]
    if kind != label and not label.startswith(kind):
        label += f"\n({kind})"
    distance = _value(graph, "distance_m", row)
    if distance is not None and distance > 0:
        label += f"\n{distance:.1f} m"
    return label


def _legend(kinds: list[tuple[str, str]], relations: list[tuple[str, str]]) -> str:
    rows = ['<TR><TD COLSPAN="2"><B>node kinds</B></TD></TR>']
    rows += [f'<TR><TD BGCOLOR="{c}" WIDTH="24"> </TD><TD ALIGN="LEFT">{html.escape(k)}</TD></TR>' for k, c in kinds]
    rows.append('<TR><TD COLSPAN="2"><B>relations</B></TD></TR>')
    rows += [
        f'<TR><TD><FONT COLOR="{c}"><B>&#8594;</B></FONT></TD><TD ALIGN="LEFT"><FONT COLOR="{c}">{html.escape(r)}</FONT></TD></TR>'
        for r, c in relations
    ]
    return '<<TABLE BORDER="1" CELLBORDER="0" CELLSPACING="2" CELLPADDING="2">' + "".join(rows) + "</TABLE>>"


# Graphviz reads colour names in the X11 scheme; these differ from matplotlib's (CSS) ones.
_X11 = {"green": "#00ff00", "purple": "#a020f0", "maroon": "#b03060", "gray": "#bebebe", "grey": "#bebebe"}


def _readable(color: str) -> str:
    """A darker shade of light colours, for text on white (``yellow`` labels are unreadable)."""
    from matplotlib import colors as mcolors

    try:
        r, g, b = mcolors.to_rgb(_X11.get(color.lower(), color))
    except ValueError:
        return color  # a Graphviz-only colour name: keep it
    if 0.299 * r + 0.587 * g + 0.114 * b < 0.55:
        return color
    return mcolors.to_hex((r * 0.55, g * 0.55, b * 0.55))


def _text_on(fill: str) -> str:
    """Black or white, whichever reads better on ``fill``."""
    from matplotlib import colors as mcolors

    try:
        r, g, b = mcolors.to_rgb(_X11.get(fill.lower(), fill))
    except ValueError:
        return "black"
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b >= 0.45 else "white"


def _neato_positions(graph: FrameGraph) -> dict[int, tuple[float, float]]:
    """Drawing position [in] per node row: actors at their ego-frame place (forward up, left
    left); nodes without a place (lanes, road) in rows below, under the nodes they connect to."""
    pos: dict[int, tuple[float, float]] = {}
    for row in range(graph.num_nodes):
        x, y = _value(graph, "x_ego_m", row), _value(graph, "y_ego_m", row)
        if x is not None and y is not None:
            pos[row] = (-y / _LATERAL_M_PER_IN, x / _LONGITUDINAL_M_PER_IN)
    neighbours: dict[int, set[int]] = {r: set() for r in range(graph.num_nodes)}
    for s, t in zip(*graph.edge_index.tolist(), strict=True):
        neighbours[s].add(t)
        neighbours[t].add(s)
    bottom = min((p[1] for p in pos.values()), default=0.0)
    level = 0
    while len(pos) < graph.num_nodes:
        level += 1
        placed = {
            r: float(np.mean([pos[n][0] for n in neighbours[r] if n in pos]))
            for r in range(graph.num_nodes)
            if r not in pos and any(n in pos for n in neighbours[r])
        }
        if not placed:  # isolated nodes: a last row
            placed = {r: 0.0 for r in range(graph.num_nodes) if r not in pos}
        y_row = bottom - level * _ROW_GAP_IN
        last = -math.inf
        for r, x in sorted(placed.items(), key=lambda item: (item[1], item[0])):
            x = max(x, last + 1.5)  # keep boxes of one row apart
            pos[r] = (x, y_row)
            last = x
    return pos


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def to_dot(
    graph: FrameGraph,
    *,
    node_kinds: Sequence[str],
    relations: Sequence[str],
    relation_colors: Mapping[str, str] | None = None,
    ego_kind: str = "ego",
    layout: Layout = "dot",
    title: str | None = None,
    node_colors: Mapping[int, str] | None = None,
    node_notes: Mapping[int, str] | None = None,
) -> str:
    """Graphviz source of the drawing (see the module docstring).

    ``node_colors`` (node row -> ``#rrggbb``) overrides the kind colour of those nodes (e.g.
    explanation scores) and ``node_notes`` (node row -> text) adds a line to their labels.
    """
    if layout not in ("dot", "neato"):
        raise ValidationError(f"layout: expected 'dot' or 'neato', found {layout!r}")
    lines = ["digraph frame {", f"  graph [layout={layout}, fontname=Helvetica, fontsize=16, labelloc=t, nodesep=0.5, ranksep=0.9,"]
    lines.append(f"         label={_quote(title or f'frame {graph.frame_index}')}, splines=true, overlap=false, outputorder=edgesfirst];")
    lines.append("  node [fontname=Helvetica, fontsize=11, style=filled, penwidth=1.2];")
    lines.append("  edge [fontname=Helvetica, fontsize=9, arrowsize=0.7];")
    present_kinds: dict[str, str] = {}
    positions = _neato_positions(graph) if layout == "neato" else {}
    for row, node_id in enumerate(graph.node_ids):
        k = int(graph.node_kind[row])
        kind = node_kinds[k]
        color = present_kinds.setdefault(kind, kind_color(kind, k))
        label = _node_label(graph, row, kind) + (f"\n{node_notes[row]}" if node_notes and row in node_notes else "")
        fill = (node_colors or {}).get(row, color)
        attrs = {"label": _quote(label), "fillcolor": _quote(fill)}
        if fill != color:
            attrs["fontcolor"] = _quote(_text_on(fill))
        is_ego = kind == ego_kind or node_id == "ego"
        if is_ego:
            attrs.update(shape="doubleoctagon", penwidth="3", color='"#c62828"', fontsize="13")
        elif kind.lower() in ("lane", "road"):
            attrs.update(shape="box", style='"filled,rounded"')
        else:
            attrs.update(shape="ellipse")
        if layout == "neato":
            attrs["pos"] = _quote(f"{positions[row][0]:.3f},{positions[row][1]:.3f}!")
        lines.append(f"  n{row} [{', '.join(f'{a}={v}' for a, v in attrs.items())}];")
    present_relations: dict[str, str] = {}
    for s, t, r in zip(*graph.edge_index.tolist(), graph.edge_type.tolist(), strict=True):
        relation = relations[r]
        color = present_relations.setdefault(relation, relation_color(relation, r, relation_colors))
        lines.append(
            f"  n{s} -> n{t} [label={_quote(relation)}, color={_quote(color)}, fontcolor={_quote(_readable(color))}, penwidth=1.4];"
        )
    legend = _legend(list(present_kinds.items()), [(r, _readable(c)) for r, c in present_relations.items()])
    pin = ""
    if positions:
        right = max(p[0] for p in positions.values()) + 2.5
        top = max(p[1] for p in positions.values())
        pin = f', pos="{right:.3f},{top:.3f}!"'
    lines.append(f"  legend [shape=plaintext, style=solid{pin}, label={legend}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw_frame(
    graph: FrameGraph,
    out: str | Path,
    *,
    node_kinds: Sequence[str],
    relations: Sequence[str],
    relation_colors: Mapping[str, str] | None = None,
    ego_kind: str = "ego",
    layout: Layout = "dot",
    title: str | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Draw or export one frame graph; the format follows ``out``'s suffix.

    Args:
        graph: The frame.
        out: ``.png``/``.svg``/``.pdf`` (drawing), ``.graphml``/``.json`` (networkx export) or
            ``.dot`` (Graphviz source).
        node_kinds, relations: Vocabularies (``node_kind`` / ``edge_type`` index them).
        relation_colors: Colour per relation (Graphviz colour names or ``#rrggbb``).
        ego_kind: Kind drawn highlighted.
        layout: ``"dot"`` or ``"neato"``.
        title: Title of the drawing.
        metadata: Graph-level attributes of the exports (clip id, store...).

    Returns:
        ``out``.

    Raises:
        ValidationError: Unknown suffix or layout.
    """
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in IMAGE_FORMATS + EXPORT_FORMATS:
        allowed = ", ".join(f".{f}" for f in IMAGE_FORMATS + EXPORT_FORMATS)
        raise ValidationError(f"{out}: expected a file name ending in one of {allowed}; found {out.suffix or 'no suffix'!r}")
    if fmt in ("graphml", "json"):
        _export(graph, out, fmt, node_kinds, relations, metadata or {})
        return out
    source = to_dot(graph, layout=layout, title=title, node_kinds=node_kinds, relations=relations,
                    relation_colors=relation_colors, ego_kind=ego_kind)
    if fmt == "dot":
        atomic.write_text(out, source)
        return out
    import graphviz

    try:
        data = graphviz.Source(source, engine=layout).pipe(format=fmt)
    except graphviz.ExecutableNotFound:
        data = _matplotlib(graph, fmt, title=title, node_kinds=node_kinds, relations=relations,
                           relation_colors=relation_colors, ego_kind=ego_kind)
    atomic.write_bytes(out, data)
    return out


def _export(graph: FrameGraph, out: Path, fmt: str, node_kinds, relations, metadata: Mapping[str, Any]) -> None:
    import networkx as nx

    g = frame_to_networkx(graph, node_kinds, relations)
    g.graph.update({k: v for k, v in metadata.items() if isinstance(v, str | int | float | bool)})
    if fmt == "json":
        data = nx.node_link_data(g, edges="edges")
        data["graph"].update(node_kinds=list(node_kinds), relations=list(relations))
        atomic.write_json(out, data)
    else:
        with atomic.atomic_path(out) as tmp:
            nx.write_graphml(g, tmp)


def _matplotlib(graph: FrameGraph, fmt: str, *, node_kinds, relations, relation_colors, ego_kind, title) -> bytes:
    """Fallback drawing without Graphviz: networkx layout, curved parallel edges, legend."""
    import networkx as nx
    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    g = nx.MultiDiGraph()
    g.add_nodes_from(range(graph.num_nodes))
    pos = nx.kamada_kawai_layout(nx.Graph(list(zip(*graph.edge_index.tolist(), strict=True))) if graph.num_edges else g)
    pos = {n: pos.get(n, np.zeros(2)) for n in range(graph.num_nodes)}
    fig, ax = new_figure(10, 8)
    kinds = [node_kinds[int(k)] for k in graph.node_kind]
    colors = [kind_color(k, int(i)) for k, i in zip(kinds, graph.node_kind, strict=True)]
    edgecolors = ["#c62828" if k == ego_kind else "#424242" for k in kinds]
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color=colors, edgecolors=edgecolors, node_size=1400,
                           linewidths=[3 if k == ego_kind else 1 for k in kinds])  # fmt: skip
    nx.draw_networkx_labels(g, pos, {i: _node_label(graph, i, k) for i, k in enumerate(kinds)}, ax=ax, font_size=8)
    seen: dict[tuple[int, int], int] = {}
    used: dict[str, str] = {}
    for s, t, r in zip(*graph.edge_index.tolist(), graph.edge_type.tolist(), strict=True):
        n = seen[(s, t)] = seen.get((s, t), -1) + 1  # parallel edges get increasing curvature
        color = used.setdefault(relations[r], relation_color(relations[r], r, relation_colors))
        rad = 0.12 + 0.12 * n
        ax.annotate("", xy=pos[t], xytext=pos[s],
                    arrowprops=dict(arrowstyle="-|>", color=color, shrinkA=20, shrinkB=20,
                                    connectionstyle=f"arc3,rad={rad}"))  # fmt: skip
        (x1, y1), (x2, y2) = pos[s], pos[t]
        # Label on the arc: matplotlib's arc3 control point is mid + rad * (dy, -dx); the curve
        # passes halfway to it, so opposite and parallel edges get separate labels.
        lx, ly = (x1 + x2) / 2 + 0.5 * rad * (y2 - y1), (y1 + y2) / 2 - 0.5 * rad * (x2 - x1)
        ax.text(lx, ly, relations[r], color=_readable(color), fontsize=7, ha="center", va="center",
                bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.7))  # fmt: skip
    handles: list[Artist] = [Patch(facecolor=kind_color(k, node_kinds.index(k)), edgecolor="#424242", label=k) for k in dict.fromkeys(kinds)]
    handles += [Line2D([0], [0], color=c, lw=2, label=r) for r, c in used.items()]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, title="kinds / relations")
    ax.set_title(title or f"frame {graph.frame_index}")
    ax.axis("off")
    return figure_bytes(fig, fmt)

