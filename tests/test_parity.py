"""Every shipped comparison case, analytic against MuJoCo, as a test (docs/compare.md).

One test per case runs it (once per process: agv_mj.compare.docs caches the runs) and checks what depends on its runs: the
error budget, its rows of docs/compare.md's generated tables, and its traces against main be9b802's digests. The cases spread
over the workers (each in its own xdist group, with the other tests that read its cached runs)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agv_mj.compare import docs
from agv_mj.formats.docs import block
from agv_mj.formats.reference import markdown_table
from agv_mj.testing import ParityError, case_files
from helpers import digest

ROOT = Path(__file__).parent.parent
CASES = case_files(ROOT / "compare")
COMPARE_MD = ROOT / "docs" / "compare.md"
DIGESTS = Path(__file__).parent / "data" / "trace_digests.json"
RESULTS, CLAIMS = "agv_mj.compare.docs:results", "agv_mj.compare.docs:claims"


def case_group(stem: str) -> str:
    """The xdist group of a case: the tests that read its cached runs share a worker."""
    return f"case:{stem}"


def test_cases_are_shipped():
    names = {p.stem for p in CASES}
    assert {"concic3_4A", "concic3_2p5A", "concic3_1p5A", "concic2_thesis", "six_wheel_manoeuvre", "four_ds_split"} <= names
    assert {"basic_straight", "basic_turn", "basic_start_from_rest", "concic3_free_contact"} <= names
    assert {"four_ds_type_b", "six_wheel_roll"} <= names  # a Type B column and 4-DOF roll


def _table_lines(header, rows) -> list[str]:
    return markdown_table(header, rows).splitlines()[2:]


@pytest.mark.parametrize("case", [pytest.param(p, marks=pytest.mark.xdist_group(case_group(p.stem)), id=p.stem) for p in CASES])
def test_parity(case):
    result = docs.case_result(case)
    if not result.ok:
        raise ParityError(f"{result.case.name} ({case}):\n  " + "\n  ".join(result.failures()))
    # Its rows of docs/compare.md's tables are what its runs give (python -m agv_mj.formats.docs --write renders them).
    text = COMPARE_MD.read_text()
    stem = f"| `{case.stem}` |"
    stale = "docs/compare.md is stale: run python -m agv_mj.formats.docs --write"
    assert [ln for ln in block(text, RESULTS) if ln.startswith(stem)] == _table_lines(
        docs.RESULTS_HEADER, [docs.result_row(case.stem, result)]
    ), stale
    assert [ln for ln in block(text, CLAIMS) if ln.startswith(stem)] == _table_lines(
        docs.CLAIMS_HEADER, docs.claim_rows(case.stem, result)
    ), stale
    # Its traces (analytic, MuJoCo at h, h/2, h/4, variants) are bit for bit main be9b802's, for the cases main had.
    ref = json.loads(DIGESTS.read_text())
    if f"{case.stem}/analytic" not in ref:
        return
    got = {
        f"{case.stem}/analytic": result.analytic,
        **{f"{case.stem}/mujoco_h{2**k}": m for k, m in enumerate((result.mujoco, *result.refined))},
    }
    for n, (a, m) in result.variants.items():
        got[f"{case.stem}/variant_{n}/analytic"], got[f"{case.stem}/variant_{n}/mujoco"] = a, m
    for key, tr in got.items():
        assert digest(tr) == ref[key], f"{key}: the trace changed"


def test_the_generated_tables_have_one_place_per_case():
    """The results table: its header and one row per case, in the cases' order; the claims table: its header, rows of shipped
    cases only, grouped in that order (each row's content is its case's test_parity)."""
    text = COMPARE_MD.read_text()
    results, claims = block(text, RESULTS), block(text, CLAIMS)
    assert results[:2] == markdown_table(docs.RESULTS_HEADER, []).splitlines()
    assert claims[:2] == markdown_table(docs.CLAIMS_HEADER, []).splitlines()
    stems = [p.stem for p in sorted(CASES)]
    assert [ln.split("`")[1] for ln in results[2:]] == stems
    order = [ln.split("`")[1] for ln in claims[2:]]
    assert order == sorted(order, key=stems.index)
    ref = json.loads(DIGESTS.read_text())
    assert len({k.split("/")[0] for k in ref if not k.startswith("model_")}) >= 16  # the cases main had, checked case by case
