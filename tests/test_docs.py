"""The spec reference page documents every field of the format."""

from __future__ import annotations

import re
from pathlib import Path

from agv_mj.schema import documented_paths

DOC = Path(__file__).parent.parent / "docs" / "spec.md"


def test_every_field_is_documented():
    text = DOC.read_text()
    documented = set(re.findall(r"`([A-Za-z_][A-Za-z0-9_.<>]*)`", text))
    missing = sorted(p for p in documented_paths() if p not in documented)
    assert not missing, f"docs/spec.md does not document: {missing}"
