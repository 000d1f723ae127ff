"""Node kind of each actor: the corrected typing (default) and the original's substring rule (compat)."""

from __future__ import annotations

import re
from typing import Any

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.types import Actor

_SEPARATORS = re.compile(r"[\s\-_.]+")


def _words(text: str) -> str:
    return f" {_SEPARATORS.sub(' ', text.lower()).strip()} "


class ActorTyper:
    """Maps an :class:`Actor` to the index of its node kind, or ``None`` when it is not a node.

    Default rules: a display name containing a ``name_synonyms`` entry as whole words (any case;
    ``-``, ``_``, ``.`` read as spaces) gets that kind; otherwise ``actor_kinds[actor.kind]``.
    Compat: the original's rule on the display name (see :func:`compat_type`); only vehicles
    become nodes, as the original reads only its ``actors`` key. Results are cached per name.
    """

    #: Marks a cache miss (``None`` is a valid result: "not a node").
    MISSING: Any = object()  # a sentinel: cache.get(key, MISSING) stays typed int | None

    def __init__(self, config: ExtractionConfig) -> None:
        self.config = config
        #: ``(ActorKind value, display name) -> kind index or None``, filled by calls.
        self.cache: dict[tuple[str, str], int | None] = {}
        self._synonyms = [
            (config.kind_index(kind), tuple(_words(s) for s in config.name_synonyms[kind] if s.strip()))
            for kind in config.node_kinds if kind in config.name_synonyms
        ]

    def __call__(self, actor: Actor, *, where: str = "") -> int | None:
        """Kind index of ``actor`` (``None``: not a node); ``where`` names the frame in errors."""
        key = (actor.kind.value, actor.name)
        if key in self.cache:
            return self.cache[key]
        if self.config.rules == "compat":
            if not actor.kind.is_vehicle:
                kind = None
            else:
                name = actor.name or actor.kind.value
                found = compat_type(name, self.config)
                if found is None:
                    raise SceneGraphError(
                        f"{where}actor {actor.actor_id!r}: display name {name!r} matches no type of node_kinds "
                        f"{list(self.config.node_kinds)} nor any name_synonyms entry (the original raises NameError "
                        "here and drops the rest of the clip); add a synonym, e.g. name_synonyms.car"
                    )
                kind = self.config.kind_index(found)
        else:
            words = _words(actor.name) if actor.name else ""
            kind = next((index for index, syns in self._synonyms if any(s in words for s in syns)), None)
            if kind is None:
                target = self.config.actor_kinds.get(actor.kind.value)
                kind = None if target is None else self.config.kind_index(target)
        self.cache[key] = kind
        return kind


def compat_type(name: str, config: ExtractionConfig) -> str | None:
    """The original's typing of a display name, or ``None`` where it raises ``NameError``.

    Types are tried in ``node_kinds`` order; a type matches when the name or its lower case equals
    it, or when one of its synonyms is a substring of the name or of its lower case.
    """
    lower = name.lower()
    for kind in config.node_kinds:
        if name == kind or lower == kind:
            return kind
        if kind in config.name_synonyms:
            for synonym in config.name_synonyms[kind]:
                if synonym in name or synonym in lower:
                    return kind
    return None
