"""A mutation corpus of clip folders, generated here (no stored corpus): hostile values, keys and files.

:func:`seed_clips` writes good clip folders (ours with exact ``rs2v`` records, and the original
recorders' three layouts); :func:`mutate_clip` copies one and damages it in one way chosen by a
seeded RNG. The kinds follow issue #16: out-of-range numbers (beyond int64, ``1e400``, NaN),
non-canonical or huge frame keys, lone surrogates, deep nesting, duplicate keys, decreasing
timestamps, broken ``label.txt``/``metadata.txt``/``clip.json``, truncated, binary or UTF-16 files.
"""

from __future__ import annotations

import json
import random
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: JSON texts of hostile values (written verbatim into a file).
HOSTILE_VALUES: tuple[str, ...] = (
    "1" + "0" * 5000, "-" + "9" * 4400, "1e400", "-1e400", "NaN", "Infinity", "-Infinity", "1e308", "-1e308",
    "1e30", "-1e30", "9223372036854775807", "9223372036854775808", "-9223372036854775809",
    "18446744073709551616", "2147483648", "-2147483649", "1e18", '"\\ud800"', '"a\\udfffb"', '""', '"x"',
    '"\\u00b2"', '"\\u0663"', "null", "true", "false", "[]", "{}", "[" * 1200 + "]" * 1200,
    '{"a":' * 1200 + "1" + "}" * 1200, '"' + "a" * 70000 + '"', "-1", "0", "0.5", "1e-320", "-0.0", "1.5",
    '{"a": 1, "a": 2}', "[1, 2]", "[1e400, 0, 0]", "[NaN, 0, 0]", '[0, 0, "0"]', "[1e300, 1e300, 1e300]",
    "[9223372036854775808, 0, 0]", "123456789012", '"ego"', '"\\u0000"',
)  # fmt: skip
#: Frame-number keys that must not be taken as frame numbers (or must be refused cleanly).
HOSTILE_FRAME_KEYS: tuple[str, ...] = (
    "\\u00b2", "\\u0663", "40\\n", " 40", "040", "-1", "1e3", "", "\\ud800", "9223372036854775808",
    "1" + "0" * 400, "1" * 5000, "0x10", "+5", "4 0",
)  # fmt: skip
HOSTILE_KEYS: tuple[str, ...] = ("\\ud800", "", "\\u00b2", "a\\udc80", "ego", "0", "x" * 5000)
LABEL_TEXTS: tuple[str, ...] = (
    "0.5, 99999999999999999999", "0.5, 1e18", "0.5, 2147483648", "0.5, 1" + "0" * 5000, "nan, 1", "1e400, 1",
    "", "\n", "0.5", "0.5,", ", 3", "-2.0000001, 1", "2, 0", "0.5, -1", "0.5, 1.5", "0.5, inf", "١, ٢",
    "0.5, 9223372036854775808", "1" + "0" * 5000 + ", 1", "0x1p-2, 1", "\x00\x01", "0.5, 1\n0.7, 2",
)  # fmt: skip
METADATA_TEXTS: tuple[str, ...] = (
    "{1: 2}", "{(1, 2): 3}", "{None: 1}", "{'a': 1e400}", "{'a': b'x'}", "{'a': {1, 2}}", "{'a': 1j}",
    "{'a': ...}", "[1, 2]", "'text'", "{'a': " * 1000 + "1" + "}" * 1000, '{"a": ' * 1000 + "1" + "}" * 1000,
    "{'a': " + "1" * 5000 + "}", '{"a": NaN}', '{"a": 1, "a": 2}', "{'rs2v_trim': {'first': 'x'}}",
    "{'rs2v_trim': {'first': 10**30}}", "{'a': '\\ud800'}", "{True: 1}", "{1.5: 2}", "{'a': float('nan')}",
    "{'rs2v_trim': {'first': 99999999999999999999999, 'last': 1}}", '{"a": 1' * 3, "\xff\xfe",
)  # fmt: skip
CLIP_JSON_FIELDS: tuple[tuple[str, ...], ...] = (
    ("frame_period_s",), ("schema_version",), ("format",), ("timestamps_s",), ("labels",),
    ("labels", "risk_mean"), ("labels", "risk_count"), ("labels", "risky_threshold"),
    ("labels", "collision"), ("labels", "collision_frame"),
)  # fmt: skip

_TOKEN = "__rs2v_fuzz_token__"


def seed_clips(root: Path) -> list[Path]:
    """Write the good clips that mutants start from; return their folders."""
    from fixtures.seed_clips import seed_clips as write_seeds  # lazy: the lock-holder subprocess lacks it

    return write_seeds(root)


def _paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            out += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            out += _paths(item, (*prefix, i))
    return out


