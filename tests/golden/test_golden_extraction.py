"""Golden extraction: the graphs of one hand-built clip under every preset, node for node and edge for edge.

A failure means extraction changed. If the change is intended, refresh the files
(``python -m tests.golden.refresh``, see ``tests/golden/refresh.py``), review the diff and
commit it; schema or rule changes also bump ``schema_version`` (style guide).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from fixtures.golden import GOLDEN_PRESETS, extraction_golden

DATA = Path(__file__).resolve().parent / "data"
REFRESH = "if intended: python -m tests.golden.refresh {name}, review `git diff tests/golden/data`, commit"


def _diff(kind: str, expected: list, found: list) -> list[str]:
    want, got = Counter(map(tuple, expected)), Counter(map(tuple, found))
    lines = [f"  missing {kind}: {item}" for item in sorted((want - got).elements())]
    lines += [f"  extra {kind}: {item}" for item in sorted((got - want).elements())]
    if not lines and expected != found:
        lines.append(f"  same {kind} in another order")
    return lines


@pytest.mark.parametrize("preset", GOLDEN_PRESETS)
def test_extraction_matches_its_golden_graph(preset):
    path = DATA / f"extract-{preset}.json"
    assert path.is_file(), f"{path} is missing; " + REFRESH.format(name=preset)
    expected = json.loads(path.read_text())
    found = extraction_golden(preset)
    problems = []
    if len(expected["frames"]) != len(found["frames"]):
        problems.append(f"  {len(found['frames'])} frames, expected {len(expected['frames'])}")
    for want, got in zip(expected["frames"], found["frames"], strict=False):
        lines = _diff("node", want["nodes"], got["nodes"]) + _diff("edge", want["edges"], got["edges"])
        if want["frame_index"] != got["frame_index"]:
            lines.insert(0, f"  frame_index {got['frame_index']}, expected {want['frame_index']}")
        if lines:
            problems += [f" frame {want['frame_index']}:", *lines]
    assert not problems, f"preset {preset!r}: extraction differs from {path.name}:\n" + "\n".join(problems) + \
        "\n" + REFRESH.format(name=preset)
