"""Experiment runtime: the graph models' part of ``paper-risk`` on the 1043-clip set, command to tables.

Runs ``rs2v experiment configs/experiments/paper-risk.yaml --cells 'risk/syn-1043/risk-path/mrg*'`` (MRGCN
and MRGIN, 5 splits each = 10 training runs, preceded by generating the 1043 clips without images
and extracting their graphs) with ``--workers 2`` in a fresh folder, and prints the wall time of
each phase, the training time per run, and the total against the issue's 15-minute target on
2 cores. The figure a user waits for is the total (command start to ``summary.md``); the per-run
training time is an inner figure, printed beside it. Load on the machine slows every phase: the
load average is printed too.

Run: ``.venv/bin/python benchmarks/bench_experiment.py [--out DIR] [--cells PATTERN ...]``
(about 15-30 minutes on 2 quiet cores).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "experiments" / "paper-risk.yaml"
TARGET_S = 15 * 60.0


def _phase_times(out: Path) -> dict[str, float]:
    """Training seconds per finished run (from each run's result.json)."""
    times = {}
    for path in sorted(out.glob("runs/**/result.json")):
        result = json.loads(path.read_text(encoding="utf-8"))
        seconds = (result.get("durations_s") or {}).get("run")
        if isinstance(seconds, int | float):
            times[str(path.parent.relative_to(out / "runs"))] = float(seconds)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="Output folder (default: a temporary one).")
    parser.add_argument("--cells", action="append", default=None,
                        help="Cell pattern (default: risk/syn-1043/risk-path/mrg*).")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    cells = args.cells or ["risk/syn-1043/risk-path/mrg*"]
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-exp-") as tmp:
        out = args.out or Path(tmp) / "out"
        command = [str(Path(sys.executable).with_name("rs2v")), "experiment", "--config", str(CONFIG), "--out", str(out),
                   "--workers", str(args.workers), *[f"--cells={c}" for c in cells]]
        load_before = os.getloadavg()
        start = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, check=False)
        total = time.perf_counter() - start
        if done.returncode != 0:
            print(f"rs2v experiment failed with exit code {done.returncode}", file=sys.stderr)
            return 1
        runs = _phase_times(out)
        print(f"cells {cells}, {len(runs)} runs, --workers {args.workers}, load average before "
              f"{load_before[0]:.1f}, after {os.getloadavg()[0]:.1f}")
        print(f"command start to summary.md: {total:.0f} s = {total / 60:.1f} min "
              f"({total / TARGET_S:.2f}x the 15-minute target: {'met' if total <= TARGET_S else 'NOT met'})")
        if runs:
            print(f"(inner figure) training per run: median {statistics.median(runs.values()):.0f} s, "
                  f"sum {sum(runs.values()):.0f} s over {len(runs)} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
