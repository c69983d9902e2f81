"""Traces are bit for bit those of the recorded reference runs (tests/data/golden/README.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj.vehicle.load import load_spec
from helpers import analytic_run, mujoco_run

ROOT = Path(__file__).parent.parent
GOLDEN = Path(__file__).parent / "data" / "golden"

RUNS = {
    "concic2_analytic": ("concic2", analytic_run, {}),
    "six_wheel_agv_analytic": ("six_wheel_agv", analytic_run, {}),
    "concic3_mujoco_planar": ("concic3", mujoco_run, {}),
    "four_ds_mujoco_free": ("four_ds", mujoco_run, {"base": "free", "load": "contact"}),
}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_trace_is_bitwise_the_reference(name):
    model, run, opts = RUNS[name]
    tr = run(load_spec(ROOT / "models" / f"{model}.toml"), None, 2.0, **opts)
    with np.load(GOLDEN / f"{name}.npz") as ref:
        assert list(ref.files) == tr.names
        for col in ref.files:
            assert np.array_equal(ref[col], tr[col]), f"{col}: max |diff| {np.max(np.abs(ref[col] - tr[col])):.3g}"
