"""Clip folders -> store, end to end on one core: ours vs the original's ``CarlaExtractor.load()``.

Generates highway clips (SUMO, no images; or takes ``--data DIR``), then times, each in its own
process pinned to one core with one thread:

* ``first ingest``: ``extract_dataset`` (read clip JSON, extract, write the store and its raw
  tables), and the whole ``rs2v extract`` command including interpreter start-up (with the
  package's bytecode compiled beforehand, as an installed package has it);
* ``re-extraction``: ``reextract_store`` from that store's raw tables with another config (the
  default rules with distances in metres), in a process of its own as ``rs2v extract
  --from-store`` runs (not in the first ingest's, whose heap is warm), and the whole
  ``rs2v extract --from-store`` command including interpreter start-up;
* ``original`` (with ``--original PATH``, an export of AICPS/roadscene2vec outside this
  repository, run with ``PYTHONPATH=PATH`` and ``--original-python``): ``CarlaExtractor.load()``
  with its default config on the same folders, counting the clips it extracts whole, and its
  process from its launch to the end of ``load()`` (start-up, imports, config, extraction: what
  a user of it waits for), against which the two commands are compared.

Prints seconds, frames/s and the ratios measured in this one run (by wall time, and by CPU time,
which other processes on a busy machine disturb less), plus the load average. Our figures are
medians of ``--repeat`` fresh-process runs (default 5), each writing new stores (nothing to
delete first), the original's of ``--original-repeat`` (default 3), alternated with ours. Run:
``python benchmarks/bench_ingest.py --original /tmp/rs2v-original --original-python /tmp/venv/bin/python``.
With ``--clips 1043`` (the paper's dataset size; about 8 minutes, most of it the original's three
runs) the stores have 9 parts, so the work done once per process weighs less than on 100 clips.
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OURS = """
import json, sys, time
from pathlib import Path
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.ingest import ExtractOptions, extract_dataset
from roadscene2vec.ingest.reextract import reextract_store
mode, data, store, again, other = sys.argv[1], *map(Path, sys.argv[2:6])
t, c = time.perf_counter(), time.process_time()
if mode == "first":
    report = extract_dataset(data, store, load_extraction_config(), ExtractOptions())
else:
    report = reextract_store(store, again, load_extraction_config(other), ExtractOptions())
seconds, cpu = time.perf_counter() - t, time.process_time() - c
print(json.dumps({mode + "_s": seconds, mode + "_cpu_s": cpu, mode + "_frames": report.frames, mode + "_clips": report.written}))
"""

ORIGINAL = """
import glob, json, sys, time, io, contextlib
from roadscene2vec.util.config_parser import configuration
from roadscene2vec.scene_graph.extraction.carla_extractor import CarlaExtractor
root, data = sys.argv[1:3]
conf = configuration(root + "/roadscene2vec/config/scenegraph_extraction_config.yaml", from_function=True)
conf.dataset_type = "carla"
conf.location_data["input_path"] = data
extractor = CarlaExtractor(conf)
out = io.StringIO()
t, c = time.perf_counter(), time.process_time()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
    extractor.load()
seconds, cpu, ended = time.perf_counter() - t, time.process_time() - c, time.time()
graphs = extractor.dataset.scene_graphs
whole = 0
for folder in sorted(glob.glob(data + "/*_*/scene_raw/*.json")):
    seq = int(folder.split("/")[-3].split("_")[0])
    whole += len(graphs.get(seq, {})) == len(json.load(open(folder)))
import roadscene2vec
print(json.dumps({"s": seconds, "cpu_s": cpu, "graphs": sum(map(len, graphs.values())), "clips": len(graphs),
                  "whole": whole, "problems": out.getvalue().count("We have problem"), "ended": ended,
                  "module": roadscene2vec.__file__}))
