"""The circle at the friction limit (docs/limits.md, "The circle's closed form"): a vehicle steered about a centre at radius R,
each wheel's motor voltage set for its speed on that circle, ramped up and held. Below ``sqrt(mu g R)`` it settles on the
circle; above it the side slip grows without bound.

Frame: the run starts at the origin heading +X (ISO 8855), the circle's centre at ``(0, R)``: a left turn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.prepared import prepare


def critical_speed(mu: float, radius_m: float) -> float:
    """The point mass's closed form ``sqrt(mu g R)`` [m/s]: all of the friction centripetal."""
    return float(np.sqrt(mu * GRAVITY_MPS2 * radius_m))


def circle_inputs(vehicle, radius_m: float, speed_mps: float, ramp_s: float) -> Schedule:
    """Steering angles that put every wheel's heading along the circle about ``(0, R)`` (body frame) through its contact point,
    and voltages ramped over ``ramp_s`` to the no-load voltage for the wheel's speed on the circle at ``speed_mps`` (the back-EMF
    plus the resistance's share of the motor's viscous drag). Driving-steering and fixed driving units only."""
    vehicle = prepare(vehicle)
    a, spec = vehicle.arrays, vehicle.spec
    rate = speed_mps / radius_m  # the yaw rate on the circle
    steer, volt = {}, {}
    for i, u in enumerate(spec.units):
        delta = 0.0
        for _ in range(60 if u.steered else 1):  # the contact point moves with the steering (Type A offset d): a fixed point
            x = a.ax[i] + a.d[i] * (a.c1[i] * np.cos(delta) - a.c2[i] * np.sin(delta))
            y = a.ay[i] + a.d[i] * (a.c1[i] * np.sin(delta) + a.c2[i] * np.cos(delta))
            delta = np.arctan2(x, radius_m - y) if u.steered else 0.0
        if u.steered:
            steer[u.name] = Signal.constant(float(delta))
        if u.motor is not None:
            m = u.motor
            motor_rate = m.gear_ratio * rate * np.hypot(x, radius_m - y) / a.R[i]
            V = (
                m.back_emf_Vs_per_rad * motor_rate
                + m.resistance_ohm * m.viscous_damping_Nms_per_rad * motor_rate / m.torque_constant_Nm_per_A
            )
            volt[u.name] = Signal.ramp(float(V), end_s=ramp_s)
    return Schedule(steer_rad=steer, voltage_V=volt)


def circle_state(trace) -> dict[str, np.ndarray]:
    """Per sample: the speed ``U`` [m/s], the body's side slip ``beta = atan2(v, u)`` [rad] and the path radius ``U / r`` [m] (of a
    steady turn)."""
    u, v, r = trace["u_mps"], trace["v_mps"], trace["r_radps"]
    U = np.hypot(u, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        path = np.where(r != 0, U / r, np.inf)
    return dict(speed_mps=U, side_slip_rad=np.arctan2(v, u), path_radius_m=path)


MODEL = "limits/four_ds_circle.toml"  # under models/: the vehicle made for the closed form (neutral steer, voltage-driven)
RADIUS_M, RAMP_S, HOLD_S = 3.5, 20.0, 12.0


def threshold_figure(models: Path, path: Path) -> Path:
    """Side slip, speed and acceleration of the circle runs at 0.98, 1.0 and 1.02 of ``sqrt(mu g R)`` (analytic; MuJoCo dashed at
    0.98 and 1.02), with the thesis's linear tyre at 1.1 beside them: it holds any circle."""
    from dataclasses import replace

    from agv_mj import engines
    from agv_mj.compare.figure_kit import _panels, _save
    from agv_mj.vehicle.load import load_spec

    spec = load_spec(models / MODEL)
    mu = float(spec.units[0].tyre.mu)
    v_c = critical_speed(mu, RADIUS_M)
    linear = replace(spec, units=tuple(replace(u, tyre=None) for u in spec.units))

    def run(vehicle, fraction, engine="analytic"):
        sched = circle_inputs(vehicle, RADIUS_M, fraction * v_c, RAMP_S)
        return engines.simulate(vehicle, sched, engine=engine, duration_s=RAMP_S + HOLD_S, output_dt_s=0.05)

    fig, axes = _panels(f"{spec.name}: steered to a {RADIUS_M:g} m circle, speed ramped over {RAMP_S:g} s, mu = {mu:g}", 4)
    solid, dashed = dict(lw=1.6), dict(lw=1.0, ls="--")
    lines = [(f, "analytic", "analytic", c, solid) for f, c in ((0.98, "tab:blue"), (1.0, "tab:green"), (1.02, "tab:red"))]
    lines += [(f, "mujoco", "MuJoCo", c, dashed) for f, c in ((0.98, "tab:blue"), (1.02, "tab:red"))]
    for fraction, engine, shown, colour, style in lines:
        tr = run(spec, fraction, engine)
        s = circle_state(tr)
        t, style, label = tr["time_s"], dict(style, color=colour), f"{fraction:g} sqrt(mu g R), {shown}"
        axes[0].plot(t, s["side_slip_rad"], label=label, **style)
        axes[1].plot(t, s["speed_mps"] / v_c, label=label, **style)
        acc = np.hypot(np.gradient(tr["u_mps"], t) - tr["r_radps"] * tr["v_mps"], np.gradient(tr["v_mps"], t) + tr["r_radps"] * tr["u_mps"])
        axes[2].plot(t, acc / (mu * GRAVITY_MPS2), label=label, **style)
        axes[3].plot(tr["X_m"], tr["Y_m"], label=label, **style)
    lin = run(linear, 1.1)
    s = circle_state(lin)
    dotted = dict(color="k", lw=1.2, ls=":", label="1.1 sqrt(mu g R), linear tyre (thesis)")
    axes[0].plot(lin["time_s"], s["side_slip_rad"], **dotted)
    axes[1].plot(lin["time_s"], s["speed_mps"] / v_c, **dotted)
    axes[3].plot(lin["X_m"], lin["Y_m"], **dotted)
    axes[0].set_ylabel("side slip atan2(v, u) [rad]")
    axes[1].set_ylabel("speed / sqrt(mu g R)")
    axes[2].set_ylabel("|acceleration| / (mu g)")
    axes[2].set_ylim(0, 1.2)
    axes[3].set_aspect("equal")
    axes[3].set_xlabel("X [m]")
    axes[3].set_ylabel("Y [m]")
    for ax in axes:
        if not ax.get_xlabel():
            ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)
