"""Every shipped comparison case, analytic against MuJoCo, as a test (docs/compare.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agv_mj.testing import assert_parity, case_files

CASES = case_files(Path(__file__).parent.parent / "compare")


def test_cases_are_shipped():
    names = {p.stem for p in CASES}
    assert {"concic3_4A", "concic3_2p5A", "concic3_1p5A", "concic2_thesis", "six_wheel_manoeuvre", "four_ds_split"} <= names
    assert {"basic_straight", "basic_turn", "basic_start_from_rest", "concic3_free_contact"} <= names


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.stem)
def test_parity(case):
    assert_parity(case)
