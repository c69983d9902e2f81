"""The files shipped with agv-mj: vehicles, comparison cases, paths, sweeps.

Installed, they are package data under ``agv_mj/data/<kind>/`` (the build
copies the repository's ``models/``, ``compare/``, ``paths/`` and ``sweeps/``
there); run from a source checkout, they are those folders themselves. Every
command that takes a file also takes a shipped file's name
(``agv-mj compare concic3_4A``).
"""

from __future__ import annotations

from pathlib import Path

KINDS = {"models": "vehicle", "compare": "case", "paths": "path", "sweeps": "sweep"}
_PACKAGE = Path(__file__).resolve().parent.parent


def folder(kind: str) -> Path:
    """Where the shipped files of ``kind`` (a key of :data:`KINDS`) are."""
    installed = _PACKAGE / "data" / kind
    return installed if installed.is_dir() else _PACKAGE.parent / kind


def files(kind: str) -> list[Path]:
    f = folder(kind)
    return sorted(f.glob("*.toml")) if f.is_dir() else []


def resolve(arg: str, kind: str) -> str:
    """``arg`` itself when it names an existing file (or looks like a path); else the shipped file of that name, if there is one."""
    p = Path(arg)
    if p.exists() or p.suffix or len(p.parts) > 1:
        return arg
    for candidate in files(kind):
        if candidate.stem == arg:
            return str(candidate)
    return arg


def names(kind: str) -> list[str]:
    return [p.stem for p in files(kind)]
