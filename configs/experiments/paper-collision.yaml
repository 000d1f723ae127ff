# The paper's collision-prediction table on generated data: per-frame prediction with horizon
# labels (a frame is positive within data.horizon_s = 2 s before the ego's collision), reported
# as per-frame accuracy, ROC-AUC, MCC and the median lead time of the alarm. The 1043-clip set
# asks 30 % of its clips to collide (collision_share, with retries), so that >= 300 collide.
# Colliding clips end at their collision frame (data.after_collision: drop, the default for this
# task). Graphs: preset "risk"; the 1043-clip set has no camera images (see paper-risk.yaml).
#   rs2v experiment configs/experiments/paper-collision.yaml --out runs/paper-collision --workers 2
name: paper-collision
description: Collision prediction (per frame, horizon labels), paper protocol, generated highway lane changes.
datasets:
  syn-271:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 271, seed: 2710, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.6, collision_share: 0.3,
               collision_retries: 3}
  syn-1043:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 1043, seed: 10430, duration_s: 10,
               fps_hz: 10, images: false, topdown: false, risky_share: 0.6, collision_share: 0.3,
               collision_retries: 3}
extraction:
  risk: {rules: risk}
models:
  mrgcn: {train_config: ../train-collision.yaml}
  mrgin: {train_config: ../train-collision.yaml, overrides: [model.name=mrgin]}
  cnn_lstm:
    train_config: ../train-collision-cnn-lstm.yaml
    frames: {size: 64x64, color: rgb, frames_limit: 20}
  resnet50:
    train_config: ../train-risk-resnet50.yaml
    overrides: [task=collision_prediction, model.temporal=lstm_seq, data.frame_labels=horizon, data.horizon_s=2.0]
    frames: {size: 64x64, color: rgb, frames_limit: 20}
tasks:
  collision: {kind: collision_prediction}
grid:  # the image baselines on the 271-clip set only (as in paper-risk.yaml)
  exclude:
    - {dataset: syn-1043, model: cnn_lstm}
    - {dataset: syn-1043, model: resnet50}
protocol: {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
overrides: [logging.tensorboard=false, training.patience=5]  # early stopping after 5 epochs without improvement (compute budget; 10 in the train configs)
