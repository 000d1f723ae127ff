"""DDP throughput: one training process against ``training.strategy: ddp`` with 2 CPU processes (gloo).

Trains the same model on the same synthetic store (the test kit's learnable clips,
``tests/fixtures/train_synthetic.py``) with one process and with two DDP processes, each for 1 and
for ``--epochs`` epochs. It prints, per setting, the wall time of the whole fit (DDP includes
starting the processes and the process group) and the marginal training throughput in clips per
second, ``train clips x (epochs - 1) / (t(epochs) - t(1))``, which leaves start-up out; then the
2-process / 1-process ratio of both. On the project's shared 2-core machine a ratio near or
below 1 is expected: the two ranks compete with each other (and other jobs) for the same cores,
and the batches of small graphs leave little work per rank to overlap the gradient all-reduce
with. DDP pays off with more cores or GPUs per node.

Run: ``.venv/bin/python benchmarks/bench_ddp.py [--clips 96] [--epochs 4] [--batch-size 16]``
(a few minutes).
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


def _fit_seconds(store: Path, out: Path, overrides: list[str]) -> tuple[float, int]:
    config = load_train_config(None, [*BASE, *overrides]).config
    started = time.perf_counter()
    result = fit(config, store, output_dir=out, write_report_files=False)
    return time.perf_counter() - started, len(result.split.train)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--clips", type=int, default=96)
    parser.add_argument("--epochs", type=int, default=4)
    parser.add_argument("--batch-size", type=int, default=16)
    args = parser.parse_args()
    if args.epochs < 2:
        parser.error("--epochs: expected >= 2 (the marginal throughput needs two lengths)")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-ddp-") as tmp:
        root = Path(tmp)
        store = write_store(root / "store", args.clips, seed=0)
        rows = {}
        for name, extra in (("1 process", []), ("2 DDP processes", ["training.strategy=ddp", "training.devices=2"])):
            times = {}
            for epochs in (1, args.epochs):
                overrides = [*extra, f"training.epochs={epochs}", f"data.batch_size={args.batch_size}"]
                times[epochs], n_train = _fit_seconds(store, root / f"{name}-{epochs}".replace(" ", "-"), overrides)
            marginal = n_train * (args.epochs - 1) / max(times[args.epochs] - times[1], 1e-9)
            rows[name] = (times[args.epochs], n_train * args.epochs / times[args.epochs], marginal)
            print(f"{name:>16}: {args.epochs} epochs in {times[args.epochs]:6.1f} s (1 epoch {times[1]:5.1f} s), "
                  f"{rows[name][1]:6.1f} clips/s overall, {marginal:6.1f} clips/s per extra epoch ({n_train} train clips)")
        one, two = rows["1 process"], rows["2 DDP processes"]
        print(f"ratio 2 DDP / 1 process: overall {two[1] / one[1]:.2f}, per extra epoch {two[2] / one[2]:.2f}")


if __name__ == "__main__":
    main()
