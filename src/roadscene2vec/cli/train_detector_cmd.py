"""``rs2v train-detector``: train a small torchvision detector on rendered images and their boxes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import DEVICE_HELP, add_command


def register(app: typer.Typer) -> None:
    """Add the ``train-detector`` command to ``app``."""
    add_command(app, "train-detector", train_detector, examples=(
        "rs2v train-detector -i data/ -o detector/ --steps 2000",
        "rs2v train-detector --simulate 20 --examples 200 -o detector/detector.json --device auto",
        "rs2v train-detector -i data/ --init detector/detector.json -o detector2/ --steps 500",
    ))


def clip_folders(root: Path) -> list[Path]:
    """Clip folders (``<integer>[_<suffix>]``) of a dataset, by clip number."""
    from roadscene2vec.types import CLIP_ID_PATTERN

    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such dataset folder")
    found = [p for p in root.iterdir() if p.is_dir() and CLIP_ID_PATTERN.match(p.name)]
    return sorted(found, key=lambda p: (_number(p.name), p.name))


def _number(name: str) -> int:
    """Sequence number of a clip folder name already matched by ``CLIP_ID_PATTERN``."""
    from roadscene2vec.types import CLIP_ID_PATTERN

    match = CLIP_ID_PATTERN.match(name)
    assert match is not None
    return int(match.group("number"))


def _samples(input_root, simulate, scenario, examples, every, val_fraction, seed):
    """(train, validation) samples; validation = the last clips (whole clips, no leakage)."""
    from roadscene2vec.detect.data import example_samples, samples_from_clips, simulated_samples

    train, val = [], []
    if input_root is not None:
        folders = clip_folders(input_root)
        held = int(round(len(folders) * val_fraction)) if len(folders) > 1 else 0
        train += list(samples_from_clips(folders[:len(folders) - held], every=every))
        val += list(samples_from_clips(folders[len(folders) - held:], every=every))
    if simulate:
        held = int(round(simulate * val_fraction)) if simulate > 1 else 0
        sim = list(simulated_samples(simulate, scenario=scenario, seed=seed, every=every))
        per_clip = max(len(sim) // simulate, 1)
        cut = len(sim) - held * per_clip
        train, val = train + sim[:cut], val + sim[cut:]
    if examples:
        ex = example_samples(examples, seed=seed + 1)
        cut = len(ex) - int(round(len(ex) * val_fraction))
        train, val = train + ex[:cut], val + ex[cut:]
    return train, val


def train_detector(
    out: Annotated[Path, typer.Option("--out", "-o", help="detector.json to write (or a folder for it).")],
    input_root: Annotated[Path | None, typer.Option("--input", "-i", help="Generated dataset (clip folders with rs2v/boxes.json).")] = None,
    simulate: Annotated[int, typer.Option("--simulate", min=0, help="Also simulate and render this many SUMO clips in memory.")] = 0,
    scenario: Annotated[str, typer.Option("--scenario", metavar="<name>", help="Scenario of --simulate.")] = "highway-lanechange",
    examples: Annotated[int, typer.Option("--examples", min=0, help="Also render this many hand-built example scenes.")] = 0,
    every: Annotated[int, typer.Option("--every", min=1, help="Use every N-th frame of each clip.")] = 4,
    val_fraction: Annotated[float, typer.Option("--val-fraction", min=0.0, max=0.5, help="Clips held out for evaluation.")] = 0.1,
    steps: Annotated[int, typer.Option("--steps", min=1, help="Optimiser steps.")] = 2000,
    batch_size: Annotated[int, typer.Option("--batch-size", min=1, help="Images per step.")] = 4,
    learning_rate: Annotated[float, typer.Option("--lr", help="Peak AdamW learning rate.")] = 1e-3,
    arch: Annotated[str, typer.Option("--arch", help="Torchvision architecture.")] = "fasterrcnn_mobilenet_v3_large_fpn",
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of initialisation, sampling and augmentation.")] = 0,
    device: Annotated[str, typer.Option("--device", help=DEVICE_HELP)] = "cpu",
    threads: Annotated[int | None, typer.Option("--threads", min=1, help="Torch CPU threads.", show_default="torch's choice")] = None,
    score_threshold: Annotated[float | None, typer.Option(
        "--score-threshold", min=0.0, max=1.0, help="Minimum detection confidence of the final evaluation.",
        show_default="the best F1 on the held-out images")] = None,
    init: Annotated[Path | None, typer.Option("--init", help="Start from this detector.json (same architecture).")] = None,
    checkpoint_every: Annotated[int, typer.Option("--checkpoint-every", min=0, help="Write OUT every N steps while training (0: only at the end).")] = 250,
) -> None:
    """Train a detector from scratch on rendered images (no pretrained weights are needed).

    Writes --out (a .json) and its .safetensors weights; the JSON records the loss of every step
    and precision/recall on the held-out clips. Give that file as --detector to rs2v fidelity,
    rs2v visualize and rs2v extract --source images.
    """
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.table import Table

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    if input_root is None and not simulate and not examples:
        err.print("[red]error:[/red] no training data: give --input DATASET, --simulate N or --examples N")
        raise typer.Exit(code=2)
    try:
        import torch

        from roadscene2vec.detect.detectors import InferenceOptions, save_detector
        from roadscene2vec.detect.detectors.torchvision_detector import TorchvisionDetector
        from roadscene2vec.detect.evaluation import best_threshold, detection_scores
        from roadscene2vec.detect.training import DetectorTrainConfig, smoothed
        from roadscene2vec.detect.training import train_detector as fit

        if threads:
            torch.set_num_threads(threads)
        config = DetectorTrainConfig(arch=arch, steps=steps, batch_size=batch_size, learning_rate=learning_rate,
                                     seed=seed, device=device)
        with err.status("rendering / reading training images"):
            train, val = _samples(input_root, simulate, scenario, examples, every, val_fraction, seed)
        err.print(f"{len(train)} training images ({sum(len(s.labels) for s in train)} boxes), {len(val)} held out")
        progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                            TimeRemainingColumn(), console=err, transient=True)
        target = out / "detector.json" if out.suffix != ".json" else out
        init_state = None
        if init is not None:
            from roadscene2vec.detect.detectors import load_detector

            start = load_detector(init)
            if start.spec != config.model_spec():
                raise typer.BadParameter(f"{init} was built with another architecture: {start.spec}", param_hint="--init")
            init_state = start.model.state_dict()

        def snapshot(model, step: int, losses: list[float]) -> None:
            save_detector(model, config.model_spec(), target, training={"partial": True, "step": step,
                                                                       "losses": [round(v, 5) for v in losses]})

        with progress:
            task = progress.add_task("training", total=steps)

            def report(step: int, total: int, loss: float) -> None:
                progress.update(task, completed=step, description=f"training  loss {loss:.3f}")

            result = fit(train, config, progress=report, init_state=init_state, checkpoint=snapshot,
                         checkpoint_every=checkpoint_every)
        scores, recommended = {}, None
        if val:
            detector = TorchvisionDetector(result.model, result.spec, [None, *config.class_names[1:]],
                                           InferenceOptions(0.3, device), "trained")
            found = detector.detect_images([s.image for s in val])
            recommended, _ = best_threshold(val, found)
            score_threshold = recommended if score_threshold is None else score_threshold
            scores = detection_scores(val, [d.select(d.scores >= score_threshold) for d in found])
        score_threshold = 0.5 if score_threshold is None else score_threshold
        curve = smoothed(result.losses, 50)
        training = {
            "config": {k: getattr(config, k) for k in ("arch", "steps", "batch_size", "learning_rate", "seed")},
            "images": len(train), "held_out_images": len(val), "seconds": round(result.seconds, 1),
            "losses": [round(v, 5) for v in result.losses], "held_out": scores,
            "recommended_score_threshold": recommended, "held_out_threshold": score_threshold,
            "init": None if init is None else str(init),
            "data": {"input": None if input_root is None else str(input_root), "simulate": simulate,
                     "scenario": scenario, "examples": examples, "every": every},
        }
        path = save_detector(result.model, result.spec, target, training=_finite(training))
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    console = Console()
    table = Table(title=f"detector {path}", title_justify="left")
    table.add_column("step", justify="right")
    table.add_column("loss (mean of 50)", justify="right")
    marks = sorted({min(max(int(round(i * steps / 10)), 1), steps) for i in range(1, 11)} | {1})
    for m in marks:
        table.add_row(str(m), f"{curve[m - 1]:.3f}")
    console.print(table)
    if scores:
        held = Table(title=f"held-out images (score >= {score_threshold}, IoU >= 0.5)", title_justify="left")
        for column in ("kind", "precision", "recall", "boxes"):
            held.add_column(column, justify="left" if column == "kind" else "right")
        for kind, row in scores.items():
            held.add_row(kind, _pct(row["precision"]), _pct(row["recall"]), str(int(row["boxes"])))
        console.print(held)
    console.print(f"trained {steps} steps in {result.seconds:.0f} s on {len(train)} images"
                  + (f"; recommended score threshold {recommended} (best held-out F1)" if recommended is not None else ""))


def _pct(value: float) -> str:
    return "-" if value != value else f"{100 * value:.1f} %"


def _finite(value):
    """``value`` with NaN floats replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return None if value != value else value
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
