"""Explanations and embeddings of a trained model (use case 5), for the CLI, the Python API and the app."""

from roadscene2vec.explain.inputs import ModelInputs, load_model_checkpoint, open_inputs
from roadscene2vec.explain.outputs import ClipOutputs, run_model, split_output
from roadscene2vec.explain.report import ClipExplanation, explain_all, explain_clip
from roadscene2vec.explain.timeline import probability_over_time

__all__ = [
    "ClipExplanation",
    "ClipOutputs",
    "ModelInputs",
    "explain_all",
    "explain_clip",
    "load_model_checkpoint",
    "open_inputs",
    "probability_over_time",
    "run_model",
    "split_output",
]
