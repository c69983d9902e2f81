"""Generated tables of ``docs/compare.md``: every shipped case's budget and claims.

``python -m agv_mj.formats.docs --write`` renders the blocks
``<!-- generated: agv_mj.compare.docs:results -->`` and
``<!-- generated: agv_mj.compare.docs:claims -->`` from runs of
``compare/*.toml`` (about a minute); ``tests/test_parity.py`` runs each case
through :func:`case_result` and checks its rows (:func:`result_row`,
:func:`claim_rows`) case by case, so the tables are never typed and never stale.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from agv_mj.formats.reference import markdown_table

CASES = Path(__file__).resolve().parent.parent.parent / "compare"


def case_result(path):
    """The comparison of one case file (cached per process: the parity tests and the docs share the runs)."""
    return _case_result(str(Path(path).resolve()))


@lru_cache(maxsize=None)
def _case_result(path: str):
    from agv_mj.compare.case import load_case
    from agv_mj.compare.run import compare

    return compare(load_case(path))


def case_results(folder: Path = CASES) -> dict:
    """``stem -> Result`` for every case file in ``folder``."""
    return {p.stem: case_result(str(p)) for p in sorted(folder.glob("*.toml"))}


def _g(x: float) -> str:
    return f"{x:.2g}"


RESULTS_HEADER = (
    "case",
    "MuJoCo base/load",
    "dt [s]",
    "u max err",
    "r max err",
    "final pos err [m]",
    "order (u)",
    "closest to its limit: remains of allowed",
    "documented signals",
    "claims",
    "verdict",
)
CLAIMS_HEADER = ("case", "claim", "in agv-mj (both engines)")


def result_row(stem: str, r) -> tuple[str, ...]:
    """A case's row of the results table: the budget's worst use, the largest differences, the claims."""
    worst = max(r.budgets + r.pose, key=lambda b: b.limit / (b.model_difference + b.floor))
    by = {b.name: b for b in r.budgets}
    pick = lambda n: _g(by[n].error) if n in by else "-"  # noqa: E731
    claims_ = {c.claim: c.expected for c in r.checks}
    held, noted = sum(claims_.values()), len(claims_) - sum(claims_.values())
    documented = sum(1 for b in r.budgets + r.pose if b.model_difference > 0)
    return (
        f"`{stem}`",
        f"{r.case.mujoco.base}/{r.case.mujoco.load}",
        f"{r.mujoco.meta['dt_s']:g}",
        pick("u_mps"),
        pick("r_radps"),
        _g(r.pose[0].error),
        f"{by['u_mps'].order:.2g}" if "u_mps" in by else "-",
        f"{worst.name}: {_g(worst.limit)} of {_g(worst.model_difference + worst.floor)}",
        str(documented) if documented else "-",
        f"{held} hold, {noted} do not" if claims_ else "-",
        "pass" if r.ok else "**FAIL**",
    )


def claim_rows(stem: str, r) -> list[tuple[str, ...]]:
    """A case's rows of the claims table: each recorded claim once, held in both engines or not, and why."""
    rows, seen = [], set()
    for c in r.checks:
        if c.claim in seen:
            continue
        seen.add(c.claim)
        mine = [k for k in r.checks if k.claim == c.claim]
        verdict = (
            "holds"
            if all(k.passed for k in mine)
            else ("does not hold" if not any(k.passed for k in mine) else "holds on " + ", ".join(k.engine for k in mine if k.passed))
        )
        rows.append((f"`{stem}`", c.claim, verdict + ("" if c.expected else f": {c.reason}")))
    return rows


def results() -> str:
    """One row per case (:func:`result_row`)."""
    return markdown_table(RESULTS_HEADER, [result_row(stem, r) for stem, r in case_results().items()]) + "\n"


def claims() -> str:
    """Every recorded claim of the thesis cases (:func:`claim_rows`)."""
    return markdown_table(CLAIMS_HEADER, [row for stem, r in case_results().items() for row in claim_rows(stem, r)]) + "\n"
