"""``rs2v inspect STORE``: summarise a scene-graph store (manifest, counts, extraction, features, source)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any


def is_store(path: Path) -> bool:
    """True when ``path`` holds a store's ``manifest.json``."""
    return (Path(path) / "manifest.json").is_file()


def store_summary(root: Path) -> dict[str, Any]:
    """JSON-compatible summary of the store at ``root``.

    Keys: ``store``, ``schema_version``, ``package_version``, ``created_utc``, ``updated_utc``,
    ``counts`` (clips, frames, nodes, edges, parts, skipped), ``frames_per_clip`` (min/mean/max),
    ``labels`` (risky/safe/unrated clips), ``collisions`` (yes/no/unknown), ``actions`` (folder
    suffix -> clips), ``extraction`` (rules, sha256, units, frames_limit, node kinds, relations),
    ``feature_spec`` (as saved), ``sources`` and ``skip_reasons``.

    Raises:
        SourceFormatError, SchemaVersionError: Not a readable store.
    """
    from roadscene2vec.store import SceneGraphStore

    store = SceneGraphStore(root)
    manifest = store.manifest
    records = list(store.records().values())
    frames = [r.num_frames for r in records]
    risky = [r.labels.risky for r in records]
    collision = [r.labels.collision for r in records]
    config = dict(manifest.extraction.config)
    return {
        "store": str(root),
        "schema_version": manifest.schema_version,
        "package_version": manifest.package_version,
        "created_utc": manifest.created_utc,
        "updated_utc": manifest.updated_utc,
        "counts": manifest.counts(),
        "frames_per_clip": {"min": min(frames, default=None), "max": max(frames, default=None),
                            "mean": sum(frames) / len(frames) if frames else None},
        "labels": {"risky": risky.count(True), "safe": risky.count(False), "unrated": risky.count(None)},
        "collisions": {"yes": collision.count(True), "no": collision.count(False), "unknown": collision.count(None)},
        "actions": dict(sorted(Counter(r.action or "-" for r in records).items())),
        "extraction": {"rules": manifest.extraction.rules, "sha256": manifest.extraction.sha256,
                       "units": config.get("units"), "frames_limit": config.get("frames_limit"),
                       "node_kinds": list(manifest.extraction.node_kinds),
                       "relations": list(manifest.extraction.relations)},
        "feature_spec": manifest.feature_spec.to_json(),
        "sources": [dict(s) for s in manifest.sources],
        "skip_reasons": manifest.skip_reasons(),
    }


def render_store(summary: dict[str, Any]) -> None:
    """Print the summary as Rich tables."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    table = Table(title=escape(f"Store {summary['store']}"), show_header=False)
    table.add_column("item", style="bold")
    table.add_column("value", overflow="fold")
    counts, ext, fpc = summary["counts"], summary["extraction"], summary["frames_per_clip"]
    labels, coll = summary["labels"], summary["collisions"]
    spec = summary["feature_spec"]
    kinematics = [k if isinstance(k, str) else str(k.get("name", k)) for k in spec.get("kinematics", [])]
    rows = [
        ("schema / written by", f"v{summary['schema_version']} / roadscene2vec {summary['package_version']}"),
        ("created / updated (UTC)", f"{summary['created_utc']} / {summary['updated_utc']}"),
        ("clips / frames", f"{counts['clips']} / {counts['frames']}"),
        ("nodes / edges", f"{counts['nodes']} / {counts['edges']}"),
        ("parts / skipped", f"{counts['parts']} / {counts['skipped']}"),
        ("frames per clip (min/mean/max)",
         "-" if fpc["mean"] is None else f"{fpc['min']} / {fpc['mean']:.1f} / {fpc['max']}"),
        ("labels", f"risky {labels['risky']}, safe {labels['safe']}, unrated {labels['unrated']}"),
        ("collisions", f"yes {coll['yes']}, no {coll['no']}, unknown {coll['unknown']}"),
        ("actions", ", ".join(f"{k}: {v}" for k, v in summary["actions"].items()) or "-"),
        ("extraction", f"rules {ext['rules']}, units {ext['units']}, frames_limit {ext['frames_limit']}, sha256 {ext['sha256'][:12]}"),
        ("node kinds", ", ".join(ext["node_kinds"])),
        ("relations", ", ".join(ext["relations"])),
        ("features", f"{len(spec.get('columns', []))} columns ({', '.join(kinematics) or 'one-hot kinds only'})"),
        ("sources", "; ".join(f"{s.get('name', '?')} ({s.get('kind', '?')}) at {s.get('root', '?')}" for s in summary["sources"]) or "-"),
        ("skip reasons", ", ".join(f"{k}: {v}" for k, v in summary["skip_reasons"].items()) or "-"),
    ]
    for name, value in rows:
        table.add_row(escape(name), escape(str(value)))
    console.print(table)
