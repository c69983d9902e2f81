"""The reference tables in docs/ are generated from the declarations and cover every field."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from agv_mj.formats.docs import stale
from agv_mj.formats.reference import declared_paths
from agv_mj.formats.vehicle import VehicleSpec

DOCS = Path(__file__).parent.parent / "docs"


@pytest.mark.xdist_group("equations")  # docs/equations.md derives every shipped vehicle: beside tests/test_equations.py
def test_generated_tables_are_current():
    """Every generated block but docs/compare.md's results and claims, whose rows tests/test_parity.py checks case by case (on
    the worker that runs the case)."""
    assert stale(DOCS, skip=("agv_mj.compare.docs:results", "agv_mj.compare.docs:claims")) == [], (
        "run: python -m agv_mj.formats.docs --write"
    )


def test_every_vehicle_field_is_in_the_reference():
    text = (DOCS / "spec.md").read_text()
    documented = set(re.findall(r"`([A-Za-z_][A-Za-z0-9_.<>]*)`", text))
    missing = sorted(p for p in declared_paths(VehicleSpec) if p not in documented)
    assert not missing, f"docs/spec.md does not document: {missing}"
