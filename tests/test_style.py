"""The formatter and the linter over every Python file (configuration in pyproject.toml, [tool.ruff])."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent


def _ruff() -> list[str]:
    exe = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    if not Path(exe).exists():
        pytest.fail("ruff is not installed: pip install -e '.[test]'")
    return [exe]


def test_every_file_is_formatted():
    r = subprocess.run([*_ruff(), "format", "--check", "agv_mj", "tests"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, "run: ruff format agv_mj tests\n" + r.stdout + r.stderr


def test_lint_is_clean():
    r = subprocess.run([*_ruff(), "check", "agv_mj", "tests"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
