"""Figures of the thesis's ch. 5 results from the shipped cases, both engines (``agv-mj figures``).

One figure per result figure of the thesis (Figs. 5.3-5.9 for CONCIC-3,
5.11-5.15 for CONCIC-2), drawn from ``compare/concic3_4A.toml``,
``compare/concic3_currents.toml`` (its currents overlaid, as the thesis
overlays them) and ``compare/concic2_thesis.toml``: the analytic engine in
solid lines, MuJoCo dashed. Plus the low-speed law's bias against speed
(``docs/model.md``). Written to ``docs/figures/`` by
``agv-mj figures --out docs/figures``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agv_mj.compare.figure_kit import _panels, _save
from agv_mj.compare.limits_figures import write_limits

CASES = Path(__file__).resolve().parent.parent.parent / "compare"
CURRENT_RUNS = (("i1p5", "1.5 A"), ("i1p75", "1.75 A"), ("i2p5", "2.5 A"), ("", "4 A"))
COLOURS = ("tab:purple", "tab:green", "tab:orange", "tab:blue")


def _engines(ax, t, a, m, label="", colour="tab:blue"):
    ax.plot(t, a, color=colour, lw=1.6, label=f"{label} analytic".strip())
    ax.plot(t, m, color=colour, lw=1.0, ls="--", label=f"{label} MuJoCo".strip())


def _unit_panels(result, column, ylabel, title, path, units=("rear", "front", "left_caster", "right_caster"), window=None):
    fig, axes = _panels(title, len(units))
    a, m = result.analytic, result.mujoco
    t = a["time_s"]
    for ax, u in zip(axes, units):
        _engines(ax, t, a[f"{u}.{column}"], m[f"{u}.{column}"])
        ax.set_title(u, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        if window:
            ax.set_ylim(*window(a[f"{u}.{column}"][t > 0.6]))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, path)


def _zoom(y):
    """Axis limits around the steady part (the steering step's spike runs off the top)."""
    lo, hi = float(np.min(y)), float(np.max(y))
    pad = 0.15 * max(hi - lo, 1e-12)
    return lo - pad, hi + pad


def _current_panels(result, columns, ylabels, title, path, ncol=2, transform=None, window=(1.0, None)):
    fig, axes = _panels(title, len(columns), ncol)
    for ax, col, ylabel in zip(axes, columns, ylabels):
        for (variant, label), colour in zip(CURRENT_RUNS, COLOURS):
            a, m = (result.analytic, result.mujoco) if not variant else result.variants[variant]
            t = a["time_s"]
            ya, ym = (transform(a, col), transform(m, col)) if transform else (a[col], m[col])
            _engines(ax, t, ya, ym, label, colour)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(col, fontsize=9)
        if window and col.endswith(("slip_rad", "F_lat_N")):
            t = result.analytic["time_s"]
            keep = t > window[0] + 0.2
            ys = [(result.analytic if not v else result.variants[v][0])[col][keep] for v, _ in CURRENT_RUNS]
            ax.set_ylim(*_zoom(np.concatenate(ys)))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    for ax in axes[len(columns) :]:
        ax.set_visible(False)
    return _save(fig, path)


def _inertial(tr, col):
    th, u, v = tr["yaw_rad"], tr["u_mps"], tr["v_mps"]
    return u * np.cos(th) - v * np.sin(th) if col == "Xdot" else u * np.sin(th) + v * np.cos(th)


def concic3_figures(out: Path, c4, cur) -> list[Path]:
    units = ("rear", "front", "left_caster", "right_caster")
    files = [
        _unit_panels(
            c4,
            "slip_rad",
            "slip [rad]",
            "CONCIC-3, 4 A (thesis Fig. 5.3): slip angles; the steering step at 0.5 s runs off the scale",
            out / "fig5_3_concic3_slip.png",
            units,
            _zoom,
        ),
        _unit_panels(
            c4,
            "F_lat_N",
            "F_lat [N]",
            "CONCIC-3, 4 A (thesis Fig. 5.4): lateral forces",
            out / "fig5_4_concic3_lateral_force.png",
            units,
            _zoom,
        ),
        _current_panels(
            cur,
            [f"{u}.slip_rad" for u in units],
            ["slip [rad]"] * 4,
            "CONCIC-3 across currents (thesis Fig. 5.5): slip angles",
            out / "fig5_5_concic3_slip_currents.png",
        ),
        _current_panels(
            cur,
            [f"{u}.F_lat_N" for u in units],
            ["F_lat [N]"] * 4,
            "CONCIC-3 across currents (thesis Fig. 5.6): lateral forces",
            out / "fig5_6_concic3_lateral_force_currents.png",
        ),
        _current_panels(
            cur,
            ["u_mps", "v_mps", "r_radps"],
            ["u [m/s]", "v [m/s]", "r [rad/s]"],
            "CONCIC-3 across currents (thesis Fig. 5.7): body velocities",
            out / "fig5_7_concic3_velocities_currents.png",
            ncol=3,
        ),
        _current_panels(
            cur,
            ["Xdot", "Ydot"],
            ["dX/dt [m/s]", "dY/dt [m/s]"],
            "CONCIC-3 across currents (thesis Fig. 5.8): velocities in the ground frame",
            out / "fig5_8_concic3_ground_velocities_currents.png",
            transform=_inertial,
        ),
    ]
    fig, (ax,) = _panels("CONCIC-3 across currents (thesis Fig. 5.9): trajectories", 1, 1)
    for (variant, label), colour in zip(CURRENT_RUNS, COLOURS):
        a, m = (cur.analytic, cur.mujoco) if not variant else cur.variants[variant]
        ax.plot(a["X_m"], a["Y_m"], color=colour, lw=1.6, label=f"{label} analytic")
        ax.plot(m["X_m"], m["Y_m"], color=colour, lw=1.0, ls="--", label=f"{label} MuJoCo")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    files.append(_save(fig, out / "fig5_9_concic3_trajectories.png"))
    return files


def concic2_figures(out: Path, c2) -> list[Path]:
    a, m = c2.analytic, c2.mujoco
    t = a["time_s"]
    files = []
    fig, axes = _panels("CONCIC-2, I1 = 1.6 A, I2 = 1.36 A (thesis Figs. 5.11, 5.12): accelerations and velocities", 4)
    for ax, (col, rate, label) in zip(
        axes,
        (
            ("u_mps", True, "du/dt [m/s^2]"),
            ("r_radps", True, "dr/dt [rad/s^2]"),
            ("u_mps", False, "u [m/s]"),
            ("r_radps", False, "r [rad/s]"),
        ),
    ):
        ya, ym = (np.gradient(a[col], t), np.gradient(m[col], t)) if rate else (a[col], m[col])
        _engines(ax, t, ya, ym)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    files.append(_save(fig, out / "fig5_11_5_12_concic2_motion.png"))
    fig, axes = _panels("CONCIC-2 (thesis Figs. 5.13, 5.14): trajectory, driving-wheel slip, caster angles", 4)
    axes[0].plot(a["X_m"], a["Y_m"], color="tab:blue", lw=1.6, label="analytic")
    axes[0].plot(m["X_m"], m["Y_m"], color="tab:blue", lw=1.0, ls="--", label="MuJoCo")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("X [m]")
    axes[0].set_ylabel("Y [m]")
    axes[0].legend(fontsize=8)
    for ax, col in zip(axes[1:], ("left.slip_rad", "rear_caster.steer_rad", "front_caster.steer_rad")):
        _engines(ax, t, a[col], m[col])
        ax.set_title(col, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("[rad]")
    for ax in axes:
        ax.grid(alpha=0.3)
    files.append(_save(fig, out / "fig5_13_5_14_concic2_angles.png"))
    fig, axes = _panels("CONCIC-2 (thesis Fig. 5.15): caster side forces", 2)
    for ax, col in zip(axes, ("rear_caster.F_lat_N", "front_caster.F_lat_N")):
        _engines(ax, t, a[col], m[col])
        ax.set_title(col, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("F_lat [N]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    files.append(_save(fig, out / "fig5_15_concic2_caster_force.png"))
    return files


def regularisation_bias(path: Path) -> Path:
    """Relative bias of the regularised sign and slip-angle laws against the thesis's, over speed."""
    from agv_mj.vehicle import wheel_law

    v = np.geomspace(5e-4, 2.0, 600)
    fig, (ax,) = _panels("Low-speed laws against the thesis's: compact is exact from v_eps on (0 bias, off the scale), smooth is not", 1, 1)
    fig.set_size_inches(9.0, 4.6)
    small = 1e-6  # a small side velocity ratio: the effective share of the cornering stiffness
    for law, eps, colour in (("compact", 0.05, "tab:blue"), ("compact", 0.01, "tab:green"), ("smooth", 0.05, "tab:red")):
        sign_bias = 1.0 - wheel_law.sat(v, eps, law)  # rolling resistance, Coulomb side friction
        alpha_bias = 1.0 - wheel_law.slip_angle(v, small * v, eps, law) / np.arctan(small)
        label = f"{law}, v_eps = {eps:g} m/s"
        ax.loglog(
            v, np.where(sign_bias > 0, sign_bias, np.nan), color=colour, lw=1.6, label=f"{label}: rolling resistance, Coulomb (1 - sat)"
        )
        ax.loglog(
            v,
            np.where(np.abs(alpha_bias) > 1e-15, np.abs(alpha_bias), np.nan),
            color=colour,
            lw=1.0,
            ls="--",
            label=f"{label}: cornering (1 - alpha / alpha_thesis)",
        )
    for x, name in ((0.0215, "CONCIC-3 1.5 A"), (0.0593, "2.5 A"), (0.116, "4 A"), (1.55, "CONCIC-2 at 10 s")):
        ax.axvline(x, color="grey", lw=0.8, ls=":")
        ax.text(x * 1.05, 1.5e-6, name, rotation=90, fontsize=7, va="bottom", ha="left")
    ax.set_ylim(1e-6, 2.0)
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("relative bias (log)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def steady_roll_rad(spec, a_y):
    """Quasi-static roll of the sprung mass under lateral acceleration ``a_y`` (eq. 3.14 with p, p', v' = 0; ISO 8855 signs):
    ``phi = m_s h_s a_y / (C_phi - m_s g h_s)`` with ``a_y = u r``: the body leans out of the turn."""
    from agv_mj.formats.vehicle import GRAVITY_MPS2

    b = spec.body
    return (
        b.sprung_mass_kg
        * b.sprung_cg_above_roll_axis_m
        * a_y
        / (b.roll_stiffness_Nm_per_rad - b.sprung_mass_kg * GRAVITY_MPS2 * b.sprung_cg_above_roll_axis_m)
    )


def roll_figure(result, path: Path) -> Path:
    """The 4-DOF roll case: roll angle against the quasi-static closed form, roll rate, the lateral acceleration that drives it."""
    fig, axes = _panels(f"{result.case.name}: sprung-mass roll (4 DOF), analytic vs MuJoCo", 4)
    a, m = result.analytic, result.mujoco
    t = a["time_s"]
    a_y = a["u_mps"] * a["r_radps"]  # steady turning: v' ~ 0
    _engines(axes[0], t, a["roll_rad"], m["roll_rad"], colour="tab:blue")
    axes[0].plot(t, steady_roll_rad(result.case.spec, a_y), color="k", lw=0.8, ls=":", label="quasi-static closed form")
    axes[0].set_ylabel("roll [rad]")
    _engines(axes[1], t, a["p_radps"], m["p_radps"], colour="tab:green")
    axes[1].set_ylabel("roll rate p [rad/s]")
    _engines(axes[2], t, a_y, m["u_mps"] * m["r_radps"], colour="tab:red")
    axes[2].set_ylabel("u r [m/s^2]")
    _engines(axes[3], t, a["r_radps"], m["r_radps"], colour="tab:purple")
    axes[3].set_ylabel("r [rad/s]")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, path)


def type_b_figure(result, path: Path) -> Path:
    """The Type B case: both engines with the exact column, beside the analytic engine's planar reading of the same vehicle."""
    from dataclasses import replace

    from agv_mj import engines
    from agv_mj.vehicle.prepared import prepare

    case = result.case
    planar_vehicle = prepare(case.spec, replace(case.model, type_b="planar"))
    planar = engines.simulate(
        planar_vehicle, case.schedule, engine="analytic", analytic=case.analytic, duration_s=case.duration_s, output_dt_s=case.output_dt_s
    )
    fig, axes = _panels(f"{case.name}: |difference| from the analytic engine's exact Type B reading", 4)
    a, (half, quarter) = result.analytic, result.refined
    t = a["time_s"]
    for ax, col, ylabel in (
        (axes[0], "r_radps", "yaw rate r [rad/s]"),
        (axes[1], "v_mps", "lateral speed v [m/s]"),
        (axes[2], "front_left.slip_rad", "front-left slip angle [rad]"),
        (axes[3], "yaw_rad", "yaw [rad]"),
    ):
        floor = 1e-9 * float(np.max(np.abs(a[col])))  # keep the log scale readable where a difference is 0
        m0 = 2.0 * quarter[col] - half[col]  # MuJoCo's first-order discretisation extrapolated away (h/2, h/4)
        ax.semilogy(t, np.maximum(np.abs(m0 - a[col]), floor), color="tab:blue", lw=1.2, label="MuJoCo, exact column (step -> 0)")
        ax.semilogy(
            t, np.maximum(np.abs(planar[col] - a[col]), floor), color="k", lw=1.2, ls=":", label="analytic, thesis's planar reading"
        )
        ax.set_ylabel(f"|diff| {ylabel}")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, path)


def write_all(out: str | Path) -> list[Path]:
    """Every figure into ``out`` (created)."""
    from agv_mj.compare.docs import case_result

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    c4 = case_result(CASES / "concic3_4A.toml")
    cur = case_result(CASES / "concic3_currents.toml")
    c2 = case_result(CASES / "concic2_thesis.toml")
    roll = case_result(CASES / "six_wheel_roll.toml")
    type_b = case_result(CASES / "four_ds_type_b.toml")
    return [
        *concic3_figures(out, c4, cur),
        *concic2_figures(out, c2),
        regularisation_bias(out / "regularisation_bias.png"),
        roll_figure(roll, out / "six_wheel_roll.png"),
        type_b_figure(type_b, out / "four_ds_type_b.png"),
        *write_limits(out, case_result, CASES),
    ]
