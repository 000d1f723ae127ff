"""``rs2v generate`` option handling with an in-process fake simulator (no SUMO)."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.generate.registry import register_simulator

register_simulator("fake-cli-test", "fixtures.generate_fakes:FakeSimulator", replace=True)


def test_yaml_settings_and_command_line_overrides(tmp_path: Path):
    config = tmp_path / "gen.yaml"
    config.write_text("generate:\n  scenarios: [straight]\n  clips: 5\n  seed: 9\n  duration_s: 0.5\n"
                      "  simulator: fake-cli-test\n  images: false\n  topdown: false\n")
    out = tmp_path / "ds"
    result = CliRunner().invoke(app, ["generate", "--out", str(out), "--config", str(config), "--clips", "3", "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout[result.stdout.index("{"):])
    assert report["written"] == 3
    saved = json.loads((out / "rs2v-generate.json").read_text())["config"]
    assert saved["clips"] == 3 and saved["seed"] == 9 and saved["duration_s"] == 0.5  # flag wins, file fills in
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["0_straight", "1_straight", "2_straight"]


def test_bad_values_exit_2_naming_the_field(tmp_path: Path):
    runner = CliRunner()
    bad_size = runner.invoke(app, ["generate", "--out", str(tmp_path / "a"), "--simulator", "fake-cli-test",
                                   "--scenario", "straight", "--image-size", "big"])
    assert bad_size.exit_code == 2 and "image_size" in bad_size.output
    unknown = runner.invoke(app, ["generate", "--out", str(tmp_path / "b"), "--simulator", "nope"])
    assert unknown.exit_code == 2 and "simulator" in unknown.output
    wrong = runner.invoke(app, ["generate", "--out", str(tmp_path / "d"), "--simulator", "fake-cli-test",
                                "--scenario", "urban"])
    assert wrong.exit_code == 2 and "scenarios" in wrong.output and not (tmp_path / "d").exists()
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("clipz: 3\n")
    typo = runner.invoke(app, ["generate", "--out", str(tmp_path / "c"), "--config", str(bad_yaml)])
    assert typo.exit_code == 2 and "clipz" in typo.output


def test_out_pointing_at_a_file_is_a_clear_error(tmp_path: Path):
    target = tmp_path / "not-a-folder"
    target.write_text("x")
    result = CliRunner().invoke(app, ["generate", "--out", str(target), "--simulator", "fake-cli-test",
                                      "--scenario", "straight", "--clips", "1", "--no-images"])
    assert result.exit_code == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "out_dir" in result.output and "found a file" in result.output
    assert "generate" not in result.output.splitlines()[0]  # failed before the progress bar started
    assert target.read_text() == "x"
