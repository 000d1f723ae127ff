"""Clip generation: simulators in, labelled clip folders out."""

from roadscene2vec.generate.config import GenerateConfig, parse_image_size
from roadscene2vec.generate.registry import create_simulator, register_simulator, simulator_names
from roadscene2vec.generate.report import ClipOutcome, GenerateReport, outcome_class
from roadscene2vec.generate.runner import demo_config, generate_dataset, plan_requests
from roadscene2vec.safety.risk import RiskAssessment, RiskThresholds, score_clip
from roadscene2vec.sources.protocol import ClipRequest, ClipSimulator, SimulatedClip

__all__ = [
    "ClipOutcome",
    "ClipRequest",
    "ClipSimulator",
    "GenerateConfig",
    "GenerateReport",
    "RiskAssessment",
    "RiskThresholds",
    "SimulatedClip",
    "create_simulator",
    "demo_config",
    "generate_dataset",
    "outcome_class",
    "parse_image_size",
    "plan_requests",
    "register_simulator",
    "score_clip",
    "simulator_names",
]
