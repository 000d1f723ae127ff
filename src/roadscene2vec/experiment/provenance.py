"""What a run's result records about where it came from: versions, content hashes, fingerprints.

* ``store_sha256``: SHA-256 over the store's table files (bytes) and the manifest's extraction,
  feature spec and parts (timestamps left out), so two stores with the same graphs hash alike.
* ``dataset_sha256``: SHA-256 over every clip folder's file names and sizes and the contents of
  its label files (``label.txt``, ``ignore.txt``, ``rs2v/clip.json``); hashing every image of a
  large dataset would take minutes, and a changed clip changes its sizes or labels.
* ``frames_sha256``: the same over a preprocessed frame folder.
* ``fingerprint``: hash of what determines a run's result (resolved training config without its
  thread count and loggers, data hashes, split), used to tell a valid finished run from a stale one.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import socket
from importlib import metadata
from pathlib import Path
from typing import Any

#: Distributions whose versions go into every result.
PACKAGES = ("roadscene2vec", "torch", "torch-geometric", "lightning", "torchvision", "numpy", "scikit-learn",
            "pandas", "pyarrow", "pydantic", "libsumo", "highway-env")
_LABEL_FILES = ("label.txt", "ignore.txt", "rs2v/clip.json")


def package_versions() -> dict[str, str | None]:
    """Installed version of each of :data:`PACKAGES` (``None`` when not installed)."""
    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def host_info() -> dict[str, Any]:
    """Host name, Python version, CPU count (for timing comparisons)."""
    return {"host": socket.gethostname(), "python": platform.python_version(), "cpus": os.cpu_count()}


def _hash_files(root: Path, files: list[Path], digest, *, contents: bool) -> None:
    for path in sorted(files):
        rel = path.relative_to(root).as_posix()
        digest.update(f"{rel}\0{path.stat().st_size}\0".encode())
        if contents:
            with open(path, "rb") as handle:
                for block in iter(lambda: handle.read(1 << 20), b""):
                    digest.update(block)


def store_sha256(root: str | Path) -> str:
    """Content hash of a scene-graph store (see the module docstring)."""
    root = Path(root)
    manifest = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
    digest = hashlib.sha256()
    parts = [{k: v for k, v in p.items() if k != "written_utc"} for p in manifest.get("parts", [])]
    head = {"extraction": manifest.get("extraction", {}).get("sha256"), "feature_spec": manifest.get("feature_spec"),
            "parts": parts}
    digest.update(json.dumps(head, sort_keys=True).encode())
    tables = [p for p in root.rglob("*.parquet") if not p.name.startswith(".")]
    _hash_files(root, tables, digest, contents=True)
    return digest.hexdigest()


def dataset_sha256(root: str | Path) -> str:
    """Fingerprint of a dataset folder (see the module docstring)."""
    root = Path(root)
    digest = hashlib.sha256()
    for clip in sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")):
        files = [Path(d) / f for d, _, names in os.walk(clip) for f in names if not f.startswith(".")]
        _hash_files(root, files, digest, contents=False)
        for name in _LABEL_FILES:
            path = clip / name
            if path.is_file():
                digest.update(path.read_bytes())
    return digest.hexdigest()


def frames_sha256(root: str | Path) -> str:
    """Fingerprint of a preprocessed frame folder: its manifest and labels, and the clip files' sizes."""
    root = Path(root)
    digest = hashlib.sha256()
    for name in ("manifest.json", "labels.json"):
        digest.update((root / name).read_bytes())
    _hash_files(root, list((root / "clips").glob("*.safetensors")), digest, contents=False)
    return digest.hexdigest()


def fingerprint(train_config: dict[str, Any], inputs: dict[str, Any]) -> str:
    """Hash of what determines a run's result (thread count and loggers do not)."""
    config = json.loads(json.dumps(train_config))
    config.pop("logging", None)
    config.get("training", {}).pop("num_threads", None)
    text = json.dumps({"train_config": config, "inputs": inputs}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
