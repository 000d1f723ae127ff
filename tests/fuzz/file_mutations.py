"""Mutated configs, checkpoints and stores, each run through the library's loader of that file.

Every mutant is made here from a good file (the repository's configs, a tiny checkpoint saved by
:func:`save_checkpoint`, a small synthetic store) by a seeded RNG: hostile YAML scalars and JSON
values in place of a field, duplicated keys, deep nesting, binary/UTF-16/truncated files,
swapped or damaged Parquet parts, a part listed twice.
"""

from __future__ import annotations

import json
import random
import shutil
from pathlib import Path

import clip_mutations
from harness import Tally, attempt

REPO = Path(__file__).resolve().parents[2]
YAML_VALUES: tuple[str, ...] = (
    "1e400", ".nan", ".inf", "-.inf", "1e300", "1e-300", "-1", "0", "4294967295", "1" + "0" * 5000, "x", "~",
    "[]", "{}", "[1e-300, 1e300]", "[200000, 200000]", "true", "'\\ud800'", "&a [*a]", "!!binary aGk=",
    "2001-12-14", "[" * 3000 + "]" * 3000, "{a: 1, a: 2}", "!!python/object:os.system", "0x7fffffffffffffff",
)  # fmt: skip


def _mutate_yaml(text: str, rng: random.Random) -> bytes:
    lines = text.splitlines()
    kind = rng.randrange(6)
    value_lines = [i for i, line in enumerate(lines) if ":" in line and not line.lstrip().startswith("#")]
    if kind <= 2 and value_lines:
        i = rng.choice(value_lines)
        key = lines[i].split(":", 1)[0]
        lines[i] = f"{key}: {rng.choice(YAML_VALUES)}"
    elif kind == 3 and value_lines:
        i = rng.choice(value_lines)
        lines.insert(i, lines[i])  # a duplicated key
    elif kind == 4:
        return clip_mutations._mutate_bytes(text.encode(), rng)
    else:
        lines.append("extra: " + "[" * 3000 + "]" * 3000)
    return "\n".join(lines).encode("utf-8", "surrogatepass")


def fuzz_configs(work: Path, count: int, seed: int = 0) -> Tally:
    """Mutate the training, extraction and experiment configs; load each with its loader."""
    from roadscene2vec.experiment.loader import load_experiment_config
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.train.config import load_train_config

    sources = [(p, load_train_config) for p in sorted((REPO / "configs").glob("train-*.yaml"))]
    sources += [(p, lambda f: load_extraction_config(f)) for p in sorted((REPO / "src/roadscene2vec/extract/presets").glob("*.yaml"))]
    sources += [(p, load_experiment_config) for p in sorted((REPO / "configs/experiments").glob("*.yaml"))[:3]]
    rng, tally = random.Random(seed), Tally()
    work.mkdir(parents=True, exist_ok=True)
    for i in range(count):
        source, loader = sources[i % len(sources)]
        target = work / f"{i}-{source.name}"
        target.write_bytes(_mutate_yaml(source.read_text(), rng))
        attempt(tally, f"config {source.parent.name}", (str(target),), lambda t=target, f=loader: f(t))
    folder = work / "a-folder.yaml"
    folder.mkdir(exist_ok=True)
    attempt(tally, "config folder", (str(folder),), lambda: load_train_config(folder))
    return tally


def tiny_checkpoint(root: Path) -> Path:
    """A small MRGCN checkpoint with optimizer state (for resuming)."""
    import torch

    from fixtures.store_synthetic import NODE_KINDS, RELATIONS
    from roadscene2vec.models import build_model
    from roadscene2vec.store import FeatureSpec
    from roadscene2vec.train.checkpoint import CheckpointMeta, save_checkpoint

    spec = FeatureSpec.one_hot(NODE_KINDS)
    kwargs = {"hidden_dims": [8, 8], "num_node_features": len(NODE_KINDS), "num_relations": len(RELATIONS),
              "num_classes": 2, "temporal": "mean", "pooling": "none"}  # fmt: skip
    model = build_model("mrgcn", **kwargs)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    meta = CheckpointMeta("mrgcn", kwargs, "sequence_classification", spec.to_json(), list(RELATIONS))
    return save_checkpoint(root / "ckpt", model, meta, optimizer=optimizer, state={"epoch": 1})


