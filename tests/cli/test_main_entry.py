"""The console entry point: pydantic's plugin scan is off unless the environment says otherwise, and
the objects left are frozen before the interpreter's shutdown (its collections skip them)."""

from __future__ import annotations

import gc
import sys

import pytest

from roadscene2vec.cli import main as cli_main


@pytest.fixture(autouse=True)
def _unfreeze_after():
    yield
    gc.unfreeze()  # main() freezes the heap for the shutdown; the test process goes on


def test_entry_point_freezes_the_objects_left_for_the_shutdown(monkeypatch, capsys):
    gc.unfreeze()
    monkeypatch.setattr(sys, "argv", ["rs2v", "--version"])
    with pytest.raises(SystemExit):
        cli_main.main()
    assert gc.get_freeze_count() > 0
    capsys.readouterr()


@pytest.mark.parametrize("given", [None, "", "logfire"])
def test_entry_point_turns_off_pydantic_plugins_unless_set(monkeypatch, capsys, given):
    monkeypatch.setenv("PYDANTIC_DISABLE_PLUGINS", "placeholder")  # so that the test's end restores the original
    if given is None:
        monkeypatch.delenv("PYDANTIC_DISABLE_PLUGINS")
    else:
        monkeypatch.setenv("PYDANTIC_DISABLE_PLUGINS", given)
    monkeypatch.setattr(sys, "argv", ["rs2v", "--version"])
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main()
    assert exit_info.value.code == 0 and "roadscene2vec" in capsys.readouterr().out
    import os

    assert os.environ["PYDANTIC_DISABLE_PLUGINS"] == ("__all__" if given is None else given)


def test_app_for_registers_only_the_command_asked_for():
    assert cli_main.app_for([]) is cli_main.app
    assert cli_main.app_for(["--version"]) is cli_main.app
    assert cli_main.app_for(["no-such-command", "-i", "x"]) is cli_main.app
    one = cli_main.app_for(["extract", "--input", "data"])
    assert [c.name for c in one.registered_commands] == ["extract"]
    assert set(cli_main.MODULE_OF_COMMAND) == {c.name for c in cli_main.app.registered_commands}


@pytest.mark.parametrize("name", sorted(cli_main.MODULE_OF_COMMAND))
def test_one_command_app_behaves_as_the_whole_app(name):
    from typer.testing import CliRunner

    runner = CliRunner()
    for args in ([name, "--help"], [name, "--no-such-option"]):
        whole, one = runner.invoke(cli_main.app, args), runner.invoke(cli_main.app_for(args), args)
        assert (one.exit_code, one.output) == (whole.exit_code, whole.output)
