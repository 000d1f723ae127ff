#!/usr/bin/env bash
# Reproduce the README's fidelity table: train a detector on simulated renders, then compare image
# extraction (oracle boxes and the trained detector) with ground-truth extraction on held-out
# highway clips. CPU only; the detector training is the long part (about an hour on 2 cores).
#
#   bash scripts/fidelity-highway.sh [WORK_DIR]      (default: fidelity-run/)
#
# Rerunning after an interruption skips a finished detector and resumes the generation; an
# unfinished training starts again.
set -euo pipefail
WORK=${1:-fidelity-run}
RS2V=${RS2V:-.venv/bin/rs2v}
PY=${PY:-.venv/bin/python}
STEPS=${STEPS:-1500}
THREADS=${THREADS:-2}
mkdir -p "$WORK"

finished() {  # a detector.json written at the end of training (snapshots say "partial")
  [ -f "$1" ] && "$PY" -c 'import json, sys; sys.exit(json.load(open(sys.argv[1]))["training"].get("partial", False))' "$1"
}
if ! finished "$WORK/detector/detector.json"; then
  # 40 highway clips simulated in memory (every 4th frame) + 100 hand-built example scenes.
  "$RS2V" train-detector --simulate 40 --scenario highway-lanechange --examples 100 --every 4 \
    --steps "$STEPS" --threads "$THREADS" --seed 0 --out "$WORK/detector"
fi
# Held-out clips: another seed than any training clip.
"$RS2V" generate --scenario highway-lanechange --clips 10 --seed 123 --no-topdown --out "$WORK/eval-highway"
"$RS2V" fidelity --input "$WORK/eval-highway" --every 2 --detector oracle --detector "$WORK/detector" \
  --json "$WORK/fidelity-highway.json"
