"""``--scheduler``: runs go to a Dask cluster (here an in-process one, so runs train in worker threads)."""

from __future__ import annotations

import json

import pytest
from experiment_helpers import TRAIN_RISK, store_config, write_yaml

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment import run_experiment

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.torch


def test_runs_on_a_dask_cluster(tmp_path, stores):
    tree = store_config({"a": stores["a"]}, models={"mrgcn": {"train_config": str(TRAIN_RISK)}})
    config = write_yaml(tmp_path / "exp.yaml", tree)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        report = run_experiment(config, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert report.ran == 2 and not report.failed
    result = json.loads((tmp_path / "out" / "runs/risk/a/store/mrgcn/split-1/result.json").read_text())
    assert result["status"] == "ok" and result["threads"] >= 1


def test_unreachable_scheduler_stops_before_any_work(tmp_path, stores, monkeypatch):
    def refuse(address, timeout):
        raise OSError(f"Timed out trying to connect to {address} after {timeout}")

    import dask.distributed

    monkeypatch.setattr(dask.distributed, "Client", refuse)  # what Client does after its timeout, at once
    config = write_yaml(tmp_path / "exp.yaml", store_config({"a": stores["a"]}))
    with pytest.raises(ConfigError, match="--scheduler tcp://127.0.0.1:9: cannot reach the Dask scheduler"):
        run_experiment(config, tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out" / "splits").exists()
