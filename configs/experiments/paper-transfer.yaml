# Transfer without adaptation (the paper's transfer table, on generated data): train on the source's
# split-i training part, score the selected checkpoint on all of the target (original = the
# source's split-i test part). Pairs: SUMO -> highway-env, 271 -> 1043 clips, highway -> urban, and
# ground-truth graphs -> graphs built from the dash-cam images, with the oracle detector and with a
# detector the runner trains on other simulated clips (same clips: scored on the split's test clips
# only). Only the transfer sources are trained (grid.cells: []). Training the detector takes about
# an hour on 2 cores and extracting the 271 clips with it about 40 minutes; leave the last pair
# out with --cells or by commenting it to skip them.
#   rs2v experiment configs/experiments/paper-transfer.yaml --out runs/paper-transfer --workers 2
name: paper-transfer
description: Transfer learning (original / transfer accuracy and AUC), paper protocol.
datasets:
  sumo-271:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 271, seed: 271, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
  sumo-1043:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 1043, seed: 1043, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
  highway-env-271:  # needs the highway extra (pip install roadscene2vec[highway])
    generate: {simulator: highway-env, scenarios: [highway-lanechange], clips: 271, seed: 27, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
  urban-271:
    generate: {simulator: sumo, scenarios: [urban], clips: 271, seed: 2711, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
extraction:  # the risk preset paper-risk.yaml uses (the earlier runs of this file used `risk`)
  risk-path: {rules: risk-path}
  risk-path-oracle: {rules: risk-path, source: images, detector: oracle}
  risk-path-detector: {rules: risk-path, source: images, detector: "trained:sumo-highway"}
detectors:
  # = rs2v train-detector --simulate 40 --examples 100 --steps 1500 (the recipe of `make fidelity`):
  # 40 SUMO highway clips simulated from seed 0 (not clips of the datasets above) and 100 example scenes.
  sumo-highway: {simulate: 40, scenario: highway-lanechange, examples: 100, steps: 1500, seed: 0}
models:
  mrgcn: {train_config: ../train-risk.yaml}
  cnn_lstm:
    train_config: ../train-risk-cnn-lstm.yaml
    frames: {size: 96x40, color: rgb, frames_limit: 16, crop: [0, 0.45, 1, 1]}  # as in paper-risk.yaml
tasks:
  risk: {kind: sequence_classification}
grid:
  cells: []
  # As in paper-risk.yaml on its 271-clip set (the same clips: same generator spec and seed).
  overrides:
    - {dataset: sumo-271, model: mrgcn, overrides: [training.restarts=3, training.patience=10]}
protocol: {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
transfer:
  - {train: sumo-271/risk-path, test: highway-env-271/risk-path}   # SUMO -> highway-env
  - {train: sumo-271/risk-path, test: sumo-1043/risk-path}         # 271 -> 1043 clips
  - {train: sumo-271/risk-path, test: urban-271/risk-path}         # highway -> urban
  - {train: sumo-271/risk-path, test: sumo-271/risk-path-oracle}   # ground-truth graphs -> image graphs (oracle boxes)
  - {train: sumo-271/risk-path, test: sumo-271/risk-path-detector} # ... (the trained detector's boxes)
overrides: [logging.tensorboard=false]
