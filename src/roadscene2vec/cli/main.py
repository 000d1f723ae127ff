"""Entry point of the `rs2v` command. Each sub-command lives in its own module under ``cli/``
and exposes ``register(app)``; heavy libraries are imported inside the commands, so
``rs2v --help`` stays fast."""

from __future__ import annotations

import gc
import importlib
import os
import sys
import warnings
from collections.abc import Sequence

import typer

from roadscene2vec import __version__


def _new_app() -> typer.Typer:
    return typer.Typer(
        name="rs2v",
        help="roadscene2vec: generate driving clips, extract road scene-graphs, learn and show them.",
        epilog="Options mean the same in every command (cli/vocabulary.py): --input/-i what it reads, --out/-o what "
               "it writes, --config/-c a YAML config, --json print JSON to stdout. Each command's --help ends with "
               "examples.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
    )


app = _new_app()

#: Modules under roadscene2vec.cli that register commands, in help order.
COMMAND_MODULES: tuple[str, ...] = (
    "generate_cmd",
    "inspect_cmd",
    "extract_cmd",
    "graph_cmd",
    "record_carla_cmd",
    "train_cmd",
    "explain_cmd",
    "embed_cmd",
    "demo_cmd",
    "train_detector_cmd",
    "calibrate_bev_cmd",
    "fidelity_cmd",
    "visualize_cmd",
    "preprocess_cmd",
    "experiment_cmd",
    "app_cmd",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"roadscene2vec {__version__}")
        raise typer.Exit()


def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
) -> None:
    """roadscene2vec command line."""


#: Command name -> the module under roadscene2vec.cli that registers it.
MODULE_OF_COMMAND: dict[str, str] = {}
for _name in COMMAND_MODULES:
    _before = len(app.registered_commands)
    importlib.import_module(f"roadscene2vec.cli.{_name}").register(app)
    MODULE_OF_COMMAND.update((info.name, _name) for info in app.registered_commands[_before:] if info.name)
app.callback()(_root)


def app_for(args: Sequence[str]) -> typer.Typer:
    """The app to run ``rs2v ARGS`` with: only the command ``args`` starts with, else all of them.

    Typer builds the Click command of every registered command on each run (their signatures
    and annotations read again): 49-54 ms of every command's start here with 19 commands,
    against 5-7 ms for one (2026-12-25). ``rs2v --help``, ``rs2v --version`` and an unknown command get the whole app.
    """
    module = MODULE_OF_COMMAND.get(args[0]) if args else None
    if module is None:
        return app
    one = _new_app()
    one.callback()(_root)
    importlib.import_module(f"roadscene2vec.cli.{module}").register(one)
    return one


def main() -> None:
    """Console-script entry point."""
    # Pydantic looks through every installed distribution's entry points for plugins the first
    # time a model is built: 25-70 ms CPU of each command's start here (152 distributions), and
    # again in every worker process. The commands use no pydantic plugin; setting the variable
    # (e.g. to "", or to the names to leave out) in the environment keeps them.
    os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")
    # PyG still calls torch.jit.script at import; the deprecation notice is noise for CLI users.
    warnings.filterwarnings("ignore", message=r".*torch\.jit\.script.*deprecated", category=FutureWarning)
    try:
        app_for(sys.argv[1:])()
    finally:
        # The interpreter's shutdown runs full collections over every object left (the imports'
        # and the command's): 90-130 ms after `rs2v extract` of 100 clips, against 35-45 ms with
        # them frozen (2026-12-25). Frozen objects are still freed; only the cycle search skips them.
        gc.freeze()
