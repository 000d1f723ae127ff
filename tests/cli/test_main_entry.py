"""The console entry point: pydantic's plugin scan is off unless the environment says otherwise."""

from __future__ import annotations

import sys

import pytest

from roadscene2vec.cli import main as cli_main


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
