"""Run a case on both engines, put them on one time base, measure the differences, check the claims."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from agv_mj.analytic import run as analytic_run
from agv_mj.compare.case import Case
from agv_mj.compare.claims import CheckResult, run_check
from agv_mj.compare.metrics import SignalResult, final_pose_errors, on_time_base, signal_errors
from agv_mj.formats.trace import Trace
from agv_mj.mujoco import simulator as mujoco_run


@dataclass(frozen=True)
class Result:
    case: Case
    analytic: Trace
    mujoco: Trace
    signals: tuple[SignalResult, ...]
    checks: tuple[CheckResult, ...]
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
            fp = self.case.final_pose
            out.append(f"final pose: position error {self.final_position_m:.4g} m, yaw error {self.final_yaw_rad:.4g} rad exceed position {fp.position_m}, yaw {fp.yaw_rad}")
        out += [f"check '{c.claim}' on {c.engine}: {c.detail}; expected {'to hold' if c.expected else 'not to hold'}" for c in self.checks if not c.ok]
        return out


def run_analytic(case: Case) -> Trace:
    return analytic_run.simulate(case.spec, case.schedule, duration_s=case.duration_s, options=case.analytic, model_options=case.model_options, output_dt_s=case.output_dt_s)


def run_mujoco(case: Case, *, timestep_s: float | None = None, tau_slip_s: float | None = None) -> Trace:
    """The case's MuJoCo run (its step, and with it the slip time constant, may be overridden)."""
    opts = case.mujoco
    if timestep_s is not None:
        opts = replace(opts, timestep_s=timestep_s, tau_slip_s=tau_slip_s)
    return mujoco_run.simulate(case.spec, case.schedule, duration_s=case.duration_s, options=opts, model_options=case.model_options, output_dt_s=case.output_dt_s)


def run_engines(case: Case) -> tuple[Trace, Trace, dict]:
    """Both traces of ``case`` and the wall time of each."""
    t0 = time.perf_counter()
    a = run_analytic(case)
    t1 = time.perf_counter()
    m = run_mujoco(case)
    t2 = time.perf_counter()
    return a, m, {"analytic": t1 - t0, "mujoco": t2 - t1}


def compare(case: Case) -> Result:
    """Run both engines and evaluate the case."""
    a, m, secs = run_engines(case)
    sig = signal_errors(case.signals, a, m)
    checks = []
    for c in case.checks:
        for engine, tr in (("analytic", a), ("mujoco", m)):
            if c.engines in ("both", engine):
                checks.append(run_check(c, tr, engine))
    dpos, dyaw = final_pose_errors(a, m)
    fp = case.final_pose
    pose_ok = (fp.position_m is None or dpos <= fp.position_m) and (fp.yaw_rad is None or dyaw <= fp.yaw_rad)
    return Result(case, a, m, sig, tuple(checks), dpos, dyaw, pose_ok, secs)


def convergence(case: Case, timesteps=(2e-3, 1e-3, 5e-4, 2.5e-4), signals=("u_mps", "r_radps")) -> list[dict]:
    """Errors as MuJoCo's time step (and with it the slip time constant, 2 steps) shrinks.

    The analytic trace is computed once at the case's step. Returns rows of
    ``{"timestep_s", "tau_slip_s", <signal>_rms, <signal>_max, "final_position_m"}``.
    """
    from agv_mj.errors import EngineError

    a = run_analytic(case)
    rows = []
    for dt in timesteps:
        try:
            m = run_mujoco(case, timestep_s=dt, tau_slip_s=2 * dt)
        except EngineError as e:  # a step beyond the stability limit is reported, not fatal
            rows.append({"timestep_s": dt, "tau_slip_s": 2 * dt, "error": str(e)})
            continue
        row = {"timestep_s": dt, "tau_slip_s": 2 * dt}
        t = a["time_s"]
        for s in signals:
            e = a[s] - on_time_base(t, m, s)
            row[f"{s}_rms"] = float(np.sqrt(np.mean(e**2)))
            row[f"{s}_max"] = float(np.max(np.abs(e)))
        row["final_position_m"] = final_pose_errors(a, m)[0]
        rows.append(row)
    return rows
