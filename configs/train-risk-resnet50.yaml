# Risk assessment (one label per clip) with the ResNet-50 baseline (torchvision, §3.4.2 of the
# paper) on preprocessed dash-cam frames, through the same trainer, metrics and checkpoints as the
# graph models. Inputs are ImageNet-normalised by the loader. CPU-scale defaults: small frames,
# few frames per clip, a handful of epochs. Run:
#   rs2v preprocess --input DATASET --out PRE --size 64x64 --frames-limit 8   [--color gray]
#   rs2v train --store PRE --config configs/train-risk-resnet50.yaml --out runs/risk-resnet50
#   rs2v evaluate --checkpoint runs/risk-resnet50 --store PRE
task: sequence_classification
seed: 0
model:
  name: resnet50
  temporal: mean        # mean (average of the frame features) | lstm_last (the original's resnet50_lstm)
  lstm_input_dim: 512   # the 2048-d frame features are projected to this width
  lstm_hidden_dim: 512
  dropout: 0.1
  options:
    weights_path: null  # a local torchvision ImageNet weights file (.pth or .safetensors); nothing is downloaded
    freeze_backbone: false  # true: train only the heads (sensible with ImageNet weights)
    # in_channels is taken from the dataset (3 colour, 1 grey)
data:
  val_fraction: 0.15
  test_fraction: 0.15
  class_weights: balanced
  batch_size: 4         # clips per optimizer step (each clip contributes all its frames)
training:
  epochs: 5
  learning_rate: 0.0003
  weight_decay: 0.0005
  monitor: val_loss
  patience: 3
  threshold: 0.5
logging:
  csv: true
  tensorboard: true
  wandb:
    mode: disabled
