"""docs/python-api.md: its Python blocks run as they are, in order, in an empty folder."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "python-api.md"


def test_python_api_doc_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.DOTALL)
    assert len(blocks) == 4
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)
    assert (tmp_path / "frame.png").stat().st_size > 5_000
    assert (tmp_path / "explain" / "index.html").is_file()
    assert namespace["result"].attention.sum() > 0.999 and namespace["table"].num_rows == 8
