"""Every shipped comparison case, analytic against MuJoCo, as a test (docs/compare.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agv_mj.compare import docs
from agv_mj.formats.docs import refresh
from agv_mj.testing import ParityError, case_files

ROOT = Path(__file__).parent.parent
CASES = case_files(ROOT / "compare")
pytestmark = pytest.mark.xdist_group("compare")  # one worker runs the cases once (agv_mj.compare.docs caches them) for docs too


def test_cases_are_shipped():
    names = {p.stem for p in CASES}
    assert {"concic3_4A", "concic3_2p5A", "concic3_1p5A", "concic2_thesis", "six_wheel_manoeuvre", "four_ds_split"} <= names
    assert {"basic_straight", "basic_turn", "basic_start_from_rest", "concic3_free_contact"} <= names
    assert {"four_ds_type_b", "six_wheel_roll"} <= names  # a Type B column and 4-DOF roll


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.stem)
def test_parity(case):
    # The same runs as docs/compare.md's tables (agv_mj.compare.docs), run once per process.
    result = docs.case_result(case)
    if not result.ok:
        raise ParityError(f"{result.case.name} ({case}):\n  " + "\n  ".join(result.failures()))


def test_compare_docs_tables_are_current():
    """docs/compare.md's results and claims tables are what the cases give (python -m agv_mj.formats.docs --write)."""
    text = (ROOT / "docs" / "compare.md").read_text()
    assert "agv_mj.compare.docs:results" in text and "agv_mj.compare.docs:claims" in text
    assert refresh(text) == text, "docs/compare.md is stale: run python -m agv_mj.formats.docs --write"
