"""With the previous release's readings, today's formulation reproduces the previous implementation (tests/data/d63fa72/README.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj.vehicle.load import load_spec
from helpers import analytic_run

ROOT = Path(__file__).parent.parent
PREVIOUS = Path(__file__).parent / "data" / "d63fa72"


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
@pytest.mark.parametrize("model", ["concic2", "six_wheel_agv"])
def test_lumped_smooth_reproduces_the_previous_newton_euler_model(model, engine):
    # The compiled engine over the whole recorded 2 s; the numpy reference (40x slower) over its first 0.3 s: the start
    # from rest on the currents' steps, the same samples.
    duration = 2.0 if engine == "compiled" else 0.3
    tr = analytic_run(
        load_spec(ROOT / "models" / f"{model}.toml"),
        None,
        duration,
        regularisation="smooth",
        unit_masses="lumped",
        dt_s=5e-4,
        engine=engine,
    )
    with np.load(PREVIOUS / f"{model}_analytic.npz") as ref:
        assert set(ref.files) <= set(tr.names)
        n = len(tr["time_s"])
        assert n == round(duration / 0.01) + 1 and n <= len(ref["time_s"])
        for col in ref.files:
            r = ref[col][:n]
            scale = max(float(np.max(np.abs(r))), 1e-300)
            assert np.max(np.abs(r - tr[col])) <= 1e-12 * scale, col
