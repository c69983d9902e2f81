"""Figures of the limits cases (``compare/limits_*.toml``, docs/limits.md): each case on both engines beside the same inputs on the
thesis's linear, rolling tyre (the vehicle without its ``tyre`` tables), so what the linear law misses is in one picture.

Drawn by ``agv-mj figures`` with the thesis's figures: the analytic engine in solid lines, MuJoCo dashed, the linear tyre dotted.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from agv_mj.compare.figure_kit import _panels, _save
from agv_mj.compare.limits_circle import threshold_figure
from agv_mj.formats.vehicle import GRAVITY_MPS2

LINEAR = dict(color="k", lw=1.2, ls=":")


def _analytic(case, spec):
    """``spec`` (the case's vehicle changed) under the case's inputs and options, on the analytic engine."""
    from agv_mj import engines
    from agv_mj.vehicle.prepared import prepare

    return engines.simulate(
        prepare(spec, case.model),
        case.schedule,
        engine="analytic",
        analytic=case.analytic,
        duration_s=case.duration_s,
        output_dt_s=case.output_dt_s,
    )


def linear_run(result):
    """The case's inputs on the vehicle with the thesis's linear tyre (every ``tyre`` table removed), on the analytic engine."""
    case = result.case
    return _analytic(case, replace(case.spec, units=tuple(replace(u, tyre=None) for u in case.spec.units)))


def _friction_use(ax, a, m, mu, names):
    """Each named wheel's ``|F| / (mu F_z)`` on both engines."""
    for n, colour in zip(names, ("tab:blue", "tab:orange")):
        use = np.hypot(a[f"{n}.F_lat_N"], a[f"{n}.F_long_N"]) / (mu * a[f"{n}.F_z_N"])
        usem = np.hypot(m[f"{n}.F_lat_N"], m[f"{n}.F_long_N"]) / (mu * m[f"{n}.F_z_N"])
        _both(ax, a["time_s"], use, usem, n, colour)
    ax.set_ylabel("friction use |F| / (mu F_z)")


def _both(ax, x, a, m, label, colour="tab:blue", xm=None):
    ax.plot(x, a, color=colour, lw=1.6, label=f"{label}, analytic")
    ax.plot(x if xm is None else xm, m, color=colour, lw=1.0, ls="--", label=f"{label}, MuJoCo")


def _finish(axes, xlabel="t [s]"):
    for ax in axes:
        if not ax.get_xlabel():
            ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)


def _mu(case) -> float:
    return float(case.spec.units[0].tyre.mu)


def estop_figure(result, path: Path) -> Path:
    """The e-stop: speed and travel, with the locked-wheel closed form ``v0^2 / (2 mu g)`` from the moment the wheels lock."""
    a, m, lin, mu = result.analytic, result.mujoco, linear_run(result), _mu(result.case)
    t = a["time_s"]
    w = (t >= 1.9) & (t <= 2.4)  # the stop
    fig, axes = _panels(f"{result.case.name}: 100 N m brakes at t = 2 s, mu = {mu:g} (linear tyre: unlimited grip)", 4)
    X0 = float(np.interp(2.0, t, a["X_m"]))
    rows = (
        ("u_mps", 0.0, "speed u [m/s]"),
        ("X_m", X0, "travel since t = 2 s [m]"),
        ("front_left.omega_radps", 0.0, "front-left wheel spin [rad/s]"),
        ("front_left.F_long_N", 0.0, "front-left ground force along the wheel [N]"),
    )
    for ax, (col, off, ylabel) in zip(axes, rows):
        _both(ax, t[w], a[col][w] - off, m[col][w] - off, "brush, slipping")
        ax.plot(t[w], lin[col][w] - off, label="linear tyre (thesis), rolling", **LINEAR)
        ax.set_ylabel(ylabel)
    # The closed form from the first sample at which every wheel is locked (|R omega| below 5 % of u: the brake holds it there).
    names = [u.name for u in result.case.spec.units]
    R = result.case.spec.units[0].radius_m
    locked = (
        np.all([np.abs(R * a[f"{n}.omega_radps"]) < 0.05 * np.abs(a["u_mps"]) for n in names], axis=0) & (t > 2.0) & (a["u_mps"] > 0.02)
    )
    k0 = int(np.flatnonzero(locked)[0])
    d = a["u_mps"][k0] ** 2 / (2 * mu * GRAVITY_MPS2)
    axes[1].axhline(a["X_m"][k0] - X0 + d, color="tab:red", lw=0.8, label=f"locked at {t[k0]:.2f} s, + v^2 / (2 mu g) = {d * 1000:.1f} mm")
    axes[3].axhline(-mu * float(a["front_left.F_z_N"][0]), color="tab:red", lw=0.8, label="-mu F_z")
    _finish(axes)
    return _save(fig, path)


