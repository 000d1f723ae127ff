"""8 labellers x 1,000 ratings at once: every vote lands in SQLite, label.txt equals their aggregate.

The dataset copy lives on tmpfs (``/dev/shm``) where there is one: each rating is two fsyncs
(SQLite's commit and ``label.txt``), about 14 ms on this machine's disk, and what is tested here
is that concurrent writers lose nothing, not the disk's speed.
"""

from __future__ import annotations

import os
import random
import shutil
import sqlite3
import tempfile
import threading
from pathlib import Path

import pytest

from roadscene2vec.app.config import VOTES_FILE
from roadscene2vec.sources.original import labels as label_files

CLIENTS, WRITES = 8, 1000


@pytest.fixture
def fast_dataset(app_source, tmp_path):
    shm = Path("/dev/shm")
    base = Path(tempfile.mkdtemp(dir=shm)) if shm.is_dir() and os.access(shm, os.W_OK) else tmp_path
    yield Path(shutil.copytree(app_source, base / "data"))
    if base != tmp_path:
        shutil.rmtree(base, ignore_errors=True)


def _serve(dataset: Path):
    """``rs2v app DATASET`` in its own process, as a labelling team would reach it; yields its URL."""
    import socket
    import subprocess
    import sys
    import time

    import httpx

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-c", "from roadscene2vec.cli.main import main; main()", "app", str(dataset),
                             "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ, "OMP_NUM_THREADS": "1"})
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            httpx.get(url + "/api/info", timeout=1.0)
            break
        except httpx.TransportError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                raise RuntimeError(f"rs2v app did not start: {proc.stderr.read().decode()[-2000:]}") from None
            time.sleep(0.2)
    return proc, url


def test_concurrent_labellers_lose_nothing(fast_dataset):
    import httpx

    dataset = fast_dataset
    clips = sorted(p.name for p in dataset.iterdir() if p.is_dir())
    before = {c: label_files.read_labels(dataset / c) for c in clips}
    last: dict[tuple[str, str], int] = {}
    failures: list[str] = []
    start = threading.Barrier(CLIENTS)
    proc, url = _serve(dataset)

    def labeller(i: int) -> None:
        rng = random.Random(i)
        name = f"labeller-{i}"
        with httpx.Client(base_url=url, timeout=60.0) as client:
            start.wait()
            for _ in range(WRITES):
                clip, rating = rng.choice(clips), rng.randint(1, 5)
                r = client.post(f"/api/clips/{clip}/rating", json={"labeller": name, "rating": rating})
                if r.status_code != 200:
                    failures.append(f"{r.status_code} {r.text}")
                    return
                last[(clip, name)] = rating  # each labeller's writes are sequential: its last one is its vote

    try:
        threads = [threading.Thread(target=labeller, args=(i,)) for i in range(CLIENTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        proc.terminate()
        proc.wait(20)
    assert not failures, failures[:3]
    with sqlite3.connect(dataset / VOTES_FILE) as con:
        assert con.execute("SELECT COUNT(*) FROM votes").fetchone()[0] == CLIENTS * WRITES
        per_labeller = dict(con.execute("SELECT labeller, COUNT(*) FROM votes GROUP BY labeller").fetchall())
    assert per_labeller == {f"labeller-{i}": WRITES for i in range(CLIENTS)}
    for clip in clips:
        votes = [r for (c, _), r in last.items() if c == clip]
        old = before[clip]
        total = (old.risk_mean or 0.0) * old.risk_count + sum(votes)
        count = old.risk_count + len(votes)
        text = (dataset / clip / "label.txt").read_text()
        mean, got_count = label_files.parse_label_text(text, dataset / clip / "label.txt")
        assert got_count == count and abs(mean - total / count) < 1e-9, (clip, text, total / count)
