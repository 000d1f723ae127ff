# The image baselines of paper-risk.yaml (CNN+LSTM and ResNet-50) on the 1043-clip set, which
# paper-risk.yaml generates without camera images (so that its graph models' part stays within
# minutes). Same generator spec and seed as paper-transfer.yaml's sumo-1043 (the same clips, with
# images); the same protocol, frames and training settings as the 271-clip image cells. On 2 cores:
# generating the clips with images about 3 minutes (2026-12-25), each CNN+LSTM run 8-19 minutes and
# each ResNet-50 run 11-18 minutes (2 workers).
# One model only: --cells 'risk/syn-1043/*/resnet50'.
#   rs2v experiment -c configs/experiments/paper-risk-cnn-1043.yaml -o runs/paper-risk-cnn-1043 --workers 2
name: paper-risk-cnn-1043
description: Risk assessment, paper protocol, the image baselines (CNN+LSTM, ResNet-50) on 1043 generated highway lane changes.
datasets:
  syn-1043:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 1043, seed: 1043, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
models:
  cnn_lstm:
    train_config: ../train-risk-cnn-lstm.yaml
    frames: {size: 96x40, color: rgb, frames_limit: 16, crop: [0, 0.45, 1, 1]}  # the road band
  resnet50:  # as in paper-risk.yaml
    train_config: ../train-risk-resnet50.yaml
    frames: {size: 64x64, color: rgb, frames_limit: 8}
tasks:
  risk: {kind: sequence_classification}
protocol: {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
overrides: [logging.tensorboard=false, training.patience=10]