def _path_panel(ax, a, m, lin, label):
    _both(ax, a["X_m"], a["Y_m"], m["Y_m"], label, xm=m["X_m"])
    ax.plot(lin["X_m"], lin["Y_m"], label="linear tyre (thesis)", **LINEAR)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")


def circle_figure(result, path: Path) -> Path:
    """The circle past the limit: path, path radius and centripetal acceleration against speed, the friction use."""
    a, m, lin, mu = result.analytic, result.mujoco, linear_run(result), _mu(result.case)
    fig, axes = _panels(f"{result.case.name}: steered to a 1.5 m circle, currents 5 -> 45 A, mu = {mu:g}", 4)
    _path_panel(axes[0], a, m, lin, "brush, slipping")

    def speed_acc(tr):
        V = np.hypot(tr["u_mps"], tr["v_mps"])
        return V, V * tr["r_radps"]

    (Va, aa), (Vm, am), (Vl, al) = speed_acc(a), speed_acc(m), speed_acc(lin)
    _both(axes[1], Va, aa, am, "brush, slipping", xm=Vm)
    axes[1].plot(Vl, al, label="linear tyre (thesis)", **LINEAR)
    axes[1].axhline(mu * GRAVITY_MPS2, color="tab:red", lw=0.8, label="mu g")
    axes[1].set_xlabel("speed V [m/s]")
    axes[1].set_ylabel("V r [m/s^2]")
    with np.errstate(divide="ignore", invalid="ignore"):
        _both(axes[2], Va, Va / a["r_radps"], Vm / m["r_radps"], "brush, slipping", xm=Vm)
        axes[2].plot(Vl, Vl / lin["r_radps"], label="linear tyre (thesis)", **LINEAR)
    axes[2].set_ylim(0, 6)
    axes[2].set_xlabel("speed V [m/s]")
    axes[2].set_ylabel("path radius V / r [m]")
    _friction_use(axes[3], a, m, mu, ("front_left", "rear_right"))
    _finish(axes)
    return _save(fig, path)


def lane_change_figure(result, path: Path) -> Path:
    """The low-mu lane change: path, yaw rate, the front-left wheel's side force and friction use."""
    a, m, lin, mu = result.analytic, result.mujoco, linear_run(result), _mu(result.case)
    t = a["time_s"]
    fig, axes = _panels(f"{result.case.name}: front pair steered 0.25 rad (2 s triangle) at 0.9 m/s, mu = {mu:g}", 4)
    _path_panel(axes[0], a, m, lin, "brush, slipping")
    _both(axes[1], t, a["r_radps"], m["r_radps"], "brush, slipping")
    axes[1].plot(t, lin["r_radps"], label="linear tyre (thesis)", **LINEAR)
    axes[1].set_ylabel("yaw rate r [rad/s]")
    _both(axes[2], t, a["front_left.F_lat_N"], m["front_left.F_lat_N"], "brush, slipping")
    axes[2].plot(t, lin["front_left.F_lat_N"], label="linear tyre (thesis)", **LINEAR)
    Fz = float(a["front_left.F_z_N"][0])
    for s in (1, -1):
        axes[2].axhline(s * mu * Fz, color="tab:red", lw=0.8, label="+-mu F_z" if s > 0 else None)
    axes[2].set_ylabel("front-left side force [N]")
    _friction_use(axes[3], a, m, mu, ("front_left", "rear_left"))
    _finish(axes)
    return _save(fig, path)


