"""The error hierarchy subclasses built-ins and names where the problem is."""

from __future__ import annotations

import pytest

from roadscene2vec import errors


def test_source_format_error_names_file_frame_and_key(tmp_path):
    err = errors.SourceFormatError("expected a list of 3 numbers, found 'abc'", path=tmp_path / "a.json", frame=12, key="ego.location")
    text = str(err)
    assert "a.json" in text and "frame 12" in text and "'ego.location'" in text and "found 'abc'" in text
    assert isinstance(err, ValueError) and isinstance(err, errors.RoadScene2VecError)
    assert err.frame == 12 and err.key == "ego.location"


def test_require_module_names_the_extra():
    with pytest.raises(errors.MissingExtraError, match=r"roadscene2vec\[nothere\]"):
        errors.require_module("roadscene2vec_no_such_module", "nothere")
    assert errors.require_module("json", "none").dumps([1]) == "[1]"
    assert issubclass(errors.MissingExtraError, ImportError)
