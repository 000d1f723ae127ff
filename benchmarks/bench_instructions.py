"""Instructions executed by the first ingest and the re-extraction (valgrind), against another checkout.

Wall time on these machines moves by a sixth between identical runs (the kernel's share above
all: page faults, file copies), which hides a change of a few per cent. The instructions a run
executes hardly move (about 1 % here), so this script counts them: each run under
``valgrind --tool=cachegrind --cache-sim=no``, its imports counted in a run of their own and
subtracted. ``--baseline-src`` measures another checkout's ``src/`` in the same way and in the
same run (e.g. ``git worktree add /tmp/base HEAD~3`` then ``--baseline-src /tmp/base/src``).

Instruction counts are not time: they leave out the kernel and the cost of memory, so they
show whether a change removes work, not what the user waits for (``bench_ingest.py`` says that).
Needs valgrind on PATH; takes about a minute per measured run. Run:
``python benchmarks/bench_instructions.py --data DIR [--baseline-src OTHER/src]``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

RUN = """
import sys
from pathlib import Path
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest import ExtractOptions, extract_dataset
from roadscene2vec.ingest.reextract import reextract_store
mode, data, store, again = sys.argv[1], *map(Path, sys.argv[2:5])
first, other = load_extraction_config(), load_extraction_config(preset="metres")
if mode == "first":
    extract_dataset(data, store, first, ExtractOptions(overwrite=True))
elif mode == "re":
    reextract_store(store, again, other, ExtractOptions(overwrite=True))
"""


def _instructions(src: Path, mode: str, data: Path, store: Path, again: Path) -> int:
    """Instructions of one ``mode`` run (``imports``, ``first`` or ``re``) with ``src`` on the path."""
    env = {**os.environ, "PYTHONPATH": str(src), "PYTHONHASHSEED": "0", "PYDANTIC_DISABLE_PLUGINS": "__all__",
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}  # fmt: skip
    cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
           sys.executable, "-c", RUN, mode, str(data), str(store), str(again)]  # fmt: skip
    if shutil.which("setarch"):  # the same addresses every run: fewer hash-order differences
        cmd = ["setarch", os.uname().machine, "-R", *cmd]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    found = re.search(r"I\s+refs:\s+([\d,]+)", done.stderr)
    if found is None:
        raise SystemExit(f"valgrind printed no instruction count:\n{done.stderr[-2000:]}")
    return int(found.group(1).replace(",", ""))


def _measure(src: Path, data: Path, work: Path, repeat: int) -> dict[str, float]:
    """Median instructions (millions) of the first ingest and the re-extraction, imports subtracted."""
    store, again = work / "store", work / "again"
    env = {**os.environ, "PYTHONPATH": str(src)}
    # Both outputs exist before the counted runs, so that every counted run overwrites the same.
    for mode in ("first", "re"):
        subprocess.run([sys.executable, "-c", RUN, mode, str(data), str(store), str(again)], env=env, check=True)
    out = {}
    for mode in ("first", "re"):
        counts = sorted(_instructions(src, mode, data, store, again) - _instructions(src, "imports", data, store, again)
                        for _ in range(repeat))  # fmt: skip
        out[mode] = counts[len(counts) // 2] / 1e6
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="clip folders (e.g. made by bench_ingest.py or rs2v generate)")
    parser.add_argument("--baseline-src", type=Path, help="another checkout's src/ folder, measured in the same run")
    parser.add_argument("--repeat", type=int, default=1, help="counted runs per figure (median)")
    args = parser.parse_args()
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not on PATH: install it (Debian: apt install valgrind) to count instructions")
    if args.baseline_src is not None and not (args.baseline_src / "roadscene2vec").is_dir():
        raise SystemExit(f"--baseline-src {args.baseline_src}: expected a src/ folder holding roadscene2vec/")
    ours_src = Path(__file__).resolve().parents[1] / "src"
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-instr-") as tmp:
        work = Path(tmp)
        ours = _measure(ours_src, args.data, work / "ours", args.repeat)
        base = None if args.baseline_src is None else _measure(args.baseline_src, args.data, work / "base", args.repeat)
    clips = sum(1 for p in args.data.iterdir() if p.is_dir())
    print(f"instructions (valgrind, millions; imports subtracted; {clips} clip folders, {args.repeat} run(s) each):")
    for mode, label in (("first", "first ingest"), ("re", "re-extraction (metres)")):
        line = f"  {label:24s} ours {ours[mode]:8.0f}"
        if base is not None:
            line += f"  baseline {base[mode]:8.0f}  ours/baseline {ours[mode] / base[mode]:.3f}"
        print(line)


if __name__ == "__main__":
    main()
