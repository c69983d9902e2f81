"""Braking by the motors (docs/limits.md, "Motor braking"): shorting a voltage-driven DC motor's terminals (voltage 0) brakes
with -(K_T k_e / R_a + D) N^2 omega; on rolling wheels driving straight the speed then decays as exp(-t / tau),
tau = m_eff R^2 / sum N^2 (K_T k_e / R_a + D), m_eff the mass plus the spins' added mass (J N^2 + I_B) / R^2 per wheel. The
kinetic energy goes into the windings and the motors' viscous drag."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj import engines
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import ConstantRolling
from agv_mj.vehicle.load import load_spec

MODELS = Path(__file__).parent.parent / "models"
SHORT_S = 2.5  # the terminals are shorted here, after 16 time constants of the drive at 24 V


def _vehicle():
    """four_ds_circle (voltage data on every motor) with rolling wheels (no tyre table), no rolling resistance, R_a = 2 ohm."""
    spec = load_spec(MODELS / "limits" / "four_ds_circle.toml")
    units = tuple(
        replace(u, tyre=None, rolling_resistance=ConstantRolling(f_r=0.0), motor=replace(u.motor, resistance_ohm=2.0)) for u in spec.units
    )
    return replace(spec, units=units)


def _tau(spec):
    m_eff, c = spec.body.mass_kg, 0.0  # the whole vehicle's mass (the units' are in it)
    for u in spec.units:
        m, R = u.motor, u.radius_m
        m_eff += (u.spin_inertia_kgm2 + m.rotor_inertia_kgm2 * m.gear_ratio**2) / R**2
        c += (
            m.gear_ratio**2 * (m.torque_constant_Nm_per_A * m.back_emf_Vs_per_rad / m.resistance_ohm + m.viscous_damping_Nms_per_rad) / R**2
        )
    return m_eff / c, m_eff


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_shorted_motors_brake_the_speed_exponentially(engine):
    spec = _vehicle()
    tau, _ = _tau(spec)
    names = [u.name for u in spec.units]
    sched = Schedule(voltage_V={n: Signal.step(0.0, time_s=SHORT_S, before=24.0) for n in names})
    dt = 0.002
    tr = engines.simulate(spec, sched, engine=engine, duration_s=SHORT_S + round(4 * tau / dt) * dt, output_dt_s=dt)
    t, u = tr["time_s"], tr["u_mps"]
    k0 = int(np.flatnonzero(t >= SHORT_S - 1e-12)[0])
    assert 0.1 < tau < 1.0 and u[k0] > 0.3
    assert abs(u[k0 - 50] - u[k0]) < 1e-6 * u[k0]  # steady before the short
    rel = u[k0:] / u[k0]
    want = np.exp(-(t[k0:] - t[k0]) / tau)
    # RK4's error is of its step's fourth order. MuJoCo's step is first order: the voltage held over a step shifts the curve by
    # up to one step (dt / tau of it), and the implicit damping is off in the decay rate by about dt / (2 tau), which makes at
    # most e^-1 (dt / (2 tau)) of it: 1.5 dt / tau bounds both.
    tol = 1e-6 if engine == "analytic" else 1.5 * tr.meta["dt_s"] / tau
    assert np.max(np.abs(rel - want)) <= tol, np.max(np.abs(rel - want))


def test_the_kinetic_energy_goes_into_the_windings_and_the_drag():
    """From the short on: sum over motors of the integral of R_a I^2 + D (N omega)^2 equals the kinetic energy lost,
    1/2 m_eff (u0^2 - u1^2) (trapezoid rule at 2 ms on a curve of tau / 2 = 77 ms: 1e-4 of it)."""
    spec = _vehicle()
    tau, m_eff = _tau(spec)
    names = [u.name for u in spec.units]
    sched = Schedule(voltage_V={n: Signal.step(0.0, time_s=SHORT_S, before=24.0) for n in names})
    dt = 0.002
    tr = engines.simulate(spec, sched, duration_s=SHORT_S + round(4 * tau / dt) * dt, output_dt_s=dt)
    t = tr["time_s"]
    after = t >= SHORT_S - 1e-12
    loss = np.zeros(after.sum())
    for u in spec.units:
        m = u.motor
        current, motor_rate = tr[f"{u.name}.current_A"][after], m.gear_ratio * tr[f"{u.name}.omega_radps"][after]
        loss += m.resistance_ohm * current**2 + m.viscous_damping_Nms_per_rad * motor_rate**2
    u0, u1 = tr["u_mps"][after][0], tr["u_mps"][-1]
    dissipated = float(np.sum(0.5 * (loss[1:] + loss[:-1]) * np.diff(t[after])))
    assert dissipated == pytest.approx(0.5 * m_eff * (u0**2 - u1**2), rel=1e-4)
