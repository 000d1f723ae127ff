"""Fidelity of image extraction: its graphs compared with the ground-truth graphs of the same
frames (``rs2v fidelity``). Above :mod:`roadscene2vec.images` and :mod:`roadscene2vec.detect`."""

from roadscene2vec.fidelity.report import FidelityReport
from roadscene2vec.fidelity.run import FidelityOptions, fidelity_of_clips

__all__ = ["FidelityOptions", "FidelityReport", "fidelity_of_clips"]
