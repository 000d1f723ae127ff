"""Access to the SUMO installation: the in-process libsumo module and the command-line tools."""

from __future__ import annotations

import contextlib
import functools
import io
import os
import shutil
from pathlib import Path

from roadscene2vec.errors import MissingExtraError, SimulationError


@functools.cache
def libsumo():
    """Import and return ``libsumo`` (in-process SUMO).

    The import prints a pyarrow version notice on stdout; it is swallowed so that command output
    stays clean.

    Raises:
        MissingExtraError: libsumo is not installed.
    """
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import libsumo as module
    except ImportError as exc:
        raise MissingExtraError(
            f"SUMO's in-process library is not installed: `pip install libsumo eclipse-sumo` ({exc})"
        ) from exc
    return module


@functools.cache
def sumo_home() -> Path:
    """The SUMO data folder shipped with the ``eclipse-sumo`` wheel."""
    try:
        import sumo
    except ImportError as exc:
        raise MissingExtraError(
            f"SUMO's command-line tools are not installed: `pip install eclipse-sumo` ({exc})"
        ) from exc
    return Path(sumo.SUMO_HOME)


def tool_path(name: str) -> Path:
    """Path of a SUMO binary (``netconvert``, ``netgenerate``).

    Raises:
        MissingExtraError: the binary cannot be found.
    """
    candidate = sumo_home() / "bin" / name
    if candidate.is_file():
        return candidate
    found = shutil.which(name)
    if found is None:
        raise MissingExtraError(f"SUMO tool {name!r} not found in {candidate.parent} nor on PATH")
    return Path(found)


def tool_env() -> dict[str, str]:
    """Environment for SUMO subprocesses (sets ``SUMO_HOME`` for them only)."""
    return {**os.environ, "SUMO_HOME": str(sumo_home())}


def sumo_version() -> str:
    """Version string of the installed SUMO wheel (part of every network cache key)."""
    try:
        from importlib.metadata import version

        return version("eclipse-sumo")
    except Exception as exc:  # metadata missing: the cache key still needs a value
        raise SimulationError(f"cannot determine the eclipse-sumo version: {exc}") from exc
