# A tiny grid for the test suite and for trying the runner (about a minute on 2 cores):
# 2 generated datasets x 2 graph models x 2 splits of the paper's protocol, short clips, 2 epochs.
#   rs2v experiment configs/experiments/tiny.yaml --out /tmp/rs2v-tiny
name: tiny
description: Smoke test of rs2v experiment (not a benchmark; the data is far too small to learn).
datasets:
  highway:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 20, seed: 2, duration_s: 6,
               fps_hz: 5, images: false, topdown: false, risky_share: 0.7}
  urban:
    generate: {simulator: sumo, scenarios: [urban], clips: 20, seed: 2, duration_s: 6,
               fps_hz: 5, images: false, topdown: false, risky_share: 0.7}
extraction:
  risk: {rules: default, kinematic_features: true}
models:
  mrgcn:
    train_config: ../train-risk.yaml
    overrides: ["model.hidden_dims=[16,16]", data.batch_size=8]
  mrgin:
    train_config: ../train-risk.yaml
    overrides: [model.name=mrgin, "model.hidden_dims=[16,16]", data.batch_size=8]
tasks:
  risk: {kind: sequence_classification}
protocol: {kind: paper, splits: 2, test_fraction: 0.3, val_fraction: 0.2, seed: 0}
overrides: [training.epochs=2, training.patience=null, logging.tensorboard=false]
