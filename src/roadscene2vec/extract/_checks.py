"""Cross-field checks of :class:`~roadscene2vec.extract.config.ExtractionConfig` (internal).

Each failed check raises :class:`FieldProblem` with the dotted path of the offending field, so the
loader can tell the user exactly which entry of the YAML to fix.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from roadscene2vec.types import ActorKind

if TYPE_CHECKING:
    from roadscene2vec.extract.config import ExtractionConfig


class FieldProblem(ValueError):
    """A cross-field check failed; ``path`` is the dotted field path."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message


def _require(condition: bool, path: str, message: str) -> None:
    if not condition:
        raise FieldProblem(path, message)


def check_config(cfg: ExtractionConfig) -> None:
    """Run every check; raise :class:`FieldProblem` at the first failure."""
    _check_vocabularies(cfg)
    _check_relations(cfg)
    _check_proximity(cfg)
    _check_timing(cfg)
    if cfg.rules == "default":
        _check_default(cfg)
    else:
        _check_compat(cfg)
    _check_pairs(cfg)


def _check_vocabularies(cfg: ExtractionConfig) -> None:
    kinds = cfg.node_kinds
    for i, kind in enumerate(kinds):
        _require(bool(kind) and kinds.index(kind) == i, f"node_kinds[{i}]", f"expected unique non-empty names, found {kind!r}")
    for name in ("ego_kind", "lane_kind", "road_kind", "light_kind", "sign_kind"):
        value = getattr(cfg, name)
        if value is None and name in ("light_kind", "sign_kind"):
            continue
        _require(value in kinds, name, f"expected one of node_kinds {list(kinds)}, found {value!r}")
    special = [cfg.ego_kind, cfg.lane_kind, cfg.road_kind, cfg.light_kind, cfg.sign_kind]
    special = [k for k in special if k is not None]
    _require(len(set(special)) == len(special), "node_kinds", f"ego, lane, road, light and sign kinds must differ, found {special}")
    for kind in cfg.name_synonyms:
        _require(kind in kinds, f"name_synonyms.{kind}", f"expected a node kind of {list(kinds)}")


def _check_relations(cfg: ExtractionConfig) -> None:
    rels = cfg.relations
    for i, rel in enumerate(rels):
        _require(bool(rel) and rels.index(rel) == i, f"relations[{i}]", f"expected unique non-empty names, found {rel!r}")
    refs = [("lanes.relation", cfg.lanes.relation)]
    refs += [(f"proximity[{i}].relation", b.relation) for i, b in enumerate(cfg.proximity)]
    refs += [(f"directional.sectors[{i}].relation", s.relation) for i, s in enumerate(cfg.directional.sectors)]
    if cfg.rules == "compat" or any("lateral" in p.relations for p in cfg.pairs):
        refs += [("lateral.left", cfg.lateral.left), ("lateral.right", cfg.lateral.right)]
    refs += [(f"timing.ttc[{i}].relation", b.relation) for i, b in enumerate(cfg.timing.ttc)]
    refs += [(f"timing.headway[{i}].relation", b.relation) for i, b in enumerate(cfg.timing.headway)]
    for path, rel in refs:
        _require(rel in rels, path, f"expected a relation of {list(rels)}, found {rel!r}")
    for rel in cfg.relation_colors:
        _require(rel in rels, f"relation_colors.{rel}", "expected a relation of `relations`")
    missing = [r for r in cfg.emitted_relations() if r not in cfg.relation_colors]
    _require(not missing, "relation_colors", f"every emitted relation needs a colour; missing {missing}")


def _check_proximity(cfg: ExtractionConfig) -> None:
    previous = 0.0
    for i, b in enumerate(cfg.proximity):
        _require(b.max_distance > previous, f"proximity[{i}].max_distance",
                 f"expected bins in strictly ascending order (> {previous}), found {b.max_distance}")
        previous = b.max_distance
    for i, s in enumerate(cfg.directional.sectors):
        for k, (lo, hi) in enumerate(s.ranges_deg):
            _require(0.0 <= lo <= hi <= 360.0, f"directional.sectors[{i}].ranges_deg[{k}]",
                     f"expected 0 <= from <= to <= 360 [deg], found [{lo}, {hi}]")


def _check_timing(cfg: ExtractionConfig) -> None:
    for name in ("ttc", "headway"):
        previous = 0.0
        for i, b in enumerate(getattr(cfg.timing, name)):
            _require(b.max_s > previous, f"timing.{name}[{i}].max_s",
                     f"expected bins in strictly ascending order (> {previous}) [s], found {b.max_s}")
            previous = b.max_s
    used = [i for i, p in enumerate(cfg.pairs) if "timing" in p.relations]
    if used:
        _require(cfg.rules == "default", f"pairs[{used[0]}].relations", "the timing family exists in rules 'default' only")
        _require(bool(cfg.timing.ttc or cfg.timing.headway), "timing",
                 f"pairs[{used[0]}] asks for timing relations but timing.ttc and timing.headway are empty")


