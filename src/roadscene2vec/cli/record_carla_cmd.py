"""``rs2v record-carla``: record lane-change clips from a running CARLA 0.9.16 server.

The live-server path is untested here (no CARLA server can run on the development machines);
without a server the command fails within ``--timeout-s`` and says what to start.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import add_command

EXAMPLES = (
    "rs2v record-carla -o carla-data/ --clips 10 --town Town04",
    "rs2v record-carla -o carla-data/ --host 10.0.0.5 --port 2000 --no-images",
)


def register(app: typer.Typer) -> None:
    """Add the ``record-carla`` command to ``app``."""
    add_command(app, "record-carla", record_carla, examples=EXAMPLES)


def _split(text: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in text.split(",") if p.strip())


def _pair(text: str, option: str) -> tuple[float, float]:
    """``"MIN,MAX"`` -> two floats."""
    parts = _split(text)
    try:
        low, high = (float(p) for p in parts)
    except ValueError as exc:
        raise typer.BadParameter(f"expected MIN,MAX (two numbers), found {text!r}", param_hint=option) from exc
    return low, high


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise typer.BadParameter(f"expected WIDTHxHEIGHT such as 1280x720, found {text!r}") from exc
    return w, h


def record_carla(
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Dataset folder to write clips into (created if missing).")
    ],
    host: Annotated[str, typer.Option("--host", help="CARLA server host.")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", min=0, max=65535, help="CARLA server RPC port.")] = 2000,
    clips: Annotated[int, typer.Option("--clips", min=0, help="Number of clips to record.")] = 1,
    town: Annotated[
        str, typer.Option("--town", help="Map to record on (loaded if another is running).")
    ] = "Town04",
    npcs: Annotated[int, typer.Option("--npcs", help="Autopilot vehicles per clip.")] = 30,
    pedestrians: Annotated[int, typer.Option("--pedestrians", help="Walkers per clip.")] = 20,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of every random choice.")] = 0,
    timeout_s: Annotated[float, typer.Option("--timeout-s", help="Connection and call timeout (s).")] = 5.0,
    tm_port: Annotated[int, typer.Option("--tm-port", min=0, max=65535, help="Traffic Manager port.")] = 8000,
    fps: Annotated[float, typer.Option("--fps", help="Simulation and recording rate (Hz).")] = 20.0,
    seconds: Annotated[float, typer.Option("--seconds", help="Longest clip (s).")] = 10.0,
    weather: Annotated[
        str, typer.Option("--weather", help="Comma-separated weather presets.", show_default="the original's 14")
    ] = "",
    speed_difference: Annotated[
        str, typer.Option("--speed-difference", help="NPC speed difference range MIN,MAX (%).")
    ] = "-20,30",
    following_distance: Annotated[
        str, typer.Option("--following-distance", help="NPC following distance range MIN,MAX (m).")
    ] = "0.5,50",
    ignore_lights: Annotated[
        float, typer.Option("--ignore-lights", help="Share of red lights NPCs run (%).")
    ] = 0.0,
    ego_ignore_vehicles: Annotated[
        float,
        typer.Option(
            "--ego-ignore-vehicles", help="Share of vehicles the ego ignores, % (provokes collisions)."
        ),
    ] = 0.0,
    image_size: Annotated[
        str, typer.Option("--image-size", help="Camera image size WIDTHxHEIGHT (px).")
    ] = "1280x720",
    no_images: Annotated[bool, typer.Option("--no-images", help="Do not attach the camera.")] = False,
    all_vehicles: Annotated[
        bool, typer.Option("--all-vehicles", help="Also spawn 2-wheeled vehicles.")
    ] = False,
) -> None:
    """Record lane-change clips from CARLA (untested against a live server in this project)."""
    from rich.console import Console

    from roadscene2vec.errors import ConfigError, MissingExtraError, SimulationError
    from roadscene2vec.sources.carla.recorder import CarlaRecorder
    from roadscene2vec.sources.carla.settings import (
        ORIGINAL_WEATHER_PRESETS,
        CameraSettings,
        RecorderSettings,
        TrafficSettings,
    )

    console = Console(stderr=True)
    try:
        width, height = _size(image_size)
        settings = RecorderSettings(
            host=host,
            port=port,
            timeout_s=timeout_s,
            tm_port=tm_port,
            town=town,
            clips=clips,
            npcs=npcs,
            pedestrians=pedestrians,
            seed=seed,
            fps_hz=fps,
            max_seconds=seconds,
            weather_presets=_split(weather) or ORIGINAL_WEATHER_PRESETS,
            four_wheels_only=not all_vehicles,
            camera=CameraSettings(width_px=width, height_px=height, enabled=not no_images),
            traffic=TrafficSettings(
                speed_difference_pct=_pair(speed_difference, "--speed-difference"),
                following_distance_m=_pair(following_distance, "--following-distance"),
                ignore_lights_pct=ignore_lights,
                ego_ignore_vehicles_pct=ego_ignore_vehicles,
            ),
        )
        written = CarlaRecorder(settings, out, notify=console.print).run()
    except (ConfigError, MissingExtraError, SimulationError) as exc:
        console.print(f"[red]record-carla:[/red] {exc}", highlight=False, soft_wrap=True)
        raise typer.Exit(code=2) from exc
    console.print(f"recorded {len(written)} clip(s) into {out}")
