"""Text reports of a comparison and of a convergence study."""

from __future__ import annotations


def format_report(r) -> str:
    """The report of a :class:`agv_mj.compare.run.Result`: signal table, final pose, claims, verdict."""
    c = r.case
    fp = c.final_pose
    lines = [
        f"case {c.name} ({c.path}): {c.spec.name}, {c.duration_s:g} s, analytic {c.analytic.method} dt {c.analytic.dt_s:g} s, "
        f"MuJoCo {c.mujoco.base}/{c.mujoco.load} dt {c.mujoco.timestep_s:g} s "
        f"(wall {r.seconds['analytic']:.1f} s + {r.seconds['mujoco']:.1f} s)",
        "",
        f"{'signal':<26} {'max |err|':>11} {'at t [s]':>9} {'RMS':>11} {'err/range':>10}  {'tolerance':<24} ok",
    ]
    for s in r.signals:
        lines.append(f"{s.name:<26} {s.max_abs:>11.4g} {s.t_max_s:>9.3f} {s.rms:>11.4g} {s.normalised:>10.3g}  {s.tolerance_text():<24} {'yes' if s.ok else 'NO'}")
    tol = ", ".join(f"{k} {v:g}" for k, v in (("position", fp.position_m), ("yaw", fp.yaw_rad)) if v is not None)
    lines.append(
        f"{'final pose':<26} position {r.final_position_m:.4g} m, yaw {r.final_yaw_rad:.4g} rad"
        + (f"  (tolerance {tol})" if tol else "")
        + ("" if r.pose_ok else "  NO")
    )
    if r.checks:
        lines += ["", "thesis claims:"]
        for k in r.checks:
            state = "holds" if k.passed else "does not hold"
            exp = "" if k.ok else f"  <-- expected it {'to hold' if k.expected else 'not to hold'}"
            lines.append(f"  [{k.engine:8s}] {state:14s} {k.claim}: {k.detail}{exp}")
            if not k.expected and k.reason:
                lines.append(f"             why: {k.reason}")
    lines += ["", "PASS" if r.ok else "FAIL: " + "; ".join(r.failures())]
    return "\n".join(lines)


def format_convergence(rows: list[dict], signals=("u_mps", "r_radps")) -> str:
    hdr = f"{'MuJoCo dt [s]':>14} {'tau_slip [s]':>13} " + " ".join(f"{s + ' RMS':>14} {s + ' max':>14}" for s in signals) + f" {'final pos [m]':>14}"
    out = [hdr]
    for r in rows:
        if "error" in r:
            out.append(f"{r['timestep_s']:>14g} {r['tau_slip_s']:>13g}  refused: {r['error']}")
            continue
        out.append(
            f"{r['timestep_s']:>14g} {r['tau_slip_s']:>13g} "
            + " ".join(f"{r[s + '_rms']:>14.4g} {r[s + '_max']:>14.4g}" for s in signals)
            + f" {r['final_position_m']:>14.4g}"
        )
    return "\n".join(out)
