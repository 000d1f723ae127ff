"""Scene-graph extraction: config, frame arrays and the vectorised extractor."""

from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.extractor import GraphExtractor
from roadscene2vec.extract.loader import load_extraction_config, preset_data
from roadscene2vec.extract.subsample import subsample

__all__ = ["ExtractionConfig", "FrameBatch", "GraphExtractor", "load_extraction_config", "preset_data", "subsample"]
