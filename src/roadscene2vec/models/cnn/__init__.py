"""Image baselines (ResNet-50, CNN+LSTM); importing this registers ``resnet50`` and ``cnn_lstm``."""

from roadscene2vec.models.cnn.base import ImageSequenceModel
from roadscene2vec.models.cnn.cnn_lstm import CNNLSTM
from roadscene2vec.models.cnn.resnet import ResNet50Baseline, load_backbone_weights

__all__ = ["CNNLSTM", "ImageSequenceModel", "ResNet50Baseline", "load_backbone_weights"]