def _set(tree: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return tree


def _dumps_with(tree: Any, replacement: str) -> str:
    return json.dumps(tree).replace(json.dumps(_TOKEN), replacement)


def _mutate_json(text: str, rng: random.Random) -> str:
    """One structural change of a JSON document: a hostile value, a hostile key, a deletion."""
    tree = json.loads(text)
    paths = _paths(tree)
    path = rng.choice(paths[1:] or paths)
    choice = rng.random()
    if choice < 0.6 or not path:
        return _dumps_with(_set(tree, path, _TOKEN), rng.choice(HOSTILE_VALUES))
    parent = tree
    for key in path[:-1]:
        parent = parent[key]
    if isinstance(parent, list):
        if choice < 0.8:
            del parent[path[-1]]
        else:
            parent.append(parent[path[-1]])
        return json.dumps(tree)
    if choice < 0.75:
        del parent[path[-1]]
        return json.dumps(tree)
    keys = HOSTILE_FRAME_KEYS if len(path) == 1 else HOSTILE_KEYS
    items = list(parent.items())
    index = [k for k, _ in items].index(path[-1])
    new_key = rng.choice(keys)
    pieces = []
    for k, v in items:
        key_text = json.dumps(k) if k != path[-1] else f'"{new_key}"'
        pieces.append(f"{key_text}: {json.dumps(v)}")
    if choice > 0.9:  # a duplicated entry (same key twice)
        pieces.insert(index, f"{json.dumps(path[-1])}: {json.dumps(items[index][1])}")
        pieces[index + 1] = f"{json.dumps(path[-1])}: {json.dumps(items[index][1])}"
    inner = ", ".join(pieces)
    return _dumps_with(_set(tree, path[:-1], _TOKEN), "{" + inner + "}") if path[:-1] else "{" + inner + "}"


def _mutate_bytes(data: bytes, rng: random.Random) -> bytes:
    """A file-level change: truncation, random bytes, another encoding, emptiness, a byte flip."""
    kind = rng.randrange(7)
    if kind == 0 and data:
        return data[: rng.randrange(len(data))]
    if kind == 1:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
    if kind == 2:
        return data.decode("utf-8", "replace").encode("utf-16")
    if kind == 3:
        return b""
    if kind == 4 and data:
        at = rng.randrange(len(data))
        return data[:at] + bytes([rng.randrange(256)]) + data[at + 1 :]
    if kind == 5:
        return b"\xef\xbb\xbf" + data
    return b"[" * 5000 + b"]" * 5000


def _scene_file(folder: Path) -> Path:
    files = sorted(p for p in (folder / "scene_raw").iterdir() if p.suffix in (".json", ".txt"))
    return files[0]


def _clip_json_edit(folder: Path, rng: random.Random) -> None:
    path = folder / "rs2v" / "clip.json"
    if not path.is_file():
        return _scene_edit(folder, rng)
    record = json.loads(path.read_text())
    if rng.random() < 0.3:  # timestamps: decreasing, non-canonical keys, hostile values
        frames = sorted(int(k) for k in json.loads(_scene_file(folder).read_text()))
        stamps = {str(n): 0.1 * i for i, n in enumerate(frames)}
        kind = rng.randrange(4)
        if kind == 0:
            stamps = {str(n): -0.1 * i for i, n in enumerate(frames)}
        elif kind == 1:
            stamps[rng.choice(HOSTILE_FRAME_KEYS).encode().decode("unicode_escape", "replace")] = 0.5
        elif kind == 2:
            stamps[str(frames[-1])] = stamps[str(frames[0])]
        else:
            record["timestamps_s"] = stamps
            path.write_text(_dumps_with(_set(record, ("timestamps_s", str(frames[0])), _TOKEN), rng.choice(HOSTILE_VALUES)))
            return None
        record["timestamps_s"] = stamps
        path.write_text(json.dumps(record, ensure_ascii=False), encoding="utf-8", errors="surrogatepass")
        return None
    field = rng.choice(CLIP_JSON_FIELDS)
    path.write_text(_dumps_with(_set(record, field, _TOKEN), rng.choice(HOSTILE_VALUES)))
    return None


def _scene_edit(folder: Path, rng: random.Random) -> None:
    path = _scene_file(folder)
    if rng.random() < 0.15:
        path.write_bytes(_mutate_bytes(path.read_bytes(), rng))
    else:
        path.write_text(_mutate_json(path.read_text(), rng))


def _label_edit(folder: Path, rng: random.Random) -> None:
    (folder / "label.txt").write_text(rng.choice(LABEL_TEXTS), encoding="utf-8", errors="surrogatepass")


def _metadata_edit(folder: Path, rng: random.Random) -> None:
    path = folder / "metadata.txt"
    if rng.random() < 0.7:
        path.write_text(rng.choice(METADATA_TEXTS), encoding="utf-8", errors="surrogatepass")
    else:
        path.write_bytes(_mutate_bytes(path.read_bytes() if path.is_file() else b"{}", rng))


def _ignore_edit(folder: Path, rng: random.Random) -> None:
    text = rng.choice(("\u0663", "\u00b2", "1" * 5000, "-0", "0.5", "", "\xff", "1e3", "true"))
    (folder / "ignore.txt").write_text(text, encoding="utf-8")


def _sidecar_bytes(folder: Path, rng: random.Random) -> None:
    path = folder / "rs2v" / "clip.json"
    if path.is_file():
        path.write_bytes(_mutate_bytes(path.read_bytes(), rng))
    else:
        _label_edit(folder, rng)


EDITS: tuple[tuple[str, float, Callable[[Path, random.Random], None]], ...] = (
    ("scene", 0.55, _scene_edit),
    ("clip.json", 0.15, _clip_json_edit),
    ("clip.json bytes", 0.04, _sidecar_bytes),
    ("label.txt", 0.1, _label_edit),
    ("metadata.txt", 0.11, _metadata_edit),
    ("ignore.txt", 0.05, _ignore_edit),
)


def mutate_clip(seed_folder: Path, target: Path, rng: random.Random) -> str:
    """Copy ``seed_folder`` to ``target`` and damage the copy once; return the kind of damage."""
    shutil.copytree(seed_folder, target)
    pick = rng.random()
    for name, weight, edit in EDITS:
        pick -= weight
        if pick <= 0:
            edit(target, rng)
            return name
    EDITS[0][2](target, rng)
    return EDITS[0][0]
