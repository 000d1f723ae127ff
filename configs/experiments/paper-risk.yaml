# The paper's risk-assessment table (roadscene2vec, KBS 2022, table "Risk assessment"; see
# docs/../shared reference §9.1) on generated data: highway lane-change sets of 271 and 1043 clips
# (the paper's 271-syn and 1043-syn were CARLA lane changes), MRGCN and MRGIN on scene graphs,
# CNN+LSTM and ResNet-50 on the dash-cam frames; 5 stratified 7:3 splits, model selection on a
# validation part carved from each training part only.
# Graphs: preset "risk-path" (the ablation in configs/experiments/ablation-extraction.yaml chose
# "risk"; "risk-path" measures its TTC and headway as the risk labeller does), one-hot node kinds
# as in the paper; MRGCN/MRGIN with configs/train-risk.yaml's head. The image baselines run on the
# 271-clip set (the 1043-clip set is generated without camera images, so that the graph models'
# part takes minutes; paper-risk-cnn-1043.yaml runs the CNN+LSTM and ResNet-50 on that set with images).
#   rs2v experiment -c configs/experiments/paper-risk.yaml -o runs/paper-risk --workers 2
name: paper-risk
description: Risk assessment (sequence classification), paper protocol, generated highway lane changes.
datasets:
  syn-271:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 271, seed: 271, duration_s: 10,
               fps_hz: 10, images: true, topdown: false, risky_share: 0.5}
  syn-1043:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 1043, seed: 1043, duration_s: 10,
               fps_hz: 10, images: false, topdown: false, risky_share: 0.5}
extraction:
  risk-path: {rules: risk-path}
models:
  mrgcn: {train_config: ../train-risk.yaml}
  mrgin: {train_config: ../train-risk.yaml, overrides: [model.name=mrgin]}
  cnn_lstm:
    train_config: ../train-risk-cnn-lstm.yaml
    frames: {size: 96x40, color: rgb, frames_limit: 16, crop: [0, 0.45, 1, 1]}  # the road band
  resnet50:
    train_config: ../train-risk-resnet50.yaml
    frames: {size: 64x64, color: rgb, frames_limit: 8}
tasks:
  risk: {kind: sequence_classification}
grid:
  exclude:
    - {dataset: syn-1043, model: cnn_lstm}
    - {dataset: syn-1043, model: resnet50}
  # 271 clips leave a 28-clip validation part and ~160 training clips: some initialisations never
  # leave the loss plateau (README: split 4 at AUC 0.68 whatever the settings), and patience 5
  # stops MRGIN before it starts learning. Three restarts, the best on validation, and the train
  # configs' patience of 10 (a graph run here takes about a minute).
  overrides:
    - {dataset: syn-271, model: mrgcn, overrides: [training.restarts=3, training.patience=10]}
    - {dataset: syn-271, model: mrgin, overrides: [training.restarts=3, training.patience=10]}
  # The CNN+LSTM fits its training clips within a few epochs, then its validation loss wanders
  # while the validation AUC still rises: patience 5 stopped it too early.
    - {dataset: syn-271, model: cnn_lstm, overrides: [training.patience=10]}
protocol: {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
overrides: [logging.tensorboard=false, training.patience=5]  # early stopping after 5 epochs without improvement (compute budget; 10 in the train configs)
