"""Package trained checkpoints of `rs2v experiment` runs as `pretrained:NAME` models (`make pretrained`).

For each `NAME=EXPERIMENT_DIR:CELL_ID` it copies split 0's selected checkpoint (`best/`) of that
cell into `src/roadscene2vec/pretrained/models/NAME/` and writes a model card from the cell's
runs over every split (mean ± std of the test metrics), the experiment's dataset spec and the
extraction config hash. Training is deterministic for a seed, so rerunning the experiment and this
script reproduces the files. Usage:

    python scripts/make_pretrained.py \
        risk-mrgcn=runs/paper-risk:risk/syn-1043/risk-path/mrgcn \
        collision-mrgcn=runs/paper-collision:collision/syn-1043/risk/mrgcn
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "src" / "roadscene2vec" / "pretrained" / "models"
MAX_BYTES = 5 * 1024 * 1024
CARD_METRICS = ("roc_auc", "average_precision", "accuracy", "balanced_accuracy", "mcc", "f1",
                "lead_time.median_lead_time_s", "lead_time.alarm_rate", "lead_time.false_alarm_rate")
COPIED = ("model.safetensors", "checkpoint.json", "config.yaml")


def _fail(message: str) -> None:
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def _results(cell_dir: Path) -> list[dict[str, Any]]:
    runs = sorted(cell_dir.glob("split-*/result.json"), key=lambda p: int(p.parent.name.split("-")[1]))
    results = [json.loads(p.read_text(encoding="utf-8")) for p in runs]
    return [r for r in results if r.get("status", "ok") == "ok"]


def _test_metrics(result: dict[str, Any]) -> dict[str, Any]:
    metrics = result.get("metrics") or result.get("result", {}).get("metrics") or {}
    return metrics.get("test") or {}


def _value(metrics: dict[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        metrics = metrics.get(part) if isinstance(metrics, dict) else None
    return metrics


def _stats(results: list[dict[str, Any]]) -> dict[str, tuple[float, float, int]]:
    """Mean and sample standard deviation (as in the experiment's summary) of each test metric."""
    out = {}
    for name in CARD_METRICS:
        values = [float(v) for v in (_value(_test_metrics(r), name) for r in results)
                  if isinstance(v, int | float) and math.isfinite(float(v))]
        if values:
            mean = sum(values) / len(values)
            std = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
            out[name] = (mean, std, len(values))
    return out


def _frames_line(meta: dict[str, Any]) -> str:
    """What the model sees of a clip (``data.frame_stride`` of its training config)."""
    stride = int((meta.get("training", {}).get("data", {}) or {}).get("frame_stride", 1) or 1)
    if stride == 1:
        return "every frame of a clip."
    return (f"one frame in {stride} of a clip (`data.frame_stride: {stride}`, read from the checkpoint by "
            "`rs2v predict`, `evaluate`, `explain` and `load_model`, which thin clips the same way).")


def _card(name: str, cell_id: str, experiment: dict[str, Any], meta: dict[str, Any],
          stats: dict[str, tuple[float, float, int]], n_splits: int, size: int) -> str:
    task, dataset, variant, model = cell_id.split("/")
    data_spec = experiment.get("datasets", {}).get(dataset, {})
    extraction = experiment.get("extraction", {}).get(variant, {})
    protocol = experiment.get("protocol", {})
    training = meta.get("training", {})
    rows = [f"| {k} | {m:.3f} ± {s:.3f} ({n} splits) |" for k, (m, s, n) in stats.items()]
    return "\n".join([
        f"# Model card: `pretrained:{name}`",
        "",
        f"- **Task:** {task} ({training.get('task')}); model `{meta.get('model_name')}` "
        f"({json.dumps(meta.get('model_kwargs', {}), sort_keys=True)}).",
        f"- **Weights:** `model.safetensors` ({size / 1024:.0f} KiB) + `checkpoint.json`; no pickle.",
        f"- **Made by:** `make pretrained`: experiment `{experiment.get('name')}` "
        f"(`configs/experiments/{experiment.get('name')}.yaml`), cell `{cell_id}`, the checkpoint "
        f"selected on the validation part of split 0 (seed {training.get('seed')}).",
        f"- **Data:** generated, `{dataset}`: `{json.dumps(data_spec.get('generate', data_spec), sort_keys=True)}`.",
        f"- **Extraction:** variant `{variant}` `{json.dumps(extraction, sort_keys=True)}`; config SHA-256 "
        f"`{meta.get('split', {}).get('extraction_sha256')}` (stores made with another config are refused).",
        f"- **Node features / relations:** {len(meta.get('feature_spec', {}).get('columns', []) or [])} feature "
        f"columns, {len(meta.get('relations', []))} relations (`checkpoint.json`).",
        f"- **Frames:** {_frames_line(meta)}",
        "",
        f"## Test metrics over the protocol ({protocol.get('kind')}: {n_splits} of its stratified splits, "
        f"test {protocol.get('test_fraction')}, validation {protocol.get('val_fraction')} of the training part)",
        "",
        "| metric | mean ± sample std |",
        "|---|---|",
        *rows,
        "",
        "## Intended use and limits",
        "",
        "- Research on scene-graph risk assessment / collision prediction, as a starting point for",
        "  fine-tuning or as a baseline; input: graphs extracted with the same extraction config",
        f"  (`rs2v extract --preset {extraction.get('rules', 'default')}`), checked by the loader.",
        "- Trained on simulated SUMO highway lane changes only (generated, not real driving). It has",
        "  not seen urban scenes, real sensors, or detector noise: expect lower accuracy there",
        "  (see the README's transfer table). The labels are the generator's surrogate-safety risk",
        "  scores, not human ratings. Not for use in a vehicle.",
        "",
    ])


def package(name: str, experiment_dir: Path, cell_id: str, split: int = 0) -> Path:
    """Copy the checkpoint and write the model card; return the model folder."""
    cell_dir = experiment_dir / "runs" / cell_id
    best = cell_dir / f"split-{split}" / "best"
    if not (best / "checkpoint.json").is_file():
        _fail(f"{best}: no checkpoint (run the experiment first: rs2v experiment ... --out {experiment_dir})")
    results = _results(cell_dir)
    if not results:
        _fail(f"{cell_dir}: no finished run (result.json)")
    experiment = yaml.safe_load((experiment_dir / "experiment.yaml").read_text(encoding="utf-8"))
    experiment = experiment.get("config", experiment)
    target = MODELS / name
    tmp = MODELS / f".{name}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for file in COPIED:
        if (best / file).is_file():
            shutil.copyfile(best / file, tmp / file)
    size = (tmp / "model.safetensors").stat().st_size
    if size > MAX_BYTES:
        _fail(f"{name}: weights are {size / 1e6:.1f} MB, over the 5 MB limit")
    meta = json.loads((tmp / "checkpoint.json").read_text(encoding="utf-8"))
    # The run's absolute store path means nothing on another machine: keep the dataset's name.
    if isinstance(meta.get("split"), dict):
        meta["split"]["store"] = f"{experiment.get('name')}:{cell_id.split('/')[1]}/{cell_id.split('/')[2]}"
    meta.setdefault("extra", {})["pretrained"] = {"name": name, "cell": cell_id, "split": split}
    (tmp / "checkpoint.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    stats = _stats(results)
    (tmp / "MODEL_CARD.md").write_text(_card(name, cell_id, experiment, meta, stats, len(results), size),
                                       encoding="utf-8")
    (tmp / "card.json").write_text(json.dumps({
        "name": name, "cell": cell_id, "splits": len(results),
        "test": {k: {"mean": m, "std": s, "n": n} for k, (m, s, n) in stats.items()},
    }, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    if target.exists():
        shutil.rmtree(target)
    tmp.rename(target)
    return target


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", help="NAME=EXPERIMENT_DIR:CELL_ID")
    parser.add_argument("--split", type=int, default=0, help="Split whose checkpoint is shipped (default 0).")
    args = parser.parse_args(argv)
    for item in args.models:
        name, _, rest = item.partition("=")
        folder, _, cell = rest.partition(":")
        if not (name and folder and cell.count("/") == 3):
            _fail(f"expected NAME=EXPERIMENT_DIR:TASK/DATASET/VARIANT/MODEL, found {item!r}")
        path = package(name, Path(folder), cell, args.split)
        print(f"pretrained:{name} -> {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
