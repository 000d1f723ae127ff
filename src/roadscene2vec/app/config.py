"""Settings of the browser app, validated once at start-up."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass
from pathlib import Path

from roadscene2vec.errors import ConfigError

#: SQLite file of the votes and their history, in the dataset root.
VOTES_FILE = "rs2v-labels.sqlite"


def is_loopback(host: str) -> bool:
    """Whether ``host`` only accepts connections from this machine (``127.0.0.1``, ``::1``, ``localhost``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True, slots=True)
class AppConfig:
    """What the app serves and how.

    Attributes:
        dataset: Dataset root (clip folders ``<integer>_<suffix>``); the votes database lives here.
        store: Scene-graph store of the dataset (graphs, model view), or ``None``.
        checkpoint: Checkpoint or run folder for the model view, or ``None``.
        host: Interface to bind.
        port: TCP port (0..65535).
        token: Secret every request must carry; required when ``host`` is not a loopback address.
    """

    dataset: Path
    store: Path | None = None
    checkpoint: Path | None = None
    host: str = "127.0.0.1"
    port: int = 8765
    token: str | None = None

    def __post_init__(self) -> None:
        dataset = Path(self.dataset)
        if not dataset.is_dir():
            raise ConfigError(f"DATASET: expected a dataset folder, found no folder at {dataset}")
        object.__setattr__(self, "dataset", dataset.resolve())
        if self.store is not None:
            store = Path(self.store)
            if not (store / "manifest.json").is_file():
                raise ConfigError(f"--store: expected a scene-graph store (a folder with manifest.json), found {store}")
            object.__setattr__(self, "store", store.resolve())
        if self.checkpoint is not None and not Path(self.checkpoint).exists():
            raise ConfigError(f"--checkpoint: expected a checkpoint or run folder, found nothing at {self.checkpoint}")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not 0 <= self.port <= 65535:
            raise ConfigError(f"--port: expected an integer 0..65535, found {self.port!r}")
        if not is_loopback(self.host) and not self.token:
            raise ConfigError(f"--host {self.host}: a non-loopback host needs a token (none given)")
        if self.token is not None and len(self.token) < 16:
            raise ConfigError(f"token: expected at least 16 characters, found {len(self.token)}")

    @property
    def votes_path(self) -> Path:
        """The SQLite database of votes."""
        return self.dataset / VOTES_FILE
