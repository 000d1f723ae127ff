"""The end-to-end demo run by ``make demo``."""

from roadscene2vec.demo.pipeline import DemoSettings, DemoSummary, run_demo

__all__ = ["DemoSettings", "DemoSummary", "run_demo"]
