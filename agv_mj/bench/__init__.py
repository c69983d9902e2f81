"""Benchmarks that print ratios measured in one run on one machine (``agv-mj bench``)."""

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent
MODELS = PACKAGE.parent / "models"
CASES = PACKAGE.parent / "compare"