"""


def _pinned(cmd: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    core = min(os.sched_getaffinity(0))
    full = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", **(env or {})}
    return subprocess.run(cmd, env=full, capture_output=True, text=True, check=True,
                          preexec_fn=lambda: os.sched_setaffinity(0, {core}))  # fmt: skip


def _last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=100)
    parser.add_argument("--data", type=Path, help="existing clip folders (default: generate --clips highway clips)")
    parser.add_argument("--original", type=Path, help="export of the original repository (skip its column if absent)")
    parser.add_argument("--original-python", default=sys.executable, help="interpreter for the original")
    parser.add_argument("--repeat", type=int, default=5, help="runs of ours, each in a fresh process (medians)")
    parser.add_argument("--original-repeat", type=int, default=3, help="runs of the original, alternated with ours (medians)")
    parser.add_argument("--keep", action="store_true", help="keep the stores and generated clips (the folder is printed)")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rs2v-bench-ingest-"))
    try:
        _run(args, work)
    finally:
        if args.keep:
            print(f"kept {work}")
        else:  # 15 stores of 100 clips each: about 80 MB per run, which runs left behind before
            shutil.rmtree(work, ignore_errors=True)


def _run(args: argparse.Namespace, work: Path) -> None:
    data = args.data
    rs2v = str(Path(sys.executable).with_name("rs2v"))
    if data is None:
        data = work / "data"
        _pinned([rs2v, "generate", "--out", str(data), "--clips", str(args.clips), "--no-images", "--seed", "0"])
    # The package's bytecode compiled first, as a wheel install (or any earlier run of the
    # package) has it: otherwise, under PYTHONDONTWRITEBYTECODE, every command would compile
    # our modules from source again and the command's figure would measure the compiler.
    import roadscene2vec

    compileall.compile_dir(str(Path(roadscene2vec.__file__).parent), quiet=1)
    load = os.getloadavg()
    other = work / "metres.yaml"
    other.write_text("units: metres\n")
    # Ours takes well under a second, so one run catches the machine's hiccups (the same code
    # gave 0.33-0.60 s CPU in five runs on a quiet machine): each figure is the median of
    # --repeat runs, each in a fresh process (every first ingest cold). The original's runs
    # (--original-repeat, medians too) alternate with ours, so that both sides see the machine
    # in the same state: its speed drifts by a fifth over minutes here.
    env = {"PYTHONPATH": str(args.original)} if args.original is not None else {}
    runs, commands, re_commands, originals = [], [], [], []
    for k in range(max(args.repeat, args.original_repeat if args.original is not None else 0)):
        if k < args.repeat:
            stores = [str(work / f"s1-{k}"), str(work / f"s2-{k}"), str(other)]
            run = _last_json(_pinned([sys.executable, "-c", OURS, "first", str(data), *stores]).stdout)
            run.update(_last_json(_pinned([sys.executable, "-c", OURS, "re", str(data), *stores]).stdout))
            runs.append(run)
            started = time.perf_counter()
            _pinned([rs2v, "extract", "--input", str(data), "--out", str(work / f"s3-{k}")])
            commands.append(time.perf_counter() - started)
            started = time.perf_counter()
            _pinned([rs2v, "extract", "--from-store", stores[0], "--config", str(other), "--out", str(work / f"s4-{k}")])
            re_commands.append(time.perf_counter() - started)
        if args.original is not None and k < args.original_repeat:
            started = time.time()  # the wall clock, as the process reports when its load() ended
            one = _last_json(_pinned([args.original_python, "-c", ORIGINAL, str(args.original), str(data)], env).stdout)
            # From the launch to the end of load(): not the clip count done afterwards for this report.
            originals.append({**one, "process_s": one["ended"] - started})
    ours = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
    spread = {key: (min(r[key] for r in runs), max(r[key] for r in runs)) for key in ("first_s", "re_s")}
    cli_s, re_cli_s = statistics.median(commands), statistics.median(re_commands)
    frames = ours["first_frames"]
    print(f"ours: medians of {args.repeat} runs; first ingest {spread['first_s'][0]:.2f}-{spread['first_s'][1]:.2f} s, "
          f"re-extraction {spread['re_s'][0]:.2f}-{spread['re_s'][1]:.2f} s, commands {min(commands):.2f}-{max(commands):.2f} s "
          f"and {min(re_commands):.2f}-{max(re_commands):.2f} s")
    print(f"clips {ours['first_clips']}, frames {frames}; load average before the run {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"ours, first ingest (extract_dataset)     {ours['first_s']:7.2f} s  {frames / ours['first_s']:9.0f} frames/s")
    print(f"ours, rs2v extract command (incl. start) {cli_s:7.2f} s  {frames / cli_s:9.0f} frames/s")
    print(f"ours, re-extraction from raw (metres)    {ours['re_s']:7.2f} s  {ours['re_frames'] / ours['re_s']:9.0f} frames/s")
    print(f"ours, rs2v extract --from-store command  {re_cli_s:7.2f} s  {ours['re_frames'] / re_cli_s:9.0f} frames/s")
    if args.original is not None:
        for one in originals:
            assert one["module"].startswith(str(args.original)), one["module"]
        orig = {**originals[0], "s": statistics.median(o["s"] for o in originals),
                "cpu_s": statistics.median(o["cpu_s"] for o in originals),
                "process_s": statistics.median(o["process_s"] for o in originals)}  # fmt: skip
        print(f"original CarlaExtractor.load()           {orig['s']:7.2f} s  {orig['graphs'] / orig['s']:9.0f} frames/s "
              f"({orig['graphs']} graphs; {orig['whole']} of {ours['first_clips']} clips whole, {orig['problems']} crashed; "
              f"median of {len(originals)} runs, {min(o['s'] for o in originals):.2f}-{max(o['s'] for o in originals):.2f} s)")
        per_frame = orig["s"] / max(orig["graphs"], 1)
        print(f"ratio first ingest / original (per frame): {per_frame * frames / ours['first_s']:.1f}x "
              f"(command incl. start-up: {per_frame * frames / cli_s:.1f}x)")
        print(f"ratio re-extraction / original (per frame): {per_frame * ours['re_frames'] / ours['re_s']:.1f}x")
        # What a user waits for on both sides: a command from its start against the original's
        # whole process (its imports and config included).
        whole = orig["process_s"] / max(orig["graphs"], 1)
        print(f"commands from start-up against the original's whole process ({orig['process_s']:.2f} s): "
              f"first ingest {whole * frames / cli_s:.1f}x, re-extraction {whole * ours['re_frames'] / re_cli_s:.1f}x")
        # CPU time: the same ratios, less disturbed by other processes on a busy machine.
        cpu = orig["cpu_s"] / max(orig["graphs"], 1)
        print(f"by CPU time: first ingest {cpu * frames / ours['first_cpu_s']:.1f}x, "
              f"re-extraction {cpu * ours['re_frames'] / ours['re_cpu_s']:.1f}x "
              f"(ours {ours['first_cpu_s']:.2f} / {ours['re_cpu_s']:.2f} s, original {orig['cpu_s']:.2f} s)")
    print(f"load average after the run {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
