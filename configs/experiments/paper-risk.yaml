# The paper's risk-assessment table (roadscene2vec, KBS 2022, table "Risk assessment"; see
# docs/../shared reference §9.1) on generated data: highway lane-change sets of 271 and 1043 clips
# (the paper's 271-syn and 1043-syn were CARLA lane changes), MRGCN and MRGIN on scene graphs,
# CNN+LSTM and ResNet-50 on the dash-cam frames; 5 stratified 7:3 splits, model selection on a
# validation part carved from each training part only.
#   rs2v experiment configs/experiments/paper-risk.yaml --out runs/paper-risk --workers 2
name: paper-risk
description: Risk assessment (sequence classification), paper protocol, generated highway lane changes.
datasets:
  syn-271:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 271, seed: 271, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
  syn-1043:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 1043, seed: 1043, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
extraction:
  # Placeholder until the risk-assessment preset is chosen from the ablation (issue #10, item 3).
  risk: {rules: default, kinematic_features: true}
models:
  mrgcn: {train_config: ../train-risk.yaml}
  mrgin: {train_config: ../train-risk.yaml, overrides: [model.name=mrgin]}
  cnn_lstm:
    train_config: ../train-risk-cnn-lstm.yaml
    frames: {size: 64x64, color: rgb, frames_limit: 8}
  resnet50:
    train_config: ../train-risk-resnet50.yaml
    frames: {size: 64x64, color: rgb, frames_limit: 8}
tasks:
  risk: {kind: sequence_classification}
protocol: {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
overrides: [logging.tensorboard=false]
