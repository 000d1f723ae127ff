"""`_scene_files`: one walk finds what two `Path.rglob` passes (the previous listing) found."""

from __future__ import annotations

from pathlib import Path

from roadscene2vec.sources.original.reader import _scene_files
from roadscene2vec.util.atomic import is_temporary


def _rglob(scene: Path, suffix: str) -> list[Path]:
    """The listing as it was: ``rglob`` per suffix, files only, no hidden or temporary names."""
    return sorted(p for p in scene.rglob(f"*{suffix}")
                  if p.is_file() and not p.name.startswith(".") and not is_temporary(p))  # fmt: skip


def test_one_walk_lists_what_rglob_listed(tmp_path):
    scene = tmp_path / "scene_raw"
    (scene / "deeper" / "deepest").mkdir(parents=True)
    for name in ("40-139.json", "0.txt", "1.txt", "deeper/2.txt", "deeper/deepest/3.json", ".hidden.json",
                 ".40-139.tmp-abc.json", "notes.md", "a-b.json", "deeper/x.TXT"):  # fmt: skip
        (scene / name).write_text("{}")
    (scene / "folder.json").mkdir()  # a folder with a frame file's name is not a file
    (scene / "folder.json" / "4.json").write_text("{}")
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "5.json").write_text("{}")
    (scene / "linked").symlink_to(outside, target_is_directory=True)  # not followed, as by rglob
    (scene / "linked.json").symlink_to(outside / "5.json")  # a link to a file is a file
    json_files, txt_files = _scene_files(scene)
    assert json_files == _rglob(scene, ".json") and txt_files == _rglob(scene, ".txt")
    assert [p.relative_to(scene).as_posix() for p in json_files] == [
        "40-139.json", "a-b.json", "deeper/deepest/3.json", "folder.json/4.json", "linked.json"]
    assert _scene_files(tmp_path / "absent") == ([], [])
