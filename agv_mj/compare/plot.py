"""A static figure of the key signals, analytic against MuJoCo (for reports and CI)."""

from __future__ import annotations

from pathlib import Path

from agv_mj.formats.files import atomic_write

STYLE = {"analytic": dict(color="tab:blue", lw=1.6, label="analytic"), "mujoco": dict(color="tab:orange", lw=1.0, ls="--", label="MuJoCo")}


def plot_comparison(result, path: str | Path) -> Path:
    """Write a PNG (or any suffix matplotlib knows) of ``result``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = result.case.spec
    units = [u.name for u in spec.units]
    panels = [("path", None), ("u_mps", "u [m/s]"), ("v_mps", "v [m/s]"), ("r_radps", "r [rad/s]")]
    if spec.dof == 4:  # the sprung mass's roll
        panels += [("roll_rad", "roll [rad]"), ("p_radps", "p [rad/s]")]
    panels += [(f"{u}.slip_rad", f"{u} slip [rad]") for u in units]
    panels += [(f"{u}.F_lat_N", f"{u} F_lat [N]") for u in units]
    panels += [(f"{u}.steer_rad", f"{u} angle [rad]") for u in units if spec.unit(u).kind != "driving"]
    ncol = 4
    nrow = -(-len(panels) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 2.6 * nrow), squeeze=False)
    for ax, (col, label) in zip(axes.flat, panels):
        for engine, tr in (("analytic", result.analytic), ("mujoco", result.mujoco)):
            if col == "path":
                ax.plot(tr["X_m"], tr["Y_m"], **STYLE[engine])
                ax.set_aspect("equal", adjustable="datalim")
                ax.set_xlabel("X [m]")
                ax.set_ylabel("Y [m]")
            else:
                ax.plot(tr["time_s"], tr[col], **STYLE[engine])
                ax.set_xlabel("t [s]")
                ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"{result.case.name}: {spec.name} — analytic vs MuJoCo ({'PASS' if result.ok else 'FAIL'})")
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=path.suffix[1:], dpi=90))
    plt.close(fig)
    return path


def plot_convergence(rows: list[dict], path: str | Path, signals=("u_mps", "r_radps")) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if "error" not in r]
    fig, ax = plt.subplots(figsize=(6, 4))
    dts = [r["timestep_s"] for r in ok]
    for s in signals:
        ax.loglog(dts, [r[f"{s}_rms"] for r in ok], "o-", label=f"RMS error {s}")
    ax.loglog(dts, [r["final_position_m"] for r in ok], "s--", label="final position error [m]")
    ax.set_xlabel("MuJoCo time step [s] (slip time constant = 2 steps)")
    ax.set_ylabel("analytic - MuJoCo")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=path.suffix[1:], dpi=90))
    plt.close(fig)
    return path
