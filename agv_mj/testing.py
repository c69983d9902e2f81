"""Parity checks for users' CI: analytic against MuJoCo on comparison cases.

Either call :func:`assert_parity` in a test::

    import pytest
    from agv_mj.testing import assert_parity, case_files

    @pytest.mark.parametrize("case", case_files("my_cases"), ids=lambda p: p.stem)
    def test_parity(case):
        assert_parity(case)

or let the pytest plugin (installed with agv-mj) collect case files directly:
``pytest my_cases/`` runs every ``*.toml`` there that has a ``[case]`` table.
A failure names each signal over its tolerance, the time of its largest error
and the error, and each thesis claim that came out otherwise than stated.
"""

from __future__ import annotations

from pathlib import Path

from agv_mj.compare.case import load_case
from agv_mj.compare.run import Result, compare


class ParityError(AssertionError):
    """A case exceeded a tolerance or a claim came out otherwise."""


def case_files(directory: str | Path = "compare") -> list[Path]:
    """The case files (``*.toml`` with a ``[case]`` table) in ``directory``, sorted."""
    import tomllib

    out = []
    for p in sorted(Path(directory).glob("*.toml")):
        try:
            if "case" in tomllib.loads(p.read_text(encoding="utf-8")):
                out.append(p)
        except (OSError, tomllib.TOMLDecodeError):
            out.append(p)  # let load_case report the problem
    return out


def assert_parity(case: str | Path) -> Result:
    """Run ``case`` on both engines; raise :class:`ParityError` listing every failure."""
    result = compare(load_case(case))
    if not result.ok:
        lines = "\n  ".join(result.failures())
        raise ParityError(f"{result.case.name} ({case}):\n  {lines}")
    return result
