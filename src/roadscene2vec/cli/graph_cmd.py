"""``rs2v graph -i STORE --clip ID --frame K -o f.png``: draw or export one frame's scene graph."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import Layout, add_command

EXAMPLES = (
    "rs2v graph -i store/ --clip 3_urban --frame 40 -o frame.png",
    "rs2v graph -i store/ --position 0 --layout neato -o frame.svg",
    "rs2v graph -i store/ --clip 3_urban -o frame.graphml",
)


def register(app: typer.Typer) -> None:
    """Add the ``graph`` command to ``app`` (``rs2v graph STORE`` is the old form of ``--input``)."""
    add_command(app, "graph", graph, examples=EXAMPLES, positional="--input")


def graph(
    store_root: Annotated[Path, typer.Option("--input", "-i", help="Scene-graph store written by `rs2v extract`.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output: .png, .svg, .pdf (drawing), .graphml, .json (export) or .dot.")],
    clip: Annotated[str | None, typer.Option("--clip", help="Clip id.", show_default="the store's first clip")] = None,
    frame: Annotated[int | None, typer.Option("--frame", help="Source frame number (as stored).")] = None,
    position: Annotated[int | None, typer.Option("--position", help="Or: 0-based position among the clip's kept frames.")] = None,
    layout: Annotated[Layout, typer.Option("--layout", help="dot (layered) or neato (actors at their positions).")] = "dot",
) -> None:
    """Draw one frame of a stored clip (Graphviz) or export it (GraphML / JSON via networkx)."""
    from rich.console import Console

    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.store import SceneGraphStore
    from roadscene2vec.viz import draw_frame

    err = Console(stderr=True, soft_wrap=True)
    try:
        if frame is not None and position is not None:
            raise typer.BadParameter("give --frame or --position, not both")
        store = SceneGraphStore(store_root)
        if clip is None:
            if not store.clip_ids:
                raise KeyError(f"{store_root}: the store holds no clips")
            clip = store.clip_ids[0]
        stored = store.clip(clip)
        frames = stored.graphs.frame_index.tolist()
        if frame is None and position is None:
            position = 0
        if position is None:
            frame_graph = store.frame_graph(clip, frame_index=frame)
            position = frames.index(frame)
        else:
            frame_graph = store.frame_graph(clip, position=position)
        record = stored.record
        labels = record.labels
        risk = "unrated" if labels.risky is None else ("risky" if labels.risky else "safe")
        title = (
            f"clip {clip} · frame {frame_graph.frame_index} ({position + 1}/{len(frames)}, "
            f"t = {stored.timestamps_s[position]:.2f} s) · {risk}"
        )
        if labels.collision_frame is not None:
            title += f" · collision at frame {labels.collision_frame}"
        info = store.extraction
        path = draw_frame(
            frame_graph,
            out,
            node_kinds=info.node_kinds,
            relations=info.relations,
            relation_colors=info.relation_colors,
            ego_kind=str(info.config.get("ego_kind", "ego")),
            layout=layout,
            title=title,
            metadata={"clip_id": clip, "frame_index": frame_graph.frame_index, "store": str(store_root)},
        )
    except (RoadScene2VecError, OSError, KeyError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        err.print(f"[red]error:[/red] {message}", highlight=False)
        raise typer.Exit(code=2) from None
    typer.echo(f"wrote {path} ({frame_graph.num_nodes} nodes, {frame_graph.num_edges} edges)")
