# Risk assessment (one label per clip) with the CNN+LSTM baseline (Yurtsever et al. 2019; the
# original's cnn_lstm) on preprocessed dash-cam frames: a small CNN per frame, an LSTM over the
# clip, its last hidden state classified. Gradients are zeroed every step and inputs normalised
# (both missing in the original). Run:
#   rs2v preprocess --input DATASET --out PRE --size 128x72 --frames-limit 10   [--color gray]
#   rs2v train --store PRE --config configs/train-risk-cnn-lstm.yaml --out runs/risk-cnn-lstm
#   rs2v evaluate --checkpoint runs/risk-cnn-lstm --store PRE
task: sequence_classification
seed: 0
model:
  name: cnn_lstm
  temporal: lstm_last   # lstm_last (the original) | lstm_attn | lstm_sum | mean
  lstm_input_dim: 50    # per-frame vector
  lstm_hidden_dim: 20   # LSTM width
  dropout: 0.1
  options:
    batch_norm: true    # the original's bnorm (here over the feature channels)
    # in_channels is taken from the dataset (3 colour, 1 grey)
data:
  val_fraction: 0.15
  test_fraction: 0.15
  class_weights: balanced
  batch_size: 8
training:
  epochs: 10
  learning_rate: 0.001
  weight_decay: 0.0005
  monitor: val_loss
  patience: 5
  threshold: 0.5
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled
