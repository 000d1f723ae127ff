"""DDP throughput: one training process against ``training.strategy: ddp`` with 2 CPU processes (gloo).

Trains the same model on the same synthetic store (the test kit's learnable clips,
``tests/fixtures/train_synthetic.py``) with one process and with two DDP processes, and prints
per setting the wall time of the whole fit (DDP includes starting the processes and the process
group, some 20-50 s on a loaded machine) and the training throughput in clips per second over
the epochs after the first (``FitResult.round_seconds``: training + validation of each epoch, as
rank 0 measured it), then the 2-process / 1-process ratio. On the project's shared 2-core
machine a ratio near or below 1 is expected: the two ranks compete with each other (and other
jobs) for the same cores, and batches of small graphs leave each rank little work to overlap the
gradient all-reduce with. DDP pays off with more cores per process, or GPUs.

Run: ``.venv/bin/python benchmarks/bench_ddp.py [--clips 192] [--epochs 5] [--batch-size 16]``
(one to three minutes).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

# The synthetic clips are the test kit's (tests/fixtures), not part of the package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from fixtures.train_synthetic import write_store  # noqa: E402
from roadscene2vec.train.config import load_train_config  # noqa: E402
from roadscene2vec.train.fit import fit  # noqa: E402

BASE = ["model.dropout=0", "training.patience=null", "training.accelerator=cpu", "logging.tensorboard=false",
        "logging.csv=false"]


def _fit(store: Path, out: Path, overrides: list[str]):
    config = load_train_config(None, [*BASE, *overrides]).config
    started = time.perf_counter()
    result = fit(config, store, output_dir=out, write_report_files=False)
    return time.perf_counter() - started, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--clips", type=int, default=192)
    parser.add_argument("--epochs", type=int, default=5)
    parser.add_argument("--batch-size", type=int, default=16)
    args = parser.parse_args()
    if args.epochs < 2:
        parser.error("--epochs: expected >= 2 (the first epoch is left out as warm-up)")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {args.clips} clips, "
          f"{args.epochs} epochs, batch size {args.batch_size}")
    settings = {"1 process": [], "2 DDP processes": ["training.strategy=ddp", "training.devices=2"]}
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-ddp-") as tmp:
        root = Path(tmp)
        store = write_store(root / "store", args.clips, seed=0)
        rate = {}
        for name, extra in settings.items():
            overrides = [*extra, f"training.epochs={args.epochs}", f"data.batch_size={args.batch_size}"]
            wall, result = _fit(store, root / name.replace(" ", "-"), overrides)
            later = result.round_seconds[1:]
            rate[name] = len(result.split.train) * len(later) / sum(later)
            print(f"{name:>16}: fit {wall:6.1f} s wall; epochs 2-{args.epochs}: "
                  f"{', '.join(f'{s:.2f}' for s in later)} s -> {rate[name]:6.1f} train clips/s "
                  f"({len(result.split.train)} train clips, best epoch {result.best_epoch})")
        print(f"throughput ratio 2 DDP processes / 1 process: {rate['2 DDP processes'] / rate['1 process']:.2f}")


if __name__ == "__main__":
    main()
