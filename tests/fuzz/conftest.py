"""Fixtures of the fuzz suite: its helper modules on the path, a folder of good clips."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
