"""Error hierarchy of roadscene2vec.

Every error raised on bad input subclasses both :class:`RoadScene2VecError` and the built-in
exception a caller would expect (``ValueError``, ``ImportError``, ...), so callers can catch either.
Messages say where (file, frame, key), what was expected and what was found.
"""

from __future__ import annotations

from pathlib import Path


class RoadScene2VecError(Exception):
    """Base class of every error raised by roadscene2vec on purpose."""


class ValidationError(RoadScene2VecError, ValueError):
    """A value handed to a constructor or function is outside what it accepts."""


class SourceFormatError(RoadScene2VecError, ValueError):
    """A file of a dataset does not follow its documented format.

    Args:
        message: What was expected and what was found.
        path: The offending file or folder.
        frame: Frame number (as written in the source) where the problem is, if any.
        key: Dotted key path inside the record, if any (``"ego.location"``).
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        frame: int | str | None = None,
        key: str | None = None,
    ) -> None:
        self.path = None if path is None else Path(path)
        self.frame = frame
        self.key = key
        self.detail = message
        where = []
        if self.path is not None:
            where.append(str(self.path))
        if frame is not None:
            where.append(f"frame {frame}")
        if key is not None:
            where.append(f"key {key!r}")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class ConfigError(RoadScene2VecError, ValueError):
    """A configuration file or value is invalid (the message names the field)."""


class SchemaVersionError(RoadScene2VecError, ValueError):
    """A stored artefact was written with a schema version this release cannot read."""


class SceneGraphError(RoadScene2VecError, ValueError):
    """A scene graph violates its invariants (dangling edge, unknown relation, ...)."""


class SimulationError(RoadScene2VecError, RuntimeError):
    """A simulator failed or could not be reached."""


class MissingExtraError(RoadScene2VecError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


class NotImplementedFeatureError(RoadScene2VecError, NotImplementedError):
    """A documented feature that this release does not implement yet."""


def require_module(module: str, extra: str):
    """Import an optional dependency or raise :class:`MissingExtraError` naming the extra.

    Args:
        module: Importable module name (``"carla"``).
        extra: Name of the package extra that installs it (``"carla"``).

    Returns:
        The imported module.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:  # the extra is absent or broken
        raise MissingExtraError(
            f"the optional dependency {module!r} is not installed: "
            f"install it with `pip install 'roadscene2vec[{extra}]'` ({exc})"
        ) from exc
