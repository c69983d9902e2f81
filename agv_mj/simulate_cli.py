"""``agv-mj simulate``: registered here so cli.py stays small."""

from __future__ import annotations


def register(sub) -> None:
    """No engine commands yet."""
