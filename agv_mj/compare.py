"""Run a case on both engines, put them on one time base, measure the differences.

Per compared signal: max |analytic - mujoco| with its time, RMS, and the max
error normalised by the range of the analytic signal. Final pose: distance
between the final positions and the final yaw difference. Checks: the
thesis's qualitative claims (``agv_mj.case``) on each trace.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from agv_mj import analytic, mujoco_engine
from agv_mj.case import Case
from agv_mj.mujoco_model import BuildOptions
from agv_mj.trace import Trace


@dataclass(frozen=True)
class SignalResult:
    name: str
    max_abs: float
    t_max_s: float
    rms: float
    normalised: float
    tol_max_abs: float | None
    tol_normalised: float | None
    tol_rms: float | None = None
    note: str = ""

    @property
    def ok(self) -> bool:
        return (
            (self.tol_max_abs is None or self.max_abs <= self.tol_max_abs)
            and (self.tol_normalised is None or self.normalised <= self.tol_normalised)
            and (self.tol_rms is None or self.rms <= self.tol_rms)
        )

    def tolerance_text(self) -> str:
        parts = [
            f"abs {self.tol_max_abs:g}" if self.tol_max_abs is not None else "",
            f"norm {self.tol_normalised:g}" if self.tol_normalised is not None else "",
            f"rms {self.tol_rms:g}" if self.tol_rms is not None else "",
        ]
        return ", ".join(p for p in parts if p)


@dataclass(frozen=True)
class CheckResult:
    claim: str
    engine: str
    value: float
    passed: bool
    expected: bool
    detail: str
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.passed == self.expected


@dataclass(frozen=True)
class Result:
    case: Case
    analytic: Trace
    mujoco: Trace
    signals: tuple
    checks: tuple
    final_position_m: float
    final_yaw_rad: float
    pose_ok: bool
    seconds: dict

    @property
    def ok(self) -> bool:
        return self.pose_ok and all(s.ok for s in self.signals) and all(c.ok for c in self.checks)

    def failures(self) -> list[str]:
        out = [
            f"{s.name}: max error {s.max_abs:.4g} at t = {s.t_max_s:.3f} s (RMS {s.rms:.4g}, normalised {s.normalised:.3g}) exceeds {s.tolerance_text()}"
            for s in self.signals
            if not s.ok
        ]
        if not self.pose_ok:
            out.append(f"final pose: position error {self.final_position_m:.4g} m, yaw error {self.final_yaw_rad:.4g} rad exceed {self.case.final_pose}")
        out += [f"check '{c.claim}' on {c.engine}: {c.detail}; expected {'to hold' if c.expected else 'not to hold'}" for c in self.checks if not c.ok]
        return out


def run_engines(case: Case, *, mujoco_timestep_s: float | None = None, tau_slip_s: float | None = None) -> tuple[Trace, Trace, dict]:
    """Both traces of ``case`` (MuJoCo options may be overridden for a convergence study)."""
    t0 = time.perf_counter()
    a = analytic.simulate(
        case.spec, case.schedule, duration_s=case.duration_s, dt_s=case.analytic["dt_s"], method=case.analytic["method"], output_dt_s=case.output_dt_s
    )
    t1 = time.perf_counter()
    mj = case.mujoco
    build = BuildOptions(base=mj["base"], timestep_s=mujoco_timestep_s or mj["timestep_s"])
    law = mujoco_engine.LawOptions(load=mj["load"], tau_slip_s=tau_slip_s or mj.get("tau_slip_s"))
    m = mujoco_engine.simulate(case.spec, case.schedule, duration_s=case.duration_s, build=build, law=law, output_dt_s=case.output_dt_s)
    t2 = time.perf_counter()
    return a, m, {"analytic": t1 - t0, "mujoco": t2 - t1}


def _on(t_ref, tr: Trace, col: str) -> np.ndarray:
    """Column of ``tr`` on the time base ``t_ref``."""
    return np.interp(t_ref, tr["time_s"], tr[col])


def signal_errors(case: Case, a: Trace, m: Trace) -> tuple:
    t = a["time_s"]
    out = []
    for s in case.signals:
        ya, ym = a[s["name"]], _on(t, m, s["name"])
        err = np.abs(ya - ym)
        k = int(np.argmax(err))
        rng = float(np.ptp(ya))
        out.append(
            SignalResult(
                name=s["name"],
                max_abs=float(err[k]),
                t_max_s=float(t[k]),
                rms=float(np.sqrt(np.mean(err**2))),
                normalised=float(err[k] / rng) if rng > 0 else float("inf") if err[k] > 0 else 0.0,
                tol_max_abs=s.get("max_abs"),
                tol_normalised=s.get("normalised"),
                tol_rms=s.get("rms"),
                note=s.get("note", ""),
            )
        )
    return tuple(out)


def _window(tr: Trace, c: dict) -> np.ndarray:
    t = tr["time_s"]
    t1 = c.get("t_end_s") or t[-1]
    return (t >= c["t_start_s"] - 1e-12) & (t <= t1 + 1e-12)


def run_check(c: dict, tr: Trace, engine: str) -> CheckResult:
    """Apply one qualitative check (kinds in :data:`agv_mj.case.CHECK_KINDS`)."""
    w = _window(tr, c)
    ys = [np.abs(tr[s][w]) for s in c["signals"]]
    kind, tol = c["kind"], c["tol"]
    if kind == "near_zero":
        value = max(float(y.max()) for y in ys)
        passed, detail = value <= tol, f"max |.| = {value:.4g} (tol {tol:g})"
    elif kind == "settles":
        # The last 10 % of the window varies by less than tol.
        n = max(2, len(ys[0]) // 10)
        value = max(float(np.ptp(tr[s][w][-n:])) for s in c["signals"])
        passed, detail = value <= tol, f"variation over the last {n} samples {value:.4g} (tol {tol:g})"
    elif kind == "decays":
        # Late mean below tol x early peak.
        n = max(2, len(ys[0]) // 10)
        value = max(float(y[-n:].mean() / max(y.max(), 1e-300)) for y in ys)
        passed, detail = value <= tol, f"late mean / peak = {value:.3g} (tol {tol:g})"
    elif kind == "grows":
        # Rises through the window: the end exceeds the start by the factor tol.
        value = min(float(y[-1] / max(y[0], 1e-300)) for y in ys)
        passed, detail = value >= max(tol, 1.0), f"end / start = {value:.3g} (needs >= {max(tol, 1.0):g})"
    else:  # larger: every one of the first group exceeds every other, by peak |.|
        value = float(ys[0].max() - max(y.max() for y in ys[1:]))
        passed, detail = value > tol, f"peak |{c['signals'][0]}| - largest other peak = {value:.4g}"
    return CheckResult(c["claim"], engine, value, bool(passed), c["holds"] == "yes", detail, c.get("reason", ""))


def compare(case: Case) -> Result:
    """Run both engines and evaluate the case."""
    a, m, secs = run_engines(case)
    sig = signal_errors(case, a, m)
    checks = []
    for c in case.checks:
        for engine, tr in (("analytic", a), ("mujoco", m)):
            if c["engines"] in ("both", engine):
                checks.append(run_check(c, tr, engine))
    dpos = float(np.hypot(a["X_m"][-1] - m["X_m"][-1], a["Y_m"][-1] - m["Y_m"][-1]))
    dyaw = float(abs(a["yaw_rad"][-1] - m["yaw_rad"][-1]))
    fp = case.final_pose
    pose_ok = (fp.get("position_m") is None or dpos <= fp["position_m"]) and (fp.get("yaw_rad") is None or dyaw <= fp["yaw_rad"])
    return Result(case, a, m, sig, tuple(checks), dpos, dyaw, pose_ok, secs)


def format_report(r: Result) -> str:
    c = r.case
    lines = [
        f"case {c.name} ({c.path}): {c.spec.name}, {c.duration_s:g} s, analytic {c.analytic['method']} dt {c.analytic['dt_s']:g} s, "
        f"MuJoCo {c.mujoco['base']}/{c.mujoco['load']} dt {c.mujoco['timestep_s']:g} s "
        f"(wall {r.seconds['analytic']:.1f} s + {r.seconds['mujoco']:.1f} s)",
        "",
        f"{'signal':<26} {'max |err|':>11} {'at t [s]':>9} {'RMS':>11} {'err/range':>10}  {'tolerance':<24} ok",
    ]
    for s in r.signals:
        lines.append(f"{s.name:<26} {s.max_abs:>11.4g} {s.t_max_s:>9.3f} {s.rms:>11.4g} {s.normalised:>10.3g}  {s.tolerance_text():<24} {'yes' if s.ok else 'NO'}")
    lines.append(
        f"{'final pose':<26} position {r.final_position_m:.4g} m, yaw {r.final_yaw_rad:.4g} rad"
        + (f"  (tolerance {c.final_pose})" if c.final_pose else "")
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


def convergence(case: Case, timesteps=(2e-3, 1e-3, 5e-4, 2.5e-4), signals=("u_mps", "r_radps")) -> list[dict]:
    """Errors as MuJoCo's time step (and with it the slip time constant, 2 steps) shrinks.

    The analytic trace is computed once at the case's step. Returns rows of
    ``{"timestep_s", "tau_slip_s", <signal>_rms, <signal>_max, "final_position_m"}``.
    """
    a = analytic.simulate(case.spec, case.schedule, duration_s=case.duration_s, dt_s=case.analytic["dt_s"], method=case.analytic["method"], output_dt_s=case.output_dt_s)
    rows = []
    for dt in timesteps:
        mj = case.mujoco
        build = BuildOptions(base=mj["base"], timestep_s=dt)
        law = mujoco_engine.LawOptions(load=mj["load"], tau_slip_s=2 * dt)
        try:
            m = mujoco_engine.simulate(case.spec, case.schedule, duration_s=case.duration_s, build=build, law=law, output_dt_s=case.output_dt_s)
        except Exception as e:  # a step beyond the stability limit is reported, not fatal
            rows.append({"timestep_s": dt, "tau_slip_s": 2 * dt, "error": str(e)})
            continue
        row = {"timestep_s": dt, "tau_slip_s": 2 * dt}
        t = a["time_s"]
        for s in signals:
            e = a[s] - _on(t, m, s)
            row[f"{s}_rms"] = float(np.sqrt(np.mean(e**2)))
            row[f"{s}_max"] = float(np.max(np.abs(e)))
        row["final_position_m"] = float(np.hypot(a["X_m"][-1] - m["X_m"][-1], a["Y_m"][-1] - m["Y_m"][-1]))
        rows.append(row)
    return rows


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


__all__ = ["Result", "compare", "convergence", "format_convergence", "format_report"]
