"""One vocabulary for every ``rs2v`` command: shared choices and help, examples, old spellings.

The rule every command follows:

* what a command reads is ``--input/-i`` (a dataset, a store, a clip, an image or a Parquet file,
  as its help says); what it writes is ``--out/-o``; a YAML config is ``--config/-c``; a trained
  model is ``--checkpoint``. No input is positional: the only positional arguments are
  ``rs2v train``'s dotted overrides.
* ``--json`` is always a flag: print JSON to stdout (``fidelity --json-out PATH`` writes a file).
* ``--on-error`` is ``skip`` by default everywhere (:data:`ON_ERROR_HELP` says why).
* choices are ``Literal`` types (the same values as the library's, checked by
  ``tests/cli/test_vocabulary.py``), so the help lists the allowed values; defaults are shown by
  Typer as ``[default: ...]``, with a ``show_default`` text (shown in parentheses) where the
  default is worked out at run time.
* every help ends with examples (:func:`add_command`).

The spellings of the previous release (``extract --output``, ``--store``, positional inputs,
``fidelity --json PATH``, ``explain --clips``) are rewritten to the new ones before Click parses
the command line, with a note on stderr; they are in no help text and go in the next release.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Literal

import typer
from typer.core import TyperCommand

OnError = Literal["skip", "raise"]
#: Default of every ``--on-error``.
ON_ERROR_DEFAULT: OnError = "skip"
ON_ERROR_HELP = (
    "skip: report each bad clip with its reason and go on; raise: stop at the first bad clip. Skip is the "
    "default everywhere because one broken clip should not stop a long run, and nothing is dropped "
    "silently: skipped clips are listed (and a store records them in manifest.json)."
)
Rules = Literal["default", "compat"]
Preset = Literal["default", "compat", "metres", "risk", "risk-path"]
Lanes = Literal["auto", "offsets", "markings"]
EgoSpeed = Literal["auto", "recorded", "none"]
FrameSource = Literal["scenes", "images"]
Layout = Literal["dot", "neato"]
Part = Literal["auto", "all", "train", "val", "test"]
Level = Literal["clip", "frame"]
Method = Literal["pca", "tsne", "umap"]
ColorBy = Literal["label", "scenario", "collision"]
Color = Literal["rgb", "bgr", "gray"]
LANES_HELP = ("Lane placement of detected road users: auto (lane lines where a camera model gives them, else "
              "lateral offsets), offsets, or markings (lane lines found in the image; needs a camera model).")
DEVICE_HELP = "cpu, cuda, cuda:N, mps or auto (a GPU when there is one)."
EGO_SPEED_HELP = ("The ego's own speed, for ground speeds and time headways: auto (the clip's recorded ego state "
                  "when it has scene_raw/, else none), recorded (required), or none (relative velocities only: "
                  "time to collision, no headway). Each clip's metadata records which it got (image_ego_speed).")
SCORE_THRESHOLD_HELP = "Minimum detection confidence."
SCORE_THRESHOLD_DEFAULT = "the detector's recommended one, else 0.5"
JSON_HELP = "Print the result as JSON to stdout instead of tables."
CHECKPOINT_HELP = "Checkpoint folder, or a run folder (uses its best/)."


def deprecated_note(old: str, new: str) -> str:
    """The stderr note printed when an old spelling is used."""
    return f"note: {old} is the old spelling of {new}; it still works in this release only"


class VocabularyCommand(TyperCommand):
    """A Typer command that accepts the previous release's spellings (hidden aliases).

    Subclasses made by :func:`command_class` set the class attributes; the rewrite happens in
    :meth:`parse_args`, so Click sees only the new option names (their help, ``required`` and
    types apply unchanged) and the old ones appear in no help text.
    """

    #: Old option name -> new option name (``--output`` -> ``--out``).
    aliases: ClassVar[Mapping[str, str]] = {}
    #: Option that a bare leading argument stood for in the previous release (``--input``).
    positional: ClassVar[str | None] = None
    #: Old option that took a value -> new option; applies only when a value follows
    #: (``fidelity --json PATH`` -> ``--json-out PATH``, while ``--json`` alone is the flag).
    value_aliases: ClassVar[Mapping[str, str]] = {}

    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:  # type: ignore[override]  # typer's Context is click's
        """Rewrite old spellings, then parse as usual."""
        rewritten, notes = rewrite_arguments(self, list(args))
        for note in notes:
            typer.echo(note, err=True)
        try:
            return super().parse_args(ctx, rewritten)
        except typer.BadParameter as exc:
            # Typer ships its own copy of Click, whose MissingParameter is not public: it is the
            # BadParameter with a param_type; name the old spellings of a missing option
            old = old_spellings(self, exc.param) if hasattr(exc, "param_type") else []
            if old:
                exc.message = f"(earlier releases: {', '.join(old)})"
            raise


def _options(command: Any) -> list[Any]:
    """The options of a command (Typer's Click copy has no public Option class to test against)."""
    return [p for p in command.params if getattr(p, "param_type_name", "") == "option"]


def old_spellings(command: VocabularyCommand, param: Any) -> list[str]:
    """The previous release's spellings of ``param`` (for error messages)."""
    if param is None:
        return []
    opts = set(getattr(param, "opts", ()))
    found = [old for old, new in {**command.aliases, **command.value_aliases}.items() if new in opts]
    if command.positional in opts:
        found.append(f"a positional {param.name.upper() if param.name else 'PATH'}")
    return found


def _value_options(command: Any) -> set[str]:
    """Option names of ``command`` that take a separate value (not flags)."""
    names: set[str] = set()
    for param in _options(command):
        if not param.is_flag and not param.count:
            names.update(param.opts)
            names.update(param.secondary_opts)
    return names


def rewrite_arguments(command: VocabularyCommand, args: list[str]) -> tuple[list[str], list[str]]:
    """``args`` with the old spellings replaced by the new ones, and a note for each.

    Raises:
        typer.BadParameter: An old spelling and its new one are both given (they are one option).
    """
    takes_value = _value_options(command)
    single = {opt for p in _options(command) if not p.multiple for opt in p.opts}
    out: list[str] = []
    notes: list[str] = []
    given: dict[str, tuple[str, bool]] = {}  # new long option name -> (as spelled, an old spelling)
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == "--":
            out.extend(args[i:])
            break
        name, eq, value = arg.partition("=") if arg.startswith("--") else (arg, "", "")
        spelled, old = name, False
        if name in command.value_aliases and (eq or (i + 1 < len(args) and not args[i + 1].startswith("-"))):
            name, old = command.value_aliases[name], True
            notes.append(deprecated_note(f"{spelled} PATH", f"{name} PATH"))
            if not eq:
                eq, value = "=", args[i + 1]
                i += 1
            arg = f"{name}={value}"
        elif name in command.aliases:
            name, old = command.aliases[name], True
            notes.append(deprecated_note(spelled, name))
            arg = f"{name}={value}" if eq else name
        if name.startswith("-") and name != "-":
            canonical = _canonical(command, name)
            if canonical is not None:
                _check_once(given, canonical, spelled, old, canonical in single)
            out.append(arg)
            if name in takes_value and not eq and i + 1 < len(args):
                out.append(args[i + 1])
                i += 1
            i += 1
            continue
        if command.positional and command.positional not in given:
            notes.append(deprecated_note(f"`rs2v {command.name} PATH`", f"`rs2v {command.name} {command.positional} PATH`"))
            out += [command.positional, arg]
            given[command.positional] = ("a positional PATH", True)
        else:
            out.append(arg)
        i += 1
    return out, notes


def _check_once(given: dict[str, tuple[str, bool]], canonical: str, spelled: str, old: bool, single: bool) -> None:
    """Refuse an option given under its old and its new name (which one wins would be a guess)."""
    if canonical in given and single:
        before, before_old = given[canonical]
        if (old or before_old) and before != spelled:
            raise typer.BadParameter(f"{before} and {spelled} are the same option (the old spelling and the "
                                     "new); give it once", param_hint=canonical)
    given.setdefault(canonical, (spelled, old))


def _canonical(command: Any, name: str) -> str | None:
    """The first long name of the option ``name`` belongs to (``-o`` -> ``--out``)."""
    for param in _options(command):
        if name in (*param.opts, *param.secondary_opts):
            return param.opts[0] if param.opts[0].startswith("--") else next(
                (o for o in param.opts if o.startswith("--")), param.opts[0])
    return None


def command_class(aliases: Mapping[str, str] | None = None, positional: str | None = None,
                  value_aliases: Mapping[str, str] | None = None) -> type[VocabularyCommand]:
    """A :class:`VocabularyCommand` subclass with these old spellings."""
    attributes: dict[str, Any] = {"aliases": dict(aliases or {}), "positional": positional,
                                  "value_aliases": dict(value_aliases or {})}
    return type("AliasedCommand", (VocabularyCommand,), attributes)


def examples_epilog(examples: Sequence[str]) -> str:
    """The help's closing ``Examples:`` block (one command per paragraph: Rich keeps them apart)."""
    return "Examples:\n\n" + "\n\n".join(f"  {line}" for line in examples)


def add_command(app: typer.Typer, name: str, function: Callable[..., Any], *, examples: Sequence[str],
                aliases: Mapping[str, str] | None = None, positional: str | None = None,
                value_aliases: Mapping[str, str] | None = None) -> None:
    """Register ``function`` as ``rs2v NAME`` with examples in its help and the old spellings.

    Args:
        app: The ``rs2v`` Typer app.
        name: Command name.
        function: The Typer command function.
        examples: Complete command lines, shown at the end of ``--help``.
        aliases: Old option name -> new option name.
        positional: The option a bare leading argument stood for in the previous release.
        value_aliases: Old valued option -> new option, when a value follows it.
    """
    if not examples:
        raise ValueError(f"rs2v {name}: give at least one example for its help")
    app.command(name, cls=command_class(aliases, positional, value_aliases), epilog=examples_epilog(examples))(function)
