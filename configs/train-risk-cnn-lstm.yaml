# Risk assessment (one label per clip) with the CNN+LSTM baseline (Yurtsever et al. 2019; the
# original's cnn_lstm) on preprocessed dash-cam frames: a CNN per frame, an LSTM over the clip.
# Gradients are zeroed every step and inputs normalised (both missing in the original).
# The defaults below are the ones that learn on generated risk sets (README, "Image baselines"):
# the original's encoder (two convolutions, then an 8x8 average pool) and its final-state readout
# stayed at chance there; `encoder: original` and `temporal: lstm_last` give the original's model.
# Frames: the road band (the lower 55 % of the image, where the cars are), 96x40, 16 per clip:
#   rs2v preprocess --input DATASET --out PRE --size 96x40 --crop 0,0.45,1,1 --frames-limit 16
#   rs2v train --store PRE --config configs/train-risk-cnn-lstm.yaml --out runs/risk-cnn-lstm
#   rs2v evaluate --checkpoint runs/risk-cnn-lstm --store PRE
task: sequence_classification
seed: 0
model:
  name: cnn_lstm
  temporal: lstm_max    # lstm_max | lstm_last (the original) | lstm_attn | lstm_sum | mean
  lstm_input_dim: 64    # per-frame vector (the deep encoder's 64 channels, no projection)
  lstm_hidden_dim: 32   # LSTM width
  dropout: 0.1
  options:
    encoder: deep       # deep (4 conv blocks, global max pool) | original
    batch_norm: true    # the original's bnorm (here over the feature channels)
    # in_channels is taken from the dataset (3 colour, 1 grey)
    # augment: [hflip, shift]  # training-time clip mirroring/shifts; with epochs 60 and patience 15
    #                          # a little better on 4 of 5 splits at twice the time (README)
data:
  val_fraction: 0.15
  test_fraction: 0.15
  class_weights: balanced
  batch_size: 8
training:
  epochs: 30
  learning_rate: 0.001
  weight_decay: 0.0005
  monitor: val_loss
  patience: 10
  threshold: 0.5
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled
