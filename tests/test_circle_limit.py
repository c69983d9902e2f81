"""The circle at the friction limit (docs/limits.md): below the point mass's sqrt(mu g R) the vehicle holds its circle in a steady
state, above it the side slip grows without bound; the threshold within 2 % (runs at 0.98 and 1.02 of it), on both engines.

The vehicle (models/limits/four_ds_circle.toml) is made for the closed form: neutral steer (C_alpha / F_z0 the same on every
wheel, so all four saturate together as the point mass's friction does), brush tyres with slip (traction and side force share
one friction circle), static loads (no load transfer; docs/limits.md gives MuJoCo's contact loads' result too)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj import engines
from agv_mj.compare.limits_circle import circle_inputs, circle_state, critical_speed
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.load import load_spec

SPEC = load_spec(Path(__file__).parent.parent / "models" / "limits" / "four_ds_circle.toml")
R, MU, RAMP, HOLD = 3.5, 0.1, 20.0, 12.0


def _run(engine, fraction):
    v_c = critical_speed(MU, R)
    tr = engines.simulate(SPEC, circle_inputs(SPEC, R, fraction * v_c, RAMP), engine=engine, duration_s=RAMP + HOLD, output_dt_s=0.05)
    return tr, circle_state(tr), v_c


def _acceleration(tr):
    """|a| of the mass centre from the trace (body axes: u' - r v, v' + r u)."""
    t, u, v, r = tr["time_s"], tr["u_mps"], tr["v_mps"], tr["r_radps"]
    return np.hypot(np.gradient(u, t) - r * v, np.gradient(v, t) + r * u)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_the_circle_is_held_below_sqrt_mu_g_R_and_lost_above(engine):
    assert SPEC.load.model == "static" and all(u.tyre.mu == MU for u in SPEC.units)
    # 0.98: a steady state on the circle (the last 6 s), at a speed within 3 % of the closed form.
    tr, s, v_c = _run(engine, 0.98)
    last = tr["time_s"] >= RAMP + HOLD - 6.0
    U, beta, path = s["speed_mps"][last], s["side_slip_rad"][last], s["path_radius_m"][last]
    assert np.min(U) > 0.97 * v_c
    assert np.max(np.abs(path - R)) < 0.005 * R
    assert np.ptp(beta) < 1e-4 and np.ptp(U) < 1e-4 * v_c  # steady
    # 1.02: the side slip grows without end: past 0.1 rad and still growing by the end.
    tr, s, v_c = _run(engine, 1.02)
    t, beta = tr["time_s"], np.abs(s["side_slip_rad"])
    assert beta[-1] > 0.1 and beta[-1] - beta[t <= RAMP + HOLD - 6.0][-1] > 0.03
    assert np.max(s["speed_mps"][t >= RAMP]) > 1.0 * v_c  # it was past the limit (the motors hold the wheels' speeds)
    # Meanwhile no more than the friction: |a| <= mu g (1 % for the samples' differences).
    assert np.max(_acceleration(tr)[t > 1.0]) <= 1.01 * MU * GRAVITY_MPS2
