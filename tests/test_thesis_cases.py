"""The thesis cases against answers from outside the code: a closed form, and the two engines against each other."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj.analytic.run import simulate as analytic_run
from agv_mj.compare.docs import case_result
from agv_mj.compare.run import convergence_rows
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.mujoco.simulator import simulate as mujoco_run
from agv_mj.vehicle.load import load_spec

ROOT = Path(__file__).parent.parent


def concic3_straight_closed_form(spec, current_A: float) -> float:
    """Steady speed of CONCIC-3 driving straight at ``current_A`` on both motors.

    At steady speed the drive forces balance the rolling resistance of all
    four wheels (thesis eq. 4.11 with k2 = 0: f_r F_z each, summing to f_r m g):
        sum_driven (N / R) (K_T I - D N u / R - T_f) = f_r m g
    so u = (sum (N / R)(K_T I - T_f) - f_r m g) / sum (D N^2 / R^2).
    """
    drive = [u for u in spec.units if u.driven]
    f_r = {u.rolling_resistance.f_r for u in spec.units}
    assert len(f_r) == 1, "one rolling coefficient for every wheel"
    push = sum(u.motor.gear_ratio / u.radius_m * (u.motor.torque_constant_Nm_per_A * current_A - u.motor.static_friction_Nm) for u in drive)
    damp = sum(u.motor.viscous_damping_Nms_per_rad * u.motor.gear_ratio**2 / u.radius_m**2 for u in drive)
    return (push - f_r.pop() * spec.body.mass_kg * GRAVITY_MPS2) / damp


def test_concic3_4A_straight_steady_speed_is_the_closed_form():
    """Issue: within 0.1 % on the analytic engine and 0.3 % on MuJoCo (the old smoothing was 2.3 % off)."""
    spec = load_spec(ROOT / "models" / "concic3.toml")
    sched = Schedule(duration_s=6.0, current_A={"front": Signal.constant(4.0), "rear": Signal.constant(4.0)})
    u_inf = concic3_straight_closed_form(spec, 4.0)
    assert 0.1 < u_inf < 0.13  # about 0.12 m/s (ch. 5.2)
    a = analytic_run(spec, sched)
    m = mujoco_run(spec, sched)
    assert abs(a["u_mps"][-1] / u_inf - 1) < 1e-3
    assert abs(m["u_mps"][-1] / u_inf - 1) < 3e-3
    # Settled: the motor time constant is about 0.26 s, the run 6 s.
    assert abs(a["u_mps"][-1] - a["u_mps"][-50]) < 1e-9


@pytest.mark.xdist_group("case:concic2_thesis")  # the case's cached runs (agv_mj.compare.docs), on the worker that has them
def test_concic2_yaw_rates_agree_over_10s():
    """Issue: CONCIC-2 over 10 s, the engines' yaw rates within 0.5 % at the end (4.4 % before the units' masses moved with them)."""
    result = case_result(ROOT / "compare" / "concic2_thesis.toml")
    assert result.case.duration_s == 10.0
    a, m = result.analytic, result.mujoco  # run_analytic and run_mujoco of the case
    r_a, r_m = a["r_radps"][-1], m["r_radps"][-1]
    assert abs(r_a) > 0.1
    assert abs(r_m - r_a) < 0.005 * abs(r_a)


@pytest.fixture(scope="module")
def concic3_4A():
    return case_result(ROOT / "compare" / "concic3_4A.toml")  # compare() of the case, cached per process


@pytest.mark.xdist_group("case:concic3_4A")  # the case's cached runs, on the worker that has them
def test_concic3_4A_yaw_rate_error_is_small_after_the_steering_step(concic3_4A):
    """Issue: yaw-rate max error under 5 % of the signal's range with ideal steering in both engines (74 % with a servo in MuJoCo only)."""
    res = concic3_4A
    assert res.case.model.steering == "ideal"
    r_a = res.analytic["r_radps"]
    err = np.max(np.abs(r_a - res.mujoco["r_radps"]))
    assert err < 0.05 * np.ptp(r_a)


@pytest.mark.xdist_group("case:concic3_4A")
def test_concic3_4A_error_shrinks_with_the_mujoco_step(concic3_4A):
    rows = convergence_rows(concic3_4A, signals=("r_radps", "u_mps"))
    for s in ("r_radps_max", "u_mps_max", "r_radps_rms"):
        e = [row[s] for row in rows]
        assert e[0] > e[1] > e[2], (s, e)
        assert e[0] / e[2] > 3.0, (s, e)  # first order: 4x from h to h/4
