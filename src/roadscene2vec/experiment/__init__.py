"""``rs2v experiment``: a declarative grid runner for the paper's evaluation protocol.

A YAML file names datasets (generated or existing), extraction variants, models, tasks, the
grid, the protocol (the paper's stratified splits or k-fold) and transfer pairs; the runner makes
the data once, runs every cell on every split (in this process, local workers or Dask),
resumes after a kill, and writes ``results.csv``, ``summary.md``/``summary.json`` and plots.
"""

from roadscene2vec.experiment.config import ExperimentConfig
from roadscene2vec.experiment.loader import ExperimentFile, load_experiment_config
from roadscene2vec.experiment.runner import ExperimentReport, load_plan, run_experiment

__all__ = ["ExperimentConfig", "ExperimentFile", "ExperimentReport", "load_experiment_config", "load_plan",
           "run_experiment"]
