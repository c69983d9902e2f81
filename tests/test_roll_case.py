"""The shipped 4-DOF roll case against the quasi-static closed form of the roll equation (both engines)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj.compare.docs import case_result

ROOT = Path(__file__).parent.parent
G = 9.81  # the vehicle files' gravity (agv_mj.formats.vehicle.GRAVITY_MPS2)


@pytest.mark.xdist_group("case:six_wheel_roll")  # the case's cached runs (agv_mj.compare.docs), on the worker that has them
def test_steady_roll_equals_the_closed_form_on_both_engines():
    """Eq. 3.14 (ISO 8855) with p = p' = v' = r' = 0: (C_phi - m_s g h_s) phi = m_s h_s u r. The turn settles by 6 s."""
    r = case_result(ROOT / "compare" / "six_wheel_roll.toml")
    assert r.ok, r.failures()
    b = r.case.spec.body
    assert r.case.spec.dof == 4 and b.sprung_mass_kg == 1500.0
    for tr in (r.analytic, r.mujoco):
        late = tr["time_s"] >= 6.0
        phi = tr["roll_rad"][late]
        expect = (
            b.sprung_mass_kg
            * b.sprung_cg_above_roll_axis_m
            * tr["u_mps"][late]
            * tr["r_radps"][late]
            / (b.roll_stiffness_Nm_per_rad - b.sprung_mass_kg * G * b.sprung_cg_above_roll_axis_m)
        )
        assert np.all(phi < -5e-4)  # a right turn (r < 0): the body leans left, out of the turn
        np.testing.assert_allclose(phi, expect, rtol=5e-3)
