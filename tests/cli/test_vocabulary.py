"""One CLI vocabulary, checked mechanically over every ``rs2v`` command.

Same option name -> same type, short flag and default (unless listed in PER_COMMAND_DEFAULTS
with the reason); ``--input/-i``, ``--out/-o``, ``--config/-c`` wherever those exist; no
positional inputs; ``--json`` a flag; choices as Literal types; an example in every help; the
previous release's spellings still accepted (with a note); generate's and train's warnings.
"""

from __future__ import annotations

import json
import re
import typing
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.cli.vocabulary import ON_ERROR_DEFAULT, rewrite_arguments

runner = CliRunner()
ROOT = typer.main.get_command(app)
COMMANDS = dict(ROOT.commands)  # type: ignore[attr-defined]

#: Options whose default differs between commands on purpose, and why.
PER_COMMAND_DEFAULTS = {
    "--out": "each command writes a different thing (run folder, PNG folder, bev.json, ...)",
    "--input": "train falls back to data.store of its config; the others need it",
    "--clips": "how many clips to make: 10 generated, 200 for the demo, 1 recorded from CARLA",
    "--clip": "graph draws one clip (the first by default); explain and embed every clip",
    "--fps": "generated clips (10 Hz), CARLA recording (20 Hz), an animation (5 Hz)",
    "--workers": "the demo runs two workers so that `make demo` finishes in its time budget",
    "--every": "a detector learns little from neighbouring frames, so train-detector takes every 4th",
    "--batch-size": "clips per pass for predict, images per step for train-detector, images per pass elsewhere",
    "--image-size": "SUMO renders 640x360, CARLA's camera 1280x720",
    "--max-frames": "extract refuses longer clips (a read limit); visualize draws at most N",
    "--port": "the app's port, or the CARLA server's",
    "--detector": "fidelity compares with the oracle by default; extract and visualize need one named",
    "--score-threshold": "train-detector picks its evaluation threshold from held-out F1",
    "--checkpoint": "the app's model view is optional",
}
CHOICE_OPTIONS = ("--on-error", "--rules", "--preset", "--lanes", "--ego-speed", "--source", "--layout", "--part", "--level",
                  "--method", "--color-by", "--color")
OLD_FORMS = [  # (command, old arguments, new arguments)
    ("extract", ["--input", "d", "--output", "s"], ["--input", "d", "--out", "s"]),
    ("extract", ["--output=s", "--from-store", "a"], ["--out=s", "--from-store", "a"]),
    ("train", ["--store", "s", "-c", "x.yaml", "training.epochs=2"], ["--input", "s", "-c", "x.yaml", "training.epochs=2"]),
    ("evaluate", ["--checkpoint", "r", "--store", "s"], ["--checkpoint", "r", "--input", "s"]),
    ("explain", ["--checkpoint", "r", "--store", "s", "--clips", "a,b"], ["--checkpoint", "r", "--input", "s", "--clip", "a,b"]),
    ("embed", ["--checkpoint", "r", "--store", "s", "-o", "e.parquet"], ["--checkpoint", "r", "--input", "s", "-o", "e.parquet"]),
    ("inspect", ["data", "--json"], ["--input", "data", "--json"]),
    ("inspect", ["--on-error", "raise", "data"], ["--on-error", "raise", "--input", "data"]),
    ("graph", ["store", "--out", "f.png", "--frame", "3"], ["--input", "store", "--out", "f.png", "--frame", "3"]),
    ("project", ["e.parquet", "--out", "p.png"], ["--input", "e.parquet", "--out", "p.png"]),
    ("visualize", ["clip", "--detector", "oracle"], ["--input", "clip", "--detector", "oracle"]),
    ("calibrate-bev", ["img.png", "--left", "1,2,3,4"], ["--input", "img.png", "--left", "1,2,3,4"]),
    ("experiment", ["x.yaml", "--out", "o", "--dry-run"], ["--config", "x.yaml", "--out", "o", "--dry-run"]),
    ("app", ["data", "--port", "8790"], ["--input", "data", "--port", "8790"]),
    ("fidelity", ["--input", "d", "--json", "f.json"], ["--input", "d", "--json-out=f.json"]),
    ("fidelity", ["--input", "d", "--json", "--limit", "2"], ["--input", "d", "--json", "--limit", "2"]),
    ("fidelity", ["--json", "-i", "d"], ["--json", "-i", "d"]),
]


def _options(command) -> list:
    return [p for p in command.params if p.param_type_name == "option"]


def _kind(param) -> str:
    """The value type of an option: Literal choices, or the base type (list[X] and X | None -> X)."""
    annotation = param.type_descriptor.annotation
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is list or (args and type(None) in args):
        annotation = next(a for a in args if a is not type(None))
    if typing.get_origin(annotation) is typing.Literal:
        return "choice" + repr(sorted(typing.get_args(annotation)))
    return getattr(annotation, "__name__", str(annotation))


