"""``rs2v app -i DATASET``: the browser app (clips, player, annotator, calibration, model view).

    rs2v app -i demo-output/data --store demo-output/store --checkpoint demo-output/run/best

Binds 127.0.0.1 by default. Another ``--host`` prints a warning and a token that every request
must then carry (the printed URL has it). Needs the extra ``roadscene2vec[web]``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import add_command


def register(app: typer.Typer) -> None:
    """Add the ``app`` command to ``app`` (``rs2v app DATASET`` is the old form of ``--input``)."""
    add_command(app, "app", serve_app, positional="--input", examples=(
        "rs2v app -i demo-output/data --store demo-output/store --checkpoint demo-output/run/best",
        "rs2v app -i data/ --host 0.0.0.0 --port 8080",
    ))


def serve_app(
    dataset: Annotated[Path, typer.Option("--input", "-i", help="Dataset folder (clip folders); the votes database is kept here.")],
    store: Annotated[Path | None, typer.Option("--store", help="Scene-graph store of the dataset (graphs, model view).")] = None,
    checkpoint: Annotated[Path | None, typer.Option("--checkpoint", help="Checkpoint or run folder for the model view.")] = None,
    host: Annotated[str, typer.Option("--host", help="Interface to bind; anything but loopback requires a token.")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", min=0, max=65535, help="TCP port.")] = 8765,
) -> None:
    """Serve the browser app: clips table, clip player, annotator, bird's-eye calibration, model view."""
    import secrets  # here, not at the top: every command imports this module (1.3 ms of start-up)

    from rich.console import Console

    from roadscene2vec.app import AppConfig, create_app, is_loopback
    from roadscene2vec.errors import RoadScene2VecError, require_module

    err = Console(stderr=True, soft_wrap=True)
    token = None if is_loopback(host) else secrets.token_urlsafe(24)
    try:
        uvicorn = require_module("uvicorn", "web")
        config = AppConfig(dataset=dataset, store=store, checkpoint=checkpoint, host=host, port=port, token=token)
        web_app = create_app(config)
    except RoadScene2VecError as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{port}/" + (f"?token={token}" if token else "")
    if token:
        err.print(f"[yellow]warning:[/yellow] serving on {host}, reachable from other machines; every request "
                  f"needs the token\n  token: {token}", highlight=False)
    Console().print(f"rs2v app: {url}  (Ctrl+C to stop)", highlight=False)
    uvicorn.run(web_app, host=host, port=port, log_level="warning")
