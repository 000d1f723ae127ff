"""Fixtures: 4 short SUMO clips with images, their store, a tiny model, and the app over them.

The dataset is generated once per session; tests that label, ignore or trim get their own copy
(``dataset``), so the shared store and checkpoint stay valid.
"""

from __future__ import annotations

import shutil
import socket
import threading
import time
from pathlib import Path

import pytest

TINY_MODEL = ["model.hidden_dims=[16,16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
              "training.learning_rate=5e-3", "data.batch_size=8", "logging.tensorboard=false",
              "logging.csv=false", "data.val_fraction=0.25", "data.test_fraction=0.25", "training.epochs=2",
              "model.temporal=lstm_attn", "model.pooling=sagpool"]  # the model view shows attention and scores
HIGHWAY = "0_highway-lanechange"


@pytest.fixture(scope="session")
def app_source(tmp_path_factory) -> Path:
    """4 clips (highway lane changes and urban), 3 s at 5 Hz, 320x180 dash-cam and bird's-eye images."""
    from roadscene2vec.generate.config import GenerateConfig
    from roadscene2vec.generate.runner import generate_dataset

    out = tmp_path_factory.mktemp("app") / "data"
    generate_dataset(GenerateConfig(out_dir=out, scenarios=("highway-lanechange", "urban"), clips=4, seed=0,
                                    workers=1, duration_s=3.0, fps_hz=5.0, image_size=(320, 180),
                                    collision_share=0.5, collision_retries=2))
    return out


@pytest.fixture(scope="session")
def app_store(app_source) -> Path:
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import ExtractOptions, extract_dataset

    out = app_source.parent / "store"
    extract_dataset(app_source, out, load_extraction_config(), ExtractOptions(include_ignored=True))
    return out


@pytest.fixture(scope="session")
def app_run(app_store) -> Path:
    """Run folder of an MRGCN (SAGPool, LSTM attention) trained for 2 epochs with ``train.fit.fit``."""
    from roadscene2vec.train import fit, load_train_config

    config = load_train_config(Path(__file__).parents[2] / "configs" / "train-risk.yaml", TINY_MODEL).config
    out = app_store.parent / "run"
    fit(config, app_store, output_dir=out, write_report_files=False)
    return out


@pytest.fixture
def dataset(app_source, tmp_path) -> Path:
    """A private copy of the dataset (labels, ignore and trim write into it)."""
    return Path(shutil.copytree(app_source, tmp_path / "data"))


@pytest.fixture(scope="session")
def make_client():
    """``make_client(dataset, store=None, checkpoint=None, **AppConfig fields)`` -> a TestClient."""
    from fastapi.testclient import TestClient

    from roadscene2vec.app import AppConfig, create_app

    def make(dataset, store=None, checkpoint=None, base_url="http://127.0.0.1", **kwargs):
        app = create_app(AppConfig(dataset, store=store, checkpoint=checkpoint, **kwargs))
        return TestClient(app, base_url=base_url, raise_server_exceptions=False)

    return make


@pytest.fixture
def client(make_client, dataset, app_store):
    return make_client(dataset, app_store)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LiveServer:
    """uvicorn serving the app in a thread of this process."""

    def __init__(self, dataset: Path, store: Path, checkpoint: Path) -> None:
        import uvicorn

        from roadscene2vec.app import AppConfig, create_app

        self.dataset = dataset
        self.port = _free_port()
        app = create_app(AppConfig(dataset, store=store, checkpoint=checkpoint, port=self.port))
        self.server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.thread.start()
        deadline = time.monotonic() + 20
        while not self.server.started:
            if time.monotonic() > deadline:
                raise RuntimeError("uvicorn did not start within 20 s")
            time.sleep(0.05)
        self.url = f"http://127.0.0.1:{self.port}/"

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(10)


@pytest.fixture(scope="module")
def live(app_source, app_store, app_run, tmp_path_factory):
    dataset = Path(shutil.copytree(app_source, tmp_path_factory.mktemp("live") / "data"))
    server = LiveServer(dataset, app_store, app_run)
    yield server
    server.stop()