def _default(param) -> str:
    if param.required:
        return "<required>"
    return param.show_default if isinstance(param.show_default, str) else str(param.default)


def _by_name() -> dict[str, list[tuple[str, object]]]:
    found: dict[str, list[tuple[str, object]]] = {}
    for name, command in COMMANDS.items():
        for param in _options(command):
            found.setdefault(param.opts[0], []).append((name, param))
    return found


def _flat(text: str) -> str:
    """``text`` with Rich's line wrapping undone."""
    return " ".join(text.split())


def _help(name: str) -> str:
    result = runner.invoke(app, [name, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    return result.output


def test_same_option_name_same_type_short_flag_and_default():
    for option, uses in _by_name().items():
        kinds = {f"{c}: {_kind(p)}" for c, p in uses}
        assert len({_kind(p) for _, p in uses}) == 1, (option, kinds)
        shorts = {c: tuple(o for o in p.opts if not o.startswith("--")) for c, p in uses}
        assert len(set(shorts.values())) == 1, (option, shorts)
        flags = {c: p.is_flag for c, p in uses}
        assert len(set(flags.values())) == 1, (option, flags)
        if option not in PER_COMMAND_DEFAULTS:  # a required option has no default to compare
            defaults = {c: _default(p) for c, p in uses if not p.required}
            assert len(set(defaults.values())) == 1, (option, defaults)


def test_the_shared_names_and_short_flags():
    short_of = {"--input": "-i", "--out": "-o", "--config": "-c"}
    for name, command in COMMANDS.items():
        options = {p.opts[0]: p for p in _options(command)}
        for option, short in short_of.items():
            if option in options:
                assert short in options[option].opts, (name, option)
        assert "--output" not in options and ("--store" not in options or name == "app"), name
        positional = [p.name for p in command.params if p.param_type_name == "argument"]
        assert positional == (["overrides"] if name == "train" else []), (name, positional)
        makes = {"demo", "generate", "record-carla", "experiment"}  # make their data (experiment: from --config)
        assert ("--input" in options) == (name not in makes), name


def test_json_is_always_a_flag_and_on_error_always_skip_by_default():
    uses = _by_name()
    assert all(p.is_flag for _, p in uses["--json"]) and len(uses["--json"]) >= 6
    assert {c for c, _ in uses["--on-error"]} == {"inspect", "extract", "predict"}
    for _, param in uses["--on-error"]:
        assert param.default == ON_ERROR_DEFAULT == "skip" and "default everywhere because" in param.help


def test_choices_are_literals_and_the_help_lists_them():
    uses = _by_name()
    for option in CHOICE_OPTIONS:
        for name, param in uses[option]:
            assert _kind(param).startswith("choice"), (name, option)
    assert "<skip|raise>" in _help("extract") and "<auto|all|train|val|test>" in _help("evaluate")


def test_every_help_has_examples_and_one_style_of_defaults():
    for name, command in COMMANDS.items():
        text = _help(name)
        examples = text[text.index("Examples:"):] if "Examples:" in text else ""
        assert f"rs2v {name} " in examples, name
        assert "``" not in text, name
        for param in _options(command):  # defaults only as [default: ...], never in the text
            assert not re.search(r"\(default|default:", param.help or "", re.IGNORECASE), (name, param.opts)
    assert "--detector OUT" not in _help("train-detector")


def test_extract_summary_names_the_store_once_and_the_tables_taken_from_the_source():
    from rich.console import Console

    from roadscene2vec.cli.extract_cmd import _summary
    from roadscene2vec.ingest import ExtractReport

    console = Console(record=True, width=100)
    report = ExtractReport(store=Path("store"), folders=2, written=2, frames=20, nodes=40, edges=60, seconds=1.0,
                           store_counts={"clips": 2})  # fmt: skip
    _summary(console, report)
    text = console.export_text()
    assert "store store" not in text and "extracted into store" in text and "from the source" not in text
    report.unchanged_tables.update(nodes=3, clips=1)  # a re-extraction with a relations-only config
    _summary(console, report)
    text = console.export_text()
    assert "unchanged, from the source" in text and "nodes (3 parts), clips (1 part)" in text


@pytest.mark.parametrize(("name", "old", "new"), OLD_FORMS)
def test_old_spellings_are_rewritten_with_a_note(name, old, new):
    rewritten, notes = rewrite_arguments(COMMANDS[name], old)
    assert rewritten == new
    assert bool(notes) == (old != new) and all("old spelling" in n for n in notes)


def test_old_spellings_reach_the_command(tmp_path):
    missing = tmp_path / "missing"
    inspect = runner.invoke(app, ["inspect", str(missing)])  # positional: past parsing, into the command
    assert inspect.exit_code == 2 and "does not exist" in inspect.stderr and "old spelling" in inspect.stderr
    extract = runner.invoke(app, ["extract", "--output", str(tmp_path / "s")])
    assert extract.exit_code == 2 and "exactly one of --input" in extract.stderr
    both = runner.invoke(app, ["extract", "--output", str(tmp_path / "s"), "-o", str(tmp_path / "t")])
    assert both.exit_code == 2 and "same option" in both.stderr
    train = runner.invoke(app, ["train", "-o", str(tmp_path / "r")])
    assert train.exit_code == 2 and "--store" in train.stderr  # the message names the old spelling too
    explain = runner.invoke(app, ["explain", "--checkpoint", str(missing), "-o", str(tmp_path / "x")])
    assert explain.exit_code == 2 and "earlier releases: --store" in explain.stderr


def test_fidelity_json_path_still_writes_the_file(tmp_path):
    result = runner.invoke(app, ["fidelity", "--input", str(tmp_path / "none"), "--json", str(tmp_path / "f.json")])
    assert result.exit_code == 2 and "no such dataset folder" in result.stderr  # parsed: --json-out got the path
    assert "--json-out PATH" in result.stderr


def test_generate_refuses_other_settings_before_any_bar_and_warns_on_all_safe_injections(tmp_path):
    from roadscene2vec.generate.registry import register_simulator

    register_simulator("fake-vocabulary-test", "fixtures.generate_fakes:FakeSimulator", replace=True)
    args = ["generate", "-o", str(tmp_path / "ds"), "--simulator", "fake-vocabulary-test", "--scenario", "straight",
            "--clips", "1", "--risky-share", "1.0", "--seconds", "0.1", "--no-images"]  # clip 0: severity 1
    first = runner.invoke(app, [*args, "--json"])
    assert first.exit_code == 0, first.output
    report = json.loads(first.stdout)
    assert report["written"] == 1 and len(report["warnings"]) == 1 and "came out safe" in report["warnings"][0]
    assert "warning" in first.stderr and "--seconds 0.1" in _flat(first.stderr)
    again = runner.invoke(app, [*args, "--seed", "1"])
    assert again.exit_code == 2 and "seed: was 0, now 1" in _flat(again.stderr)
    assert "0/1" not in again.output and "generate" not in again.stderr.split("error")[0]


def test_train_warns_when_the_store_has_one_class(tmp_path):
    from fixtures.train_synthetic import write_store

    store = write_store(tmp_path / "one", 24, seed=0, risky_share=0.0)
    config = Path(__file__).parents[2] / "configs" / "train-risk.yaml"
    result = runner.invoke(app, ["train", "-i", str(store), "-c", str(config), "-o", str(tmp_path / "run"), "--json",
                                 "training.epochs=1", "model.hidden_dims=[16,16]", "model.lstm_input_dim=8",
                                 "model.lstm_hidden_dim=8", "data.batch_size=16", "logging.tensorboard=false"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert len(summary["warnings"]) == 1 and "one class only" in summary["warnings"][0]
    assert "warning" in result.stderr and "one class only" in _flat(result.stderr)


def test_generate_shows_the_defaults_of_its_config():
    import dataclasses

    from roadscene2vec.generate import GenerateConfig

    fields = {f.name: f.default for f in dataclasses.fields(GenerateConfig)}
    shown = {p.opts[0]: p.show_default for p in _options(COMMANDS["generate"]) if isinstance(p.show_default, str)}
    for option, field in {"--simulator": "simulator", "--clips": "clips", "--seed": "seed", "--workers": "workers",
                          "--fps": "fps_hz", "--seconds": "duration_s", "--risky-share": "risky_share",
                          "--collision-retries": "collision_retries"}.items():
        assert shown[option] == str(fields[field]), option
    assert shown["--scenario"] == ",".join(fields["scenarios"])
    assert shown["--image-size"] == "x".join(str(v) for v in fields["image_size"])


def test_cli_choices_are_the_library_values():
    from roadscene2vec.cli import vocabulary as v
    from roadscene2vec.explain.embed import METHODS
    from roadscene2vec.explain.embed import Level as LibraryLevel
    from roadscene2vec.extract.loader import PRESETS, RuleSet
    from roadscene2vec.images.preprocess import COLORS
    from roadscene2vec.images.to_frames import ToFramesConfig
    from roadscene2vec.sources.dataset import OnError
    from roadscene2vec.train.evaluate import Part
    from roadscene2vec.viz.graph_draw import Layout

    def values(literal) -> set:
        return set(typing.get_args(literal))

    assert values(v.OnError) == values(OnError) and values(v.Rules) == values(RuleSet)
    assert values(v.Preset) == set(PRESETS) and values(v.Layout) == values(Layout)
    assert values(v.Part) == values(Part) and values(v.Level) == values(LibraryLevel)
    assert values(v.Method) == set(METHODS) and values(v.Color) == set(COLORS)
    for lanes in values(v.Lanes):
        ToFramesConfig(lanes=lanes)  # each accepted