def _check_default(cfg: ExtractionConfig) -> None:
    expected = [k.value for k in ActorKind]
    for value in expected:
        _require(value in cfg.actor_kinds, f"actor_kinds.{value}", "expected a node kind (or null to drop these actors)")
    for value, kind in cfg.actor_kinds.items():
        _require(value in expected, f"actor_kinds.{value}", f"expected an actor kind of {expected}")
        _require(kind is None or (kind in cfg.node_kinds and kind not in (cfg.lane_kind, cfg.road_kind, cfg.ego_kind)),
                 f"actor_kinds.{value}", f"expected an actor node kind of {list(cfg.node_kinds)} or null, found {kind!r}")
    for group, members in cfg.kind_groups.items():
        _require(group not in cfg.node_kinds, f"kind_groups.{group}", "a group name must differ from every node kind")
        for k, member in enumerate(members):
            _require(member in cfg.node_kinds, f"kind_groups.{group}[{k}]", f"expected a node kind, found {member!r}")
    ranges = []
    for i, s in enumerate(cfg.directional.sectors):
        for k, (lo, hi) in enumerate(s.ranges_deg):
            _require(lo < hi, f"directional.sectors[{i}].ranges_deg[{k}]", f"expected from < to (half-open), found [{lo}, {hi}]")
            ranges.append((lo, hi, f"directional.sectors[{i}].ranges_deg[{k}]"))
    ranges.sort()
    for (_, hi_a, path_a), (lo_b, _, path_b) in zip(ranges, ranges[1:], strict=False):
        _require(lo_b >= hi_a, path_b, f"overlaps {path_a}; default sectors must be disjoint")
    gate = cfg.directional.gate_relation
    _require(gate is None or gate in [b.relation for b in cfg.proximity], "directional.gate_relation",
             f"expected a proximity relation or null, found {gate!r}")
    lanes = cfg.lanes
    _require(lanes.width is not None, "lanes.width", "expected the lane width used without a lane layout [units]")
    _require(lanes.threshold is None, "lanes.threshold", "read only by rules 'compat'; remove it")
    _require(not lanes.straddle or lanes.straddle_max_distance is not None, "lanes.straddle_max_distance",
             "expected a distance when lanes.straddle is true")
    for k, kind in enumerate(lanes.kinds):
        _require(kind in cfg.node_kinds and kind not in (cfg.lane_kind, cfg.road_kind), f"lanes.kinds[{k}]",
                 f"expected an actor node kind, found {kind!r}")


def _check_compat(cfg: ExtractionConfig) -> None:
    _require(not cfg.actor_kinds, "actor_kinds", "compat types actors by display name (name_synonyms); leave it empty")
    _require(not cfg.kind_groups, "kind_groups", "compat pairs name kinds one by one; leave it empty")
    _require(cfg.directional.gate_relation is None, "directional.gate_relation", "compat has no gate; use null")
    _require(cfg.lanes.threshold is not None, "lanes.threshold", "expected the original's LANE_THRESHOLD")
    _require(not cfg.lanes.straddle, "lanes.straddle", "the original puts every actor in exactly one lane; use false")


def _check_pairs(cfg: ExtractionConfig) -> None:
    allowed = set(cfg.node_kinds) | set(cfg.kind_groups)
    positioned = set(cfg.node_kinds) - {cfg.lane_kind, cfg.road_kind}
    seen: dict[tuple[str, str, str], str] = {}
    for i, pair in enumerate(cfg.pairs):
        families = pair.relations
        _require(len(set(families)) == len(families), f"pairs[{i}].relations", f"duplicate families in {list(families)}")
        for k, name in enumerate(pair.kinds):
            path = f"pairs[{i}].kinds[{k}]"
            _require(name in allowed, path, f"expected a node kind or kind group, found {name!r}")
            if cfg.rules == "compat":
                # The original skips pairs with the road (dead entries) but crashes on lanes.
                _require(name != cfg.lane_kind, path, "lanes have no location: the original crashes on such pairs")
            else:
                for kind in cfg.expand_kinds(name):
                    _require(kind in positioned, path, f"only positioned kinds relate pairwise, found {kind!r}")
        if cfg.rules == "compat":
            _require("lateral" not in families, f"pairs[{i}].relations",
                     "compat derives toLeftOf/toRightOf inside 'directional'; remove 'lateral'")
            continue
        a, b = pair.kinds
        for ka in cfg.expand_kinds(a):
            for kb in cfg.expand_kinds(b):
                for family in families:
                    first, second = sorted((ka, kb))
                    key = (first, second, family)
                    _require(seen.get(key, f"pairs[{i}]") == f"pairs[{i}]", f"pairs[{i}]",
                             f"{family} for ({ka}, {kb}) is already given by {seen.get(key)}; list each pair once")
                    seen[key] = f"pairs[{i}]"
