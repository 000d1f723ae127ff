# Collision prediction (one output per frame) with the CNN+LSTM baseline and a sequence LSTM head:
# the logits of frame t see frames 0..t of its clip (the original ran every frame as its own
# length-1 sequence, so it had no temporal context). Frames are positive within `horizon_s`
# seconds before the collision frame (needs clips with known collision labels). Run:
#   rs2v preprocess --input DATASET --out PRE --size 128x72
#   rs2v train --store PRE --config configs/train-collision-cnn-lstm.yaml --out runs/collision-cnn-lstm
#   rs2v evaluate --checkpoint runs/collision-cnn-lstm --store PRE
task: collision_prediction
seed: 0
model:
  name: cnn_lstm
  temporal: lstm_seq    # lstm_seq (causal, per frame) | none (every frame alone, the original)
  lstm_input_dim: 50
  lstm_hidden_dim: 20
  dropout: 0.1
  options:
    batch_norm: true
data:
  frame_labels: horizon # horizon | clip (the clip label on every frame, the original)
  horizon_s: 2.0
  val_fraction: 0.15
  test_fraction: 0.15
  class_weights: balanced   # computed over the training part's frame labels
  batch_size: 8
training:
  epochs: 10
  learning_rate: 0.001
  monitor: val_loss
  patience: 5
  threshold: 0.5
  lead_time_rule: sustained
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled
