# Collision prediction (one output per frame) with an MRGCN and a sequence LSTM head. Frames are
# positive within `horizon_s` seconds before the collision frame (frame_labels: clip = the
# original's clip label on every frame). Colliding clips end at the collision frame
# (data.after_collision: drop). Extract the store with `--preset risk`. Run:
#   rs2v train --store STORE --config configs/train-collision.yaml --out runs/collision
task: collision_prediction
seed: 0
model:
  name: mrgcn
  hidden_dims: [64, 64]
  conv: rgcn
  pooling: sagpool
  pooling_ratio: 0.5
  readout: max          # is a dangerous relation present in the frame? (add | mean | max)
  temporal: lstm_seq    # lstm_seq | none
data:
  frame_labels: horizon # horizon | clip
  horizon_s: 2.0
  val_fraction: 0.15
  test_fraction: 0.15
  class_weights: balanced   # computed over the training part's frame labels
  batch_size: 32
training:
  epochs: 30
  learning_rate: 0.001
  monitor: val_loss
  patience: 10
  threshold: 0.5
  lead_time_rule: sustained # sustained | first (see the README's lead-time definition)
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled
