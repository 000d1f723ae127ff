# Risk assessment with the paper's MRGCN exactly (2 layers of 64, SAGPool 0.5, add readout, LSTM +
# attention over the frames). Kept to repeat the paper's setting; configs/train-risk.yaml is the
# tuned default (see the README's ablation: on 271 generated clips the LSTM-attention head reaches
# a test ROC-AUC of about 0.75, the mean head with max readout about 0.95). Run:
#   rs2v train --store STORE --config configs/train-risk-paper.yaml --out runs/risk-paper
task: sequence_classification
seed: 0
model:
  name: mrgcn
  hidden_dims: [64, 64]
  conv: rgcn            # fast_rgcn is 15-20x slower on a CPU
  dropout: 0.1
  pooling: sagpool
  pooling_ratio: 0.5
  readout: add
  temporal: lstm_attn   # mean | lstm_last | lstm_sum | lstm_attn
  lstm_input_dim: 50
  lstm_hidden_dim: 20
data:
  val_fraction: 0.15    # model selection (the original selected on the test split)
  test_fraction: 0.15   # scored once, with the best model
  downsample: false     # majority class, without replacement, training part only
  class_weights: balanced   # balanced | none | [w_safe, w_risky]
  batch_size: 32        # clips per optimizer step
training:
  epochs: 30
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
