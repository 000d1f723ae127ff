"""The end-to-end demo (``make demo`` / ``rs2v demo``): generate → extract → train → evaluate → report.

Every step resumes: generation skips finished clips, extraction skips committed clips, and a
finished training run is reused when its config is unchanged (``--retrain`` forces a new one),
so rerunning the demo after an interruption finishes the remaining work only.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from roadscene2vec.util.atomic import write_json

Log = Callable[[str], None]


@dataclass(frozen=True, slots=True)
class DemoSettings:
    """Knobs of the demo run.

    Attributes:
        out_dir: Output folder (``demo-output``).
        clips: Clips to generate (half highway lane changes, half urban; half of each with an
            injected unsafe behaviour).
        seed: Run seed (generation, split, training).
        workers: Worker processes for generation and extraction.
        epochs: Maximum training epochs (early stopping on validation loss).
        images: Render camera images while generating.
        retrain: Train again even if a finished run exists.
    """

    out_dir: Path
    clips: int = 200
    seed: int = 0
    workers: int = 2
    epochs: int = 40
    images: bool = True
    retrain: bool = False


@dataclass(slots=True)
class DemoSummary:
    """What the demo produced (paths and headline figures)."""

    out_dir: Path
    timings_s: dict[str, float] = field(default_factory=dict)
    label_balance: dict[str, Any] = field(default_factory=dict)
    store_counts: dict[str, Any] = field(default_factory=dict)
    val_metrics: dict[str, Any] = field(default_factory=dict)
    test_metrics: dict[str, Any] = field(default_factory=dict)
    graph_pictures: list[Path] = field(default_factory=list)
    camera_pictures: list[Path] = field(default_factory=list)
    image_fidelity: dict[str, Any] = field(default_factory=dict)
    pretrained: dict[str, Any] = field(default_factory=dict)
    report: Path | None = None


def _generate(settings: DemoSettings, data_dir: Path, log: Log, progress) -> dict[str, Any]:
    from roadscene2vec.generate.runner import demo_config, generate_dataset

    config = demo_config(data_dir, clips=settings.clips, seed=settings.seed, workers=settings.workers,
                         images=settings.images)
    report = generate_dataset(config, progress=progress)
    if report.failed:
        reasons = "; ".join(f"{o.number}: {o.error}" for o in report.failed[:3])
        log(f"[yellow]{len(report.failed)} clips failed to generate: {reasons}")
    return report.label_balance()


def _extract(settings: DemoSettings, data_dir: Path, store_dir: Path, progress) -> dict[str, Any]:
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import ExtractOptions, extract_dataset

    # Preset "risk-path": the default rules in metres plus time-to-collision and headway relations
    # measured as the risk labeller measures them, the graphs the README's results found to carry
    # the risk (one-hot node kinds, as the shipped pretrained risk model expects).
    config = load_extraction_config(preset="risk-path")
    options = ExtractOptions(workers=settings.workers, on_error="skip")
    report = extract_dataset(data_dir, store_dir, config, options, progress=progress)
    return dict(report.store_counts)


def _train(settings: DemoSettings, store_dir: Path, run_dir: Path, log: Log):
    from roadscene2vec.train.config import load_train_config
    from roadscene2vec.train.fit import fit

    config_path = resources.files("roadscene2vec.demo").joinpath("train.yaml")
    overrides = [f"seed={settings.seed}", f"training.epochs={settings.epochs}"]
    with resources.as_file(config_path) as path:
        loaded = load_train_config(path, overrides)
    for warning in loaded.warnings:
        log(f"[yellow]config: {warning}")
    if settings.retrain and run_dir.exists():
        shutil.rmtree(run_dir)
    return fit(loaded.config, store_dir, output_dir=run_dir, resume=not settings.retrain)


def _pretrained(store_dir: Path, out_dir: Path, log: Log) -> dict[str, Any]:
    """The shipped risk model on every demo clip: predictions (JSON lines) and its metrics.

    The pretrained model never saw these clips (it was trained on highway lane changes only; the
    demo mixes in urban clips), so this is also a small transfer test.
    """
    from roadscene2vec.pretrained import available
    from roadscene2vec.train.evaluate import evaluate_checkpoint
    from roadscene2vec.train.predict import predict
    from roadscene2vec.util.atomic import write_text

    name = "risk-mrgcn"
    if name not in available():
        log(f"[yellow]no pretrained model {name!r} in this installation: `make pretrained` builds it")
        return {}
    checkpoint = f"pretrained:{name}"
    log(f"[bold]predict[/bold] with {checkpoint} on every demo clip ...")
    predictions, _ = predict(checkpoint, store_dir)
    import json

    write_text(out_dir / "predictions.jsonl", "".join(json.dumps(p.to_json()) + "\n" for p in predictions))
    report = evaluate_checkpoint(checkpoint, store_dir, part="all", output_dir=out_dir / "evaluation")
    return {"checkpoint": checkpoint, "clips": len(predictions), "metrics": dict(report.metrics),
            "predictions": str(out_dir / "predictions.jsonl")}


def _draw_graphs(store_dir: Path, out_dir: Path, count: int = 3) -> list[Path]:
    """Draw the busiest frame of a few clips (risky ones first) as PNG scene graphs."""
    from roadscene2vec.store import SceneGraphStore
    from roadscene2vec.viz.graph_draw import draw_frame

    store = SceneGraphStore(store_dir)
    risky = store.select(risky=True)
    safe = store.select(risky=False)
    chosen = (risky[: count - 1] + safe[:1]) or store.clip_ids[:count]
    colors = store.extraction.relation_colors if hasattr(store.extraction, "relation_colors") else None
    pictures = []
    for clip_id in chosen:
        graphs = store.graphs(clip_id)
        busiest = max(range(graphs.num_frames), key=lambda i: int(graphs.edge_ptr[i + 1] - graphs.edge_ptr[i]))
        graph = graphs.frame(busiest)
        label = store.labels(clip_id)
        title = f"clip {clip_id}, frame {graph.frame_index} ({'risky' if label.risky else 'safe'})"
        path = out_dir / f"scene_graph_{clip_id}_{graph.frame_index}.png"
        draw_frame(graph, path, node_kinds=store.node_kinds, relations=store.relations,
                   relation_colors=colors, title=title)
        pictures.append(path)
    return pictures


def _moments(store_dir: Path) -> list[tuple[str, int]]:
    """``(clip_id, frame)`` 1 s before the event of every collision (else risky) clip."""
    from roadscene2vec.store import SceneGraphStore

    store = SceneGraphStore(store_dir)
    moments = []
    for clip_id in store.select(collision=True) or store.select(risky=True):
        labels = store.labels(clip_id)
        record = store.record(clip_id)
        frames = store.graphs(clip_id).frame_index.tolist()
        target = labels.collision_frame if labels.collision_frame is not None else frames[len(frames) // 2]
        before = max(0, frames.index(target) - round(1.0 / record.frame_period_s)) if target in frames else 0
        moments.append((clip_id, frames[before]))
    return moments


def _sample_images(store_dir: Path, data_dir: Path, out_dir: Path) -> list[Path]:
    """Copy the dash-cam and bird's-eye images of one collision (else risky) clip, 1 s before the event."""
    copied: list[Path] = []
    for clip_id, frame in _moments(store_dir):
        for folder in ("raw_images", "topdown_images"):
            matches = sorted((data_dir / clip_id / folder).glob(f"{frame:08d}.*"))
            if matches:
                target_path = out_dir / f"{clip_id}_{folder.split('_')[0]}_{frame}{matches[0].suffix}"
                target_path.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(matches[0], target_path)
                copied.append(target_path)
        if copied:
            break
    return copied


