"""Image baselines (ResNet-50, CNN+LSTM); importing this registers ``resnet50`` and ``cnn_lstm``
(the model registry does so on first use of either name)."""

from roadscene2vec.models.cnn.base import ImageSequenceModel, resolve_channels
from roadscene2vec.models.cnn.cnn_lstm import CNNLSTM
from roadscene2vec.models.cnn.resnet import ResNet50Baseline, load_backbone_weights

__all__ = ["CNNLSTM", "ImageSequenceModel", "ResNet50Baseline", "load_backbone_weights", "resolve_channels"]
