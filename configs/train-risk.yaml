# Risk assessment (sequence classification) with an MRGCN: the paper's relational layers (2 x 64)
# and SAGPool 0.5, with the frame readout and temporal head chosen by the README's ablation: max
# readout (is a dangerous relation present in the frame?) and the mean of the frame vectors over
# the clip (how long it lasts). The paper's LSTM-attention head overfits the small generated sets
# (test ROC-AUC ~0.75 vs ~0.95 on 271 clips); configs/train-risk-paper.yaml keeps it. Extract the
# store with `--preset risk-path`. Run:
#   rs2v train -i STORE -c configs/train-risk.yaml -o runs/risk [training.epochs=5 ...]
task: sequence_classification
seed: 0
model:
  name: mrgcn
  hidden_dims: [64, 64]
  conv: rgcn            # fast_rgcn is 15-20x slower on a CPU
  dropout: 0.1
  pooling: sagpool
  pooling_ratio: 0.5
  readout: max          # add | mean | max
  temporal: mean        # mean | lstm_last | lstm_sum | lstm_attn
  lstm_input_dim: 50
  lstm_hidden_dim: 20
data:
  val_fraction: 0.15    # model selection (the original selected on the test split)
  test_fraction: 0.15   # scored once, with the best model
  downsample: false     # majority class, without replacement, training part only
  class_weights: balanced   # balanced | none | [w_safe, w_risky]
  batch_size: 32        # clips per optimizer step
  frame_stride: 2       # every 2nd frame (5 Hz from 10 Hz): half the compute; 4 is faster still but lost ~0.01 AUC (README)
training:
  epochs: 40
  learning_rate: 0.001
  weight_decay: 0.0005
  n_folds: 1            # >= 2: stratified k-fold cross-validation
  monitor: val_loss     # val_loss | val_auc
  patience: 10          # early stopping (epochs without improvement); null = off
  threshold: 0.5        # decision threshold on P(risky)
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled      # offline (no login needed) | online
