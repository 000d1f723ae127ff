"""Generation on a Dask cluster writes the same bytes as generation on local workers (fake simulator)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.errors import ConfigError
from roadscene2vec.generate import GenerateConfig, generate_dataset
from roadscene2vec.generate.registry import register_simulator

distributed = pytest.importorskip("dask.distributed")
register_simulator("fake-dask-test", "fixtures.generate_fakes:FakeSimulator", replace=True)


def _config(out: Path, **changes) -> GenerateConfig:
    base = dict(out_dir=out, simulator="fake-dask-test", scenarios=("straight",), clips=6, seed=11,
                duration_s=0.5, images=True, topdown=True, image_size=(64, 36))
    return GenerateConfig(**{**base, **changes})


def _files(root: Path) -> dict[str, bytes]:
    """Every clip file's bytes (the run manifest records ``out_dir`` and is compared apart)."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != "rs2v-generate.json"}


def _manifest(root: Path) -> dict:
    saved = json.loads((root / "rs2v-generate.json").read_text())
    saved["config"].pop("out_dir")
    return saved


@pytest.fixture(scope="module")
def cluster():
    # Two single-threaded workers in this process: the fake simulator registered above is known there.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as local_cluster:
        yield local_cluster


def test_dask_clips_are_byte_identical_to_local_ones(tmp_path, cluster):
    local = generate_dataset(_config(tmp_path / "local"))
    with distributed.Client(cluster) as client:
        remote = generate_dataset(_config(tmp_path / "dask"), client=client)
    assert local.count("written") == remote.count("written") == 6
    assert [o.clip_id for o in remote.outcomes] == [o.clip_id for o in local.outcomes]
    a, b = _files(tmp_path / "local"), _files(tmp_path / "dask")
    assert len(a) > 6 * 3 and any(name.endswith((".png", ".jpg")) for name in a)
    assert a.keys() == b.keys()
    assert [name for name in a if a[name] != b[name]] == []
    assert _manifest(tmp_path / "local") == _manifest(tmp_path / "dask")


def test_cli_scheduler_option_and_resume(tmp_path, cluster):
    out = tmp_path / "ds"
    generate_dataset(_config(out, clips=2))  # an interrupted local run: the cluster finishes it
    args = ["generate", "--out", str(out), "--simulator", "fake-dask-test", "--scenario", "straight", "--clips", "6",
            "--seed", "11", "--seconds", "0.5", "--image-size", "64x36", "--scheduler", cluster.scheduler_address,
            "--json"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout[result.stdout.index("{"):])
    assert report["written"] == 4 and report["existing"] == 2
    assert _files(out) == _files(_reference(tmp_path))


def _reference(tmp_path: Path) -> Path:
    generate_dataset(_config(tmp_path / "ref"))
    return tmp_path / "ref"


def test_scheduler_and_workers_exclude_each_other(tmp_path, cluster):
    result = CliRunner().invoke(app, ["generate", "--out", str(tmp_path / "x"), "--simulator", "fake-dask-test",
                                      "--scenario", "straight", "--workers", "2", "--scheduler",
                                      cluster.scheduler_address])
    assert result.exit_code == 2 and "--workers" in result.output


def test_unreachable_scheduler_is_a_config_error():
    from roadscene2vec.util.dask_client import connect_scheduler

    with pytest.raises(ConfigError, match="--scheduler tcp://127.0.0.1:9: cannot reach the Dask scheduler"):
        connect_scheduler("tcp://127.0.0.1:9", timeout_s=1.0)
