"""roadscene2vec: road scene-graphs for autonomous-vehicle research."""

__version__ = "0.1.0"

__all__ = ["__version__"]