def run_demo(settings: DemoSettings, *, log: Log = print, progress_factory=None) -> DemoSummary:
    """Run the whole demo pipeline and write ``settings.out_dir``.

    Args:
        settings: Demo knobs.
        log: Where to print one-line status messages (Rich markup allowed).
        progress_factory: ``(description, total) -> callback`` for progress bars, or ``None``.

    Returns:
        A :class:`DemoSummary` (also written as ``summary.json``).
    """
    from roadscene2vec.demo.report import write_demo_report
    from roadscene2vec.train.evaluate import evaluate_checkpoint

    out = Path(settings.out_dir)
    data_dir, store_dir, run_dir = out / "data", out / "store", out / "run"
    summary = DemoSummary(out_dir=out)
    bar = progress_factory or (lambda description, total: None)

    steps = (
        ("generate", lambda: _generate(settings, data_dir, log, bar("generate clips (SUMO)", settings.clips))),
        ("extract", lambda: _extract(settings, data_dir, store_dir, bar("extract scene graphs", settings.clips))),
    )
    for name, step in steps:
        start = time.perf_counter()
        log(f"[bold]{name}[/bold] ...")
        result = step()
        summary.timings_s[name] = round(time.perf_counter() - start, 2)
        if name == "generate":
            summary.label_balance = result
        else:
            summary.store_counts = result

    start = time.perf_counter()
    log("[bold]train[/bold] MRGCN risk model ...")
    fit_result = _train(settings, store_dir, run_dir, log)
    summary.timings_s["train"] = round(time.perf_counter() - start, 2)
    summary.val_metrics = dict(fit_result.val_metrics)
    summary.test_metrics = dict(fit_result.test_metrics or {})

    start = time.perf_counter()
    log("[bold]evaluate[/bold] best checkpoint on the held-out test clips ...")
    report = evaluate_checkpoint(fit_result.best_checkpoint, store_dir, output_dir=out / "evaluation")
    summary.test_metrics = dict(report.metrics)
    summary.pretrained = _pretrained(store_dir, out / "pretrained", log)
    summary.graph_pictures = _draw_graphs(store_dir, out / "graphs")
    summary.camera_pictures = _sample_images(store_dir, data_dir, out / "frames")
    summary.timings_s["evaluate"] = round(time.perf_counter() - start, 2)

    if settings.images:
        from roadscene2vec.demo.images import image_fidelity

        start = time.perf_counter()
        log("[bold]images[/bold] scene graphs from the dash-cam images (oracle boxes) vs ground truth ...")
        import json

        test_clips = json.loads((run_dir / "split.json").read_text())["test"]  # written by fit()
        summary.image_fidelity = image_fidelity(data_dir, test_clips, out / "images")
        summary.timings_s["images"] = round(time.perf_counter() - start, 2)

    summary.report = write_demo_report(summary, fit_result=fit_result, evaluation_dir=out / "evaluation")
    write_json(out / "summary.json", _summary_json(summary))
    return summary


def _summary_json(summary: DemoSummary) -> dict[str, Any]:
    return {
        "out_dir": str(summary.out_dir),
        "timings_s": summary.timings_s,
        "label_balance": summary.label_balance,
        "store_counts": summary.store_counts,
        "validation": summary.val_metrics,
        "test": summary.test_metrics,
        "graph_pictures": [str(p) for p in summary.graph_pictures],
        "camera_pictures": [str(p) for p in summary.camera_pictures],
        "image_fidelity": {k: str(v) if isinstance(v, Path) else v for k, v in summary.image_fidelity.items()},
        "pretrained": summary.pretrained,
        "report": str(summary.report) if summary.report else None,
    }