def fuzz_checkpoints(work: Path, count: int, seed: int = 0) -> Tally:
    """Tamper with checkpoint.json, model.safetensors and the resume state; load each."""
    import torch

    from roadscene2vec.train.checkpoint import load_checkpoint, load_training_state

    good = tiny_checkpoint(work / "good")
    rng, tally = random.Random(seed), Tally()
    for i in range(count):
        target = work / f"m{i}"
        shutil.copytree(good, target)
        choice = rng.random()
        if choice < 0.55:
            path = target / "checkpoint.json"
            path.write_text(clip_mutations._mutate_json(path.read_text(), rng))
        elif choice < 0.65:
            path = target / "checkpoint.json"
            data = json.loads(path.read_text())
            data["model_kwargs"]["hidden_dims"] = rng.choice([[200000, 200000], [0], [-1], [2**40], "x", [8, 8, 8]])
            path.write_text(json.dumps(data))
        elif choice < 0.75:
            path = target / "model.safetensors"
            path.write_bytes(clip_mutations._mutate_bytes(path.read_bytes(), rng))
        elif choice < 0.88:
            path = target / "state.json"
            path.write_text(clip_mutations._mutate_json(path.read_text(), rng))
        else:
            path = target / "optimizer.safetensors"
            path.write_bytes(clip_mutations._mutate_bytes(path.read_bytes(), rng))
        if choice < 0.75:
            attempt(tally, "checkpoint", (str(target),), lambda t=target: load_checkpoint(t, verify_hash=rng.random() < 0.5))
        else:
            def resume(t=target):
                model, _ = load_checkpoint(t)
                return load_training_state(t, torch.optim.Adam(model.parameters(), lr=1e-3))

            attempt(tally, "resume state", (str(target),), resume)
    return tally


def store_info():
    """Extraction info of the synthetic vocabulary (as the store tests use)."""
    from fixtures.store_synthetic import NODE_KINDS, RELATION_COLORS, RELATIONS
    from roadscene2vec.store import ExtractionInfo

    return ExtractionInfo(config={"rules": "default", "ego_kind": "ego"}, sha256="a" * 64, rules="default",
                          node_kinds=NODE_KINDS, relations=RELATIONS, relation_colors=RELATION_COLORS)  # fmt: skip


def tiny_store(root: Path) -> Path:
    """A store of 6 synthetic clips in 3 parts."""
    from fixtures.store_synthetic import NODE_KINDS, synthetic_clips
    from roadscene2vec.store import FeatureSpec, StoreWriter

    with StoreWriter.open(root, extraction=store_info(), feature_spec=FeatureSpec.one_hot(NODE_KINDS)) as writer:
        clips = synthetic_clips(6, num_frames=3, num_cars=2)
        for k in range(3):
            writer.write(clips[2 * k : 2 * k + 2])
    return root


def _damage_store(root: Path, rng: random.Random) -> str:
    parts = sorted((root / rng.choice(["clips", "frames", "nodes", "edges"])).glob("part-*.parquet"))
    kind = rng.randrange(6)
    if kind == 0:
        path = rng.choice(parts)
        path.write_bytes(clip_mutations._mutate_bytes(path.read_bytes(), rng))
        return "damaged part"
    if kind == 1 and len(parts) > 1:
        a, b = rng.sample(parts, 2)
        data = a.read_bytes()
        a.write_bytes(b.read_bytes())
        b.write_bytes(data)
        return "swapped parts"
    if kind == 2:
        rng.choice(parts).unlink()
        return "missing part"
    manifest = root / "manifest.json"
    data = json.loads(manifest.read_text())
    if kind == 3:
        data["parts"].append(data["parts"][0])
        manifest.write_text(json.dumps(data))
        return "part listed twice"
    manifest.write_text(clip_mutations._mutate_json(manifest.read_text(), rng))
    return "manifest"


def fuzz_stores(work: Path, count: int, seed: int = 0) -> Tally:
    """Damage a small store; open it, verify it (must report, never raise) and read every clip."""
    from roadscene2vec.store import SceneGraphStore

    good = tiny_store(work / "good")
    rng, tally = random.Random(seed), Tally()
    for i in range(count):
        target = work / f"s{i}"
        shutil.copytree(good, target)
        kind = _damage_store(target, rng)

        def use(t=target):
            store = SceneGraphStore(t)
            problems = store.verify()  # must not raise
            for clip_id in store.clip_ids:
                store.clip(clip_id)
            return problems

        def verify_only(t=target):
            try:
                store = SceneGraphStore(t)
            except Exception:  # opening may refuse cleanly; attempt() judges that call
                return None
            return store.verify()

        attempt(tally, f"store {kind}", (str(target),), use)
        result = Tally()
        attempt(result, f"store verify {kind}", (str(target),), verify_only)
        tally.tried += 1
        tally.kinds[f"store verify {kind}"] += 1
        if result.raw or result.refused:  # verify() must report, never raise
            tally.raw += 1
            tally.raw_examples += [f"verify raised on {kind}: " + "; ".join(result.raw_examples)][: 10 - len(tally.raw_examples)]
        else:
            tally.accepted += 1
    return tally
