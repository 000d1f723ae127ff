"""``configs/experiments/tiny.yaml`` through the CLI: generated SUMO clips, killed with SIGKILL, resumed.

2 datasets x 2 models x 2 splits. The first invocation runs in a subprocess that is killed
(SIGKILL, no chance to clean up) once two runs have finished; the second, the same command,
must reuse those two (untouched) and do only the six others.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from experiment_helpers import REPO
from typer.testing import CliRunner

from roadscene2vec.cli.main import app

pytestmark = [pytest.mark.slow, pytest.mark.sumo, pytest.mark.torch]
TINY = REPO / "configs" / "experiments" / "tiny.yaml"
RUNS = 8


def _results(out):
    # The runner renames temporary folders while we walk the tree: a vanished entry means "look again".
    for _ in range(20):
        try:
            return {p: p.stat().st_mtime_ns for p in out.glob("runs/**/result.json")}
        except FileNotFoundError:
            time.sleep(0.05)
    raise AssertionError(f"{out}: the run tree kept changing while it was listed")


def _start(out, log):
    code = "from roadscene2vec.cli.main import main; main()"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-c", code, "experiment", str(TINY), "--out", str(out)],
                            stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)


def test_killed_experiment_resumes_without_repeating_finished_runs(tmp_path):
    out = tmp_path / "tiny"
    with open(tmp_path / "first.log", "wb") as log:
        process = _start(out, log)
        try:
            deadline = time.monotonic() + 300
            while len(_results(out)) < 2 and process.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
        finally:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    first = _results(out)
    assert 2 <= len(first) < RUNS, (tmp_path / "first.log").read_text(errors="replace")[-3000:]

    result = CliRunner().invoke(app, ["experiment", str(TINY), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert f"{RUNS - len(first)} run(s) done now, {len(first)} reused, 0 failed, of {RUNS}" in result.output
    after = _results(out)
    assert len(after) == RUNS
    assert {p: after[p] for p in first} == first  # finished runs were not repeated
    summary = (out / "summary.md").read_text()
    assert "| Metric | Dataset | mrgcn | mrgin |" in summary and " ± " in summary
    assert "| AUC | highway |" in summary and "| AUC | urban |" in summary
    assert (out / "plots" / "bars-risk.png").is_file() and len(list((out / "plots" / "roc").glob("*.png"))) == 4
    assert len(list((out / "datasets" / "highway").glob("*_highway-lanechange"))) == 20


def _group_members(pgid: int) -> list[int]:
    """Live processes of process group ``pgid`` (from /proc; zombies do not count)."""
    members = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = open(f"/proc/{entry}/stat", encoding="ascii").read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(entry))
    return members


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table from /proc")
def test_sigterm_stops_the_experiment_and_its_worker_processes(tmp_path):
    out = tmp_path / "out"
    with open(tmp_path / "log", "w") as log:
        code = "from roadscene2vec.cli.main import main; main()"
        process = subprocess.Popen([sys.executable, "-c", code, "experiment", str(TINY), "--out", str(out),
                                    "--workers", "2"], stdout=log, stderr=subprocess.STDOUT,
                                   env={**os.environ, "OMP_NUM_THREADS": "1"}, start_new_session=True)
        try:
            deadline = time.monotonic() + 300
            while not _results(out) and process.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
            assert process.poll() is None and len(_group_members(process.pid)) >= 3, "no workers to stop"
            process.send_signal(signal.SIGTERM)  # the experiment process only, as `kill PID` does
            assert process.wait(timeout=60) == 130
            deadline = time.monotonic() + 20
            while _group_members(process.pid) and time.monotonic() < deadline:
                time.sleep(0.2)
            assert _group_members(process.pid) == [], "worker processes outlived the experiment"
        finally:
            try:
                os.killpg(process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            process.wait()
    assert "interrupted" in (tmp_path / "log").read_text(errors="replace")