def split_mu_figure(result, path: Path) -> Path:
    """The split-mu brake: yaw, lateral drift, and the left and right wheels' braking forces, beside the dry floor's stop."""
    from agv_mj.formats.forces import Floor

    case = result.case
    a, m, lin = result.analytic, result.mujoco, linear_run(result)
    dry = _analytic(case, replace(case.spec, floor=Floor()))
    t = a["time_s"]
    w = (t >= 1.9) & (t <= 2.6)
    fig, axes = _panels(f"{case.name}: brakes at t = 2 s, left wheels on mu = 0.1, right on mu = 0.5", 4)
    for ax, col, ylabel in ((axes[0], "yaw_rad", "yaw [rad]"), (axes[1], "u_mps", "speed u [m/s]")):
        _both(ax, t[w], a[col][w], m[col][w], "split-mu")
        ax.plot(t[w], dry[col][w], color="tab:green", lw=1.2, label="dry floor (mu 0.5), analytic")
        ax.plot(t[w], lin[col][w], label="linear tyre (thesis): no friction, no split", **LINEAR)
        ax.set_ylabel(ylabel)
    for n, colour in (("front_left", "tab:blue"), ("front_right", "tab:orange")):
        _both(axes[2], t[w], a[f"{n}.F_long_N"][w], m[f"{n}.F_long_N"][w], n, colour)
    axes[2].set_ylabel("braking force along the wheel [N]")
    x0 = float(np.interp(2.0, t, a["X_m"]))
    ww = t >= 2.0
    _both(axes[3], a["X_m"][ww] - x0, a["Y_m"][ww] * 1000, m["Y_m"][ww] * 1000, "split-mu", xm=m["X_m"][ww] - x0)
    axes[3].set_xlabel("travel since the brakes [m]")
    axes[3].set_ylabel("Y [mm] (left +)")
    _finish(axes)
    return _save(fig, path)


def abs_figure(result, path: Path) -> Path:
    """The e-stop in a turn with anti-lock brakes, beside the same inputs with brakes that lock and on the linear tyre."""
    from agv_mj.formats.forces import Brake

    case = result.case
    a, m, lin = result.analytic, result.mujoco, linear_run(result)
    spec = replace(case.spec, units=tuple(replace(u, brake=Brake()) for u in case.spec.units))
    locked = _analytic(case, spec)
    t = a["time_s"]
    w = (t >= 1.9) & (t <= 2.5)
    fig, axes = _panels(f"{case.name}: steering right from 1.95 s, 100 N m brakes at 2 s, mu = {_mu(case):g}", 4)
    rows = (
        ("yaw_rad", "yaw [rad]"),
        ("front_left.omega_radps", "front-left wheel spin [rad/s]"),
        ("front_left.F_lat_N", "front-left side force [N]"),
    )
    for ax, (col, ylabel) in zip(axes[1:], rows):
        _both(ax, t[w], a[col][w], m[col][w], "anti-lock")
        ax.plot(t[w], locked[col][w], color="tab:red", lw=1.2, label="brakes that lock, analytic")
        ax.plot(t[w], lin[col][w], label="linear tyre (thesis)", **LINEAR)
        ax.set_ylabel(ylabel)
    x0, y0 = float(np.interp(1.9, t, a["X_m"])), float(np.interp(1.9, t, a["Y_m"]))
    ww = t >= 1.9
    _both(axes[0], a["X_m"][ww] - x0, (a["Y_m"][ww] - y0) * 1000, (m["Y_m"][ww] - y0) * 1000, "anti-lock", xm=m["X_m"][ww] - x0)
    axes[0].plot(locked["X_m"][ww] - x0, (locked["Y_m"][ww] - y0) * 1000, color="tab:red", lw=1.2, label="brakes that lock, analytic")
    axes[0].plot(lin["X_m"][ww] - x0, (lin["Y_m"][ww] - y0) * 1000, label="linear tyre (thesis)", **LINEAR)
    axes[0].set_xlabel("X since t = 1.9 s [m]")
    axes[0].set_ylabel("Y [mm] (left +)")
    _finish(axes)
    return _save(fig, path)


def write_limits(out: Path, case_result, cases: Path) -> list[Path]:
    """The limits figures into ``out``."""
    return [
        abs_figure(case_result(cases / "limits_estop_abs.toml"), out / "limits_estop_abs.png"),
        split_mu_figure(case_result(cases / "limits_split_mu.toml"), out / "limits_split_mu.png"),
        estop_figure(case_result(cases / "limits_estop.toml"), out / "limits_estop.png"),
        circle_figure(case_result(cases / "limits_circle.toml"), out / "limits_circle.png"),
        lane_change_figure(case_result(cases / "limits_lane_change.toml"), out / "limits_lane_change.png"),
        threshold_figure(cases.parent / "models", out / "limits_circle_threshold.png"),
    ]
