"""MuJoCo at its own default step against the closed form of a straight start (issue 29), and the analytic engine beside it.

A symmetric differential drive started from rest at a constant current obeys
``m_eff u' = 2 (N/R)(K_T I - D N u / R) - f_r m g`` (pure rolling, reflected
rotor and wheel inertia in ``m_eff``; tests/test_analytic.py derives it), so
``u = u_inf (1 - exp(-t / tau))``. MuJoCo ties each wheel's spin to the ground
by a slip law of time constant two steps: the traction needs a slip speed
proportional to the step, and the spin joint's damping (the motor's viscous
and back-EMF damping) used to act at that slipping spin, braking the vehicle
by up to ``tau_slip D N^2 / (I_B + J N^2)`` of its traction (measured on this
vehicle at its default 0.5 ms step: 1.1 % slow at 1 s). The wheel law now
applies that damping at the rolling spin ``v_long / R`` instead (measured:
0.016 % slow); what is left of the slip law is a lag of its time constant.
"""

from __future__ import annotations

import numpy as np
import pytest

import agv_mj
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.load import parse_spec
from helpers import MOTOR, caster, driving, vehicle

K_T, N, J, R, I_B = 0.114, 9.9, 0.0025, 0.075, 0.002  # helpers.MOTOR, driving()
D = 0.05  # a well-damped motor: the spin's own time constant (I_B + J N^2) / (D N^2) = 50 ms
R_c, I_Bc = 0.05, 0.001  # helpers.caster()
F_R, MASS, CURRENT_A = (
    0.0,
    1700.0,
    20.0,
)  # a heavy AGV, still accelerating at 1 s (tau = 1.0 s); no rolling resistance: its low-speed blend would bias the start


def straight_start():
    rr = {"model": "constant", "f_r": F_R}
    motor = dict(MOTOR, viscous_damping_Nms_per_rad=D)
    units = [
        driving("left", 0.0, 0.25, rolling_resistance=rr, motor=motor),
        driving("right", 0.0, -0.25, rolling_resistance=rr, motor=motor),
        caster("front", 0.4, 0.0, rolling_resistance=rr),
        caster("back", -0.4, 0.0, rolling_resistance=rr),
    ]
    spec = parse_spec(vehicle(units, mass=MASS))
    sched = Schedule(current_A={"left": Signal.constant(CURRENT_A), "right": Signal.constant(CURRENT_A)})
    return spec, sched


def closed_form_speed(t):
    m_eff = MASS + 2 * (I_B + J * N**2) / R**2 + 2 * I_Bc / R_c**2
    c = 2 * D * N**2 / R**2
    F0 = 2 * N * K_T * CURRENT_A / R - F_R * MASS * GRAVITY_MPS2
    return F0 / c * (1 - np.exp(-t / (m_eff / c)))


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_a_straight_start_at_the_default_step_is_within_0p1_percent_of_the_closed_form(engine):
    spec, sched = straight_start()
    tr = agv_mj.simulate(spec, sched, engine=engine, duration_s=1.0)  # each engine's default step and v_eps
    expected = closed_form_speed(1.0)
    assert expected > 0.1  # well above v_eps: the law is the thesis's there
    assert tr["u_mps"][-1] == pytest.approx(expected, rel=1e-3)
