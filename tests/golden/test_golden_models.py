"""Golden model outputs: a tiny fixed-seed MRGCN and CNN-LSTM give the committed logits (to 1e-5).

A failure means a model's initialisation or computation changed. If intended, refresh the files
(``python -m tests.golden.refresh``), review the diff and commit it. MRGIN has no golden file
while its layers are being changed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fixtures.golden import GOLDEN_MODELS, model_golden

pytestmark = pytest.mark.torch

DATA = Path(__file__).resolve().parent / "data"
ATOL = 1e-5


@pytest.mark.parametrize("name", GOLDEN_MODELS)
def test_model_output_matches_its_golden_logits(name):
    path = DATA / f"model-{name}.json"
    refresh = f"if intended: python -m tests.golden.refresh {name}, review `git diff tests/golden/data`, commit"
    assert path.is_file(), f"{path} is missing; {refresh}"
    expected = json.loads(path.read_text())
    found = model_golden(name)
    assert found["kwargs"] == expected["kwargs"], f"{name}: the golden model's arguments changed; {refresh}"
    assert found["per_frame"] == expected["per_frame"]
    want, got = np.asarray(expected["logits"]), np.asarray(found["logits"])
    assert got.shape == want.shape, f"{name}: logits {got.shape}, expected {want.shape}; {refresh}"
    worst = float(np.max(np.abs(got - want))) if want.size else 0.0
    assert worst <= ATOL, f"{name}: logits differ from {path.name} by up to {worst:.3g} (> {ATOL}):\n" \
        f"expected {want.tolist()}\nfound    {got.tolist()}\n{refresh}"
