"""Run a case on both engines, budget the differences, check the claims.

MuJoCo runs at the case's step ``h`` and at ``h/2`` and ``h/4`` (the error
budget, :mod:`agv_mj.compare.budget`); the analytic engine once at its step.
Variants (``[variants.<name>]``) run once on each engine, for the claims
across runs.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from agv_mj import engines
from agv_mj.compare.budget import Budget, pose_budget, signal_budgets
from agv_mj.compare.case import Case
from agv_mj.compare.claims import CheckResult, run_check
from agv_mj.compare.metrics import SignalResult, final_pose_errors, on_time_base, signal_errors
from agv_mj.formats.threads import threads
from agv_mj.formats.trace import Trace

REFINEMENTS = (1, 2, 4)  # MuJoCo runs at h / k


@dataclass(frozen=True, kw_only=True)
class Result:
    case: Case
    analytic: Trace
    mujoco: Trace
    refined: tuple[Trace, ...]  # MuJoCo at h/2, h/4
    budgets: tuple[Budget, ...]
    pose: tuple[Budget, Budget]
    bounds: tuple[SignalResult, ...]  # signals with fixed bounds besides the budget
    checks: tuple[CheckResult, ...]
    final_position_m: float
    final_yaw_rad: float
    seconds: dict
    variants: dict  # name -> (analytic trace, MuJoCo trace)

    @property
    def pose_ok(self) -> bool:
        return all(b.ok for b in self.pose)

    @property
    def ok(self) -> bool:
        return self.pose_ok and all(b.ok for b in self.budgets) and all(s.ok for s in self.bounds) and all(c.ok for c in self.checks)

    def to_dict(self) -> dict:
        """Every signal's budget and verdict, the claims, the timings: JSON-ready (as ``agv-mj compare --json``)."""
        from agv_mj.compare.report import to_dict

        return to_dict(self)

    def failures(self) -> list[str]:
        out = []
        for b in self.budgets + self.pose:
            if not b.converges:
                out.append(f"{b.name}: MuJoCo does not converge as its step is refined (order {b.order:.2g})")
            elif not b.ok:
                out.append(
                    f"{b.name}: max error {b.error:.4g} at t = {b.t_max_s:.3f} s; once MuJoCo's discretisation "
                    f"({b.disc:.3g}) is extrapolated away "
                    f"{b.limit:.4g} remains, above the documented difference {b.model_difference:g} (+ {b.floor:.2g})"
                )
        out += [
            f"{s.name}: max error {s.max_abs:.4g} at t = {s.t_max_s:.3f} s (RMS {s.rms:.4g}, normalised "
            f"{s.normalised:.3g}) exceeds {s.tolerance_text()}"
            for s in self.bounds
            if not s.ok
        ]
        out += [
            f"check '{c.claim}' on {c.engine}: {c.detail}; expected {'to hold' if c.expected else 'not to hold'}"
            for c in self.checks
            if not c.ok
        ]
        return out


def run_analytic(case: Case, schedule=None) -> Trace:
    return engines.simulate(
        case.vehicle,
        schedule or case.schedule,
        engine="analytic",
        analytic=case.analytic,
        duration_s=case.duration_s,
        output_dt_s=case.output_dt_s,
    )


def mujoco_step(case: Case) -> float:
    """The case's MuJoCo step (given, or the longest stable one)."""
    schedules = [case.schedule, *case.variant_schedules().values()]  # their brakes choose the step too
    return engines.step_s(case.vehicle, engine="mujoco", mujoco=case.mujoco, schedule=schedules)


def run_mujoco(case: Case, schedule=None, *, timestep_s: float | None = None) -> Trace:
    """The case's MuJoCo run; with ``timestep_s`` (and the slip time constant following it, 2 steps) refined."""
    opts = case.mujoco
    if timestep_s is not None:
        opts = replace(
            opts, timestep_s=timestep_s, tau_slip_s=None if opts.tau_slip_s is None else opts.tau_slip_s * timestep_s / mujoco_step(case)
        )
    return engines.simulate(
        case.vehicle, schedule or case.schedule, engine="mujoco", mujoco=opts, duration_s=case.duration_s, output_dt_s=case.output_dt_s
    )


def compare(case: Case) -> Result:
    """Run both engines (MuJoCo refined twice) and evaluate the case."""
    pool_size = threads()  # (AGV_MJ_THREADS checked before any run)
    t0 = time.perf_counter()
    a = run_analytic(case)
    t1 = time.perf_counter()
    h = mujoco_step(case)
    # MuJoCo's runs on threads (its loop releases the GIL), the longest first: h/4 beside h/2, h and the variants on two cores.
    with ThreadPoolExecutor(max_workers=pool_size) as pool:
        runs = {k: pool.submit(run_mujoco, case, timestep_s=h / k) for k in sorted(REFINEMENTS, reverse=True)}
        schedules = case.variant_schedules()
        var_runs = {name: pool.submit(run_mujoco, case, s) for name, s in schedules.items()}
        ms = [runs[k].result() for k in REFINEMENTS]
        t2 = time.perf_counter()
        variants = {name: (run_analytic(case, s), var_runs[name].result()) for name, s in schedules.items()}
    t3 = time.perf_counter()
    budgets = signal_budgets(case.signals, a, ms, case.schedule.jumps())
    pose = pose_budget(case.final_pose, a, ms)
    bounded = [s for s in case.signals if s.max_abs or s.rms or s.normalised]
    bounds = signal_errors(bounded, a, ms[0])
    checks = []
    for c in case.checks:
        for i, engine in enumerate(engines.NAMES):
            if c.engines in ("both", engine):
                traces = {"": (a, ms[0])[i], **{n: v[i] for n, v in variants.items()}}
                checks.append(run_check(c, traces, engine))
    dpos, dyaw = final_pose_errors(a, ms[0])
    return Result(
        case=case,
        analytic=a,
        mujoco=ms[0],
        refined=tuple(ms[1:]),
        budgets=budgets,
        pose=pose,
        bounds=bounds,
        checks=tuple(checks),
        final_position_m=dpos,
        final_yaw_rad=dyaw,
        seconds={"analytic": t1 - t0, "mujoco": t2 - t1, "variants": t3 - t2},
        variants=variants,
    )


def convergence_rows(result: Result, signals=("u_mps", "r_radps")) -> list[dict]:
    """Errors against the analytic trace at MuJoCo's steps h, h/2, h/4 (the runs of the budget)."""
    a = result.analytic
    t = a["time_s"]
    rows = []
    for m in (result.mujoco, *result.refined):
        row = {"timestep_s": m.meta["dt_s"], "tau_slip_s": m.meta["tau_slip_s"]}
        for s in signals:
            e = a[s] - on_time_base(t, m, s)
            row[f"{s}_rms"] = float(np.sqrt(np.mean(e**2)))
            row[f"{s}_max"] = float(np.max(np.abs(e)))
        row["final_position_m"] = final_pose_errors(a, m)[0]
        rows.append(row)
    return rows
