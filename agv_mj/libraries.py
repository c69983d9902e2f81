"""Where agv-mj's built native libraries are (``agv_mj/_native/``, built by CMakeLists.txt at install)."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def library_path(library: str, env_var: str) -> Path | None:
    """A built native library: ``$env_var``, else ``agv_mj/_native/`` in this package or on ``sys.path``; None where it is not built."""
    env = os.environ.get(env_var)
    if env:
        return Path(env)
    for base in (Path(__file__).resolve().parent, *(Path(p) / "agv_mj" for p in sys.path)):
        p = base / "_native" / library
        if p.exists():
            return p
    return None
