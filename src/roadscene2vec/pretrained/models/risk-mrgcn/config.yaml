task: sequence_classification
seed: 0
output_dir: null
model:
  name: mrgcn
  hidden_dims:
  - 64
  - 64
  conv: rgcn
  num_bases: null
  activation: relu
  dropout: 0.1
  pooling: sagpool
  pooling_ratio: 0.5
  readout: max
  temporal: mean
  lstm_input_dim: 50
  lstm_hidden_dim: 20
  concat_layers: true
  options: {}
data:
  store: null
  transfer_store: null
  val_fraction: 0.15
  test_fraction: 0.15
  downsample: false
  class_weights: balanced
  frame_labels: clip
  horizon_s: 2.0
  after_collision: null
  frame_stride: 2
  batch_size: 32
training:
  epochs: 40
  learning_rate: 0.001
  weight_decay: 0.0005
  n_folds: 1
  monitor: val_loss
  patience: 5
  restarts: 1
  min_delta: 0.0
  eval_every: 1
  grad_clip_norm: null
  threshold: 0.5
  lead_time_rule: sustained
  num_threads: 1
  deterministic: true
  accelerator: auto
  devices: 1
  strategy: auto
  num_nodes: 1
  precision: 32-true
logging:
  csv: true
  tensorboard: false
  progress_bar: false
  wandb:
    mode: disabled
    project: roadscene2vec
    entity: null
    name: null
    tags: []
