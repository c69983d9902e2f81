"""Reports of a comparison: text for people, a dictionary for machines."""

from __future__ import annotations

import math


def _g(x: float, spec: str = ".3g") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def format_report(r) -> str:
    """The report of a :class:`agv_mj.compare.run.Result`: the budget table, final pose, fixed bounds, claims, verdict."""
    c = r.case
    lines = [
        f"case {c.name} ({c.path}): {c.spec.name}, {c.duration_s:g} s, analytic {c.analytic.method} dt "
        f"{r.analytic.meta.get('dt_s', 0):g} s, "
        f"MuJoCo {c.mujoco.base}/{c.mujoco.load} dt {r.mujoco.meta.get('dt_s', 0):g} s, refined to /2 and /4 for the budget "
        f"(wall {r.seconds['analytic']:.1f} s + {r.seconds['mujoco']:.1f} s)",
        "",
        "error budget: MuJoCo's discretisation error at its step (from runs at dt, dt/2, dt/4) and what remains once "
        "it is extrapolated away;",
        "a signal passes when what remains is within the documented modelling difference (+ the extrapolation's own uncertainty).",
        "",
        f"{'signal':<26} {'max |err|':>10} {'at t [s]':>8} {'RMS':>10} {'MuJoCo disc.':>12} {'order':>5} "
        f"{'remains':>10} {'documented':>10} ok",
    ]
    for b in r.budgets + r.pose:
        lines.append(
            f"{b.name:<26} {b.error:>10.3g} {b.t_max_s:>8.3f} {_g(b.rms):>10} {b.disc:>12.3g} {_g(b.order, '.2g'):>5} "
            f"{b.limit:>10.3g} {b.model_difference:>10.3g} {'yes' if b.ok else 'NO'}"
        )
    notes = [(b.name, b.note) for b in r.budgets + r.pose if b.note]
    if notes:
        lines += ["", "documented modelling differences:"] + [f"  {n}: {t}" for n, t in notes]
    if r.bounds:
        lines += ["", "fixed bounds:"] + [
            f"  {s.name}: max {s.max_abs:.4g}, RMS {s.rms:.4g}, err/range {s.normalised:.3g}  ({s.tolerance_text()}) "
            f"{'yes' if s.ok else 'NO'}"
            for s in r.bounds
        ]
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
    hdr = (
        f"{'MuJoCo dt [s]':>14} {'tau_slip [s]':>13} "
        + " ".join(f"{s + ' RMS':>14} {s + ' max':>14}" for s in signals)
        + f" {'final pos [m]':>14}"
    )
    out = [hdr]
    for r in rows:
        out.append(
            f"{r['timestep_s']:>14g} {r['tau_slip_s']:>13g} "
            + " ".join(f"{r[s + '_rms']:>14.4g} {r[s + '_max']:>14.4g}" for s in signals)
            + f" {r['final_position_m']:>14.4g}"
        )
    return "\n".join(out)


def _clean(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def to_dict(r) -> dict:
    """Every signal's budget and verdict, the claims, the timings: JSON-ready (``agv-mj compare --json``)."""
    c = r.case
    sig = lambda b: {  # noqa: E731
        "max_abs_error": b.error,
        "t_max_s": b.t_max_s,
        "rms_error": _clean(b.rms),
        "mujoco_discretisation": b.disc,
        "observed_order": _clean(b.order),
        "remaining_difference": b.limit,
        "documented_difference": b.model_difference,
        "floor": b.floor,
        "tolerance": b.allowed,
        "converges": b.converges,
        "ok": b.ok,
        "note": b.note,
    }
    return {
        "case": c.name,
        "file": str(c.path),
        "vehicle": c.spec.name,
        "duration_s": c.duration_s,
        "analytic": {"method": c.analytic.method, "dt_s": r.analytic.meta.get("dt_s")},
        "mujoco": {
            "base": c.mujoco.base,
            "load": c.mujoco.load,
            "dt_s": r.mujoco.meta.get("dt_s"),
            "tau_slip_s": r.mujoco.meta.get("tau_slip_s"),
        },
        "signals": {b.name: sig(b) for b in r.budgets},
        "final_pose": {b.name: sig(b) for b in r.pose},
        "bounds": {
            s.name: {"max_abs": s.max_abs, "rms": s.rms, "normalised": _clean(s.normalised), "ok": s.ok, "tolerance": s.tolerance_text()}
            for s in r.bounds
        },
        "claims": [
            {
                "claim": k.claim,
                "engine": k.engine,
                "holds": k.passed,
                "expected": k.expected,
                "ok": k.ok,
                "detail": k.detail,
                "reason": k.reason,
            }
            for k in r.checks
        ],
        "seconds": r.seconds,
        "ok": r.ok,
        "failures": r.failures(),
    }
