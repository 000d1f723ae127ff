"""Road networks built with SUMO's ``netconvert`` into a content-addressed cache folder.

A scenario describes its network as plain-XML nodes and edges (:class:`NetworkSpec`); the
network file is built once per distinct description and SUMO version and reused by every clip
and every worker process. The cache folder is resolved by :func:`resolve_cache_dir` only.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from roadscene2vec.errors import ConfigError, SimulationError
from roadscene2vec.sources.sumo._api import sumo_version, tool_env, tool_path

#: Environment variable that overrides the default cache folder.
CACHE_ENV = "ROADSCENE2VEC_CACHE_DIR"
#: Bumped whenever the way networks are built changes (part of the cache key).
BUILD_VERSION = 1
NET_FILE = "net.net.xml"


@dataclass(frozen=True, slots=True)
class NetworkSpec:
    """A network as netconvert input.

    Attributes:
        name: Short readable name (``"highway-3"``), used in the cache folder name.
        nodes_xml: Contents of the plain-XML node file.
        edges_xml: Contents of the plain-XML edge file.
        options: Extra netconvert options (``("--sidewalks.guess",)``).
    """

    name: str
    nodes_xml: str
    edges_xml: str
    options: tuple[str, ...] = ()

    def key(self) -> str:
        """Content hash of the spec, the SUMO version and :data:`BUILD_VERSION` (16 hex digits)."""
        payload = json.dumps(
            {
                "nodes": self.nodes_xml,
                "edges": self.edges_xml,
                "options": list(self.options),
                "sumo": sumo_version(),
                "build": BUILD_VERSION,
            },
            sort_keys=True,
        )
        return hashlib.sha256(payload.encode("utf-8")).hexdigest()[:16]


def resolve_cache_dir(cache_dir: str | Path | None = None) -> Path:
    """The one place that decides where built networks are cached.

    Order: the explicit ``cache_dir`` (``--cache-dir``), then the ``ROADSCENE2VEC_CACHE_DIR``
    environment variable, then ``<system temp dir>/roadscene2vec-cache``. Never the home folder.

    Returns:
        The ``sumo-networks`` sub-folder of the chosen cache folder (not created here).
    """
    if cache_dir is not None and str(cache_dir) != "":
        base = Path(cache_dir)
    elif os.environ.get(CACHE_ENV):
        base = Path(os.environ[CACHE_ENV])
    else:
        base = Path(tempfile.gettempdir()) / "roadscene2vec-cache"
    return base / "sumo-networks"


def build_network(spec: NetworkSpec, cache_dir: str | Path | None = None) -> Path:
    """Return the path of the network file for ``spec``, building it on first use.

    Safe under concurrency: each builder writes into its own temporary folder and renames it into
    place; a builder that loses the race discards its copy.

    Args:
        spec: The network description.
        cache_dir: Cache folder (see :func:`resolve_cache_dir`).

    Returns:
        Path of ``net.net.xml`` inside ``<cache>/<name>-<key>/``.

    Raises:
        ConfigError: The cache folder cannot be created.
        SimulationError: netconvert failed.
    """
    root = resolve_cache_dir(cache_dir)
    final = root / f"{spec.name}-{spec.key()}"
    if (final / NET_FILE).is_file():
        return final / NET_FILE
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cache_dir: cannot create {root}: {exc}") from exc
    work = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=root))
    try:
        (work / "plain.nod.xml").write_text(spec.nodes_xml, encoding="utf-8")
        (work / "plain.edg.xml").write_text(spec.edges_xml, encoding="utf-8")
        command = [
            str(tool_path("netconvert")),
            "--node-files", str(work / "plain.nod.xml"),
            "--edge-files", str(work / "plain.edg.xml"),
            "--output-file", str(work / NET_FILE),
            "--offset.disable-normalization", "true",
            "--no-turnarounds", "true",
            "--no-warnings", "true",
            *spec.options,
        ]  # fmt: skip
        result = subprocess.run(command, capture_output=True, text=True, env=tool_env(), check=False)
        if result.returncode != 0 or not (work / NET_FILE).is_file():
            raise SimulationError(
                f"netconvert failed for network {spec.name!r} (exit {result.returncode}): "
                f"{(result.stderr or result.stdout).strip()[-800:]}"
            )
        try:
            os.replace(work, final)
        except OSError:
            if not (final / NET_FILE).is_file():  # not a lost race: a real failure
                raise
    finally:
        if work.exists():
            shutil.rmtree(work, ignore_errors=True)
    return final / NET_FILE
