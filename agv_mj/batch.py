"""Batch runs: many variants of a vehicle and its inputs, on both engines.

* MuJoCo: :func:`mujoco_batch` compiles one model per variant (the native
  wheel law is per model) and steps them all with ``mujoco.rollout`` on
  several threads, one output interval at a time; each sample is expanded to
  the full trace schema.
* analytic: :func:`analytic_batch` integrates variants that share one vehicle
  in a single batched RK4 run (different inputs per variant); variants with
  different parameters run one after another.

A sweep file (``agv-mj sweep``) names a vehicle, a duration and a grid::

    [sweep]
    model = "../models/concic3.toml"
    duration_s = 3.0
    [grid]
    "inputs.current_A.front.after" = [2.0, 4.0]
    "units.front.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]

Every combination is one variant; a key is a path into the vehicle file, with
``units.<name>`` selecting the unit of that name.
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agv_mj.errors import EngineError, Problem, SpecError
from agv_mj.inputs import Schedule
from agv_mj.spec import VehicleSpec, parse_spec, read_toml
from agv_mj.trace import Trace


def mujoco_batch(specs, schedules, duration_s: float, *, threads: int = 2, build=None, law=None, output_dt_s: float = 0.01, progress=None) -> list[Trace]:
    """Run ``specs[k]`` under ``schedules[k]`` in MuJoCo with ``mujoco.rollout`` on ``threads`` threads."""
    import mujoco
    from mujoco import rollout

    from agv_mj.mujoco_engine import LawOptions, Simulator, trace_from_samples
    from agv_mj.mujoco_model import BuildOptions

    build = build or BuildOptions()
    law = law or LawOptions()
    if len(specs) != len(schedules) or not specs:
        raise EngineError(f"{len(specs)} specs and {len(schedules)} schedules: give one schedule per spec")
    sims = [Simulator(s, build=build, law=law, force_law="plugin") for s in specs]
    models = [s.model for s in sims]
    sig = mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if any(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS) != sig or m.nu != models[0].nu for m in models):
        raise EngineError("the variants' models differ in size: a batch needs the same units in every variant")
    spec_full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((len(sims), sig))
    for k, sim in enumerate(sims):
        d = sim.initial_data()
        mujoco.mj_getState(sim.model, d, state[k], spec_full)
    dt = build.timestep_s
    per_out = max(1, int(round(output_dt_s / dt)))
    n_out = int(round(duration_s / output_dt_s))
    datas = [mujoco.MjData(models[0]) for _ in range(threads)]
    scratch = [mujoco.MjData(m) for m in models]
    rows: list[list[dict]] = [[] for _ in sims]

    def sample_all(st):
        for k, sim in enumerate(sims):
            d = scratch[k]
            mujoco.mj_setState(sim.model, d, st[k], spec_full)
            sim.set_inputs(d, schedules[k], d.time)
            mujoco.mj_forward(sim.model, d)
            rows[k].append(sim.sample(d))

    sample_all(state)
    ctrl = np.zeros((len(sims), per_out, models[0].nu))
    for j in range(1, n_out + 1):
        t0 = (j - 1) * per_out * dt
        for k, sim in enumerate(sims):
            d = scratch[k]
            for i in range(per_out):
                sim.set_inputs(d, schedules[k], t0 + i * dt)
                ctrl[k, i] = d.ctrl
        out, _ = rollout.rollout(models, datas, state, ctrl, nstep=per_out)
        state = out[:, -1, :].copy()
        if not np.all(np.isfinite(state)):
            raise EngineError(f"a variant's MuJoCo state became non-finite before t = {j * per_out * dt:.4g} s")
        sample_all(state)
        if progress is not None and (j % 20 == 0 or j == n_out):
            progress(j / n_out)
    t = np.arange(n_out + 1) * per_out * dt
    return [trace_from_samples(sim.spec, t, rows[k]) for k, sim in enumerate(sims)]


def analytic_batch(specs, schedules, duration_s: float, *, dt_s: float = 5e-4, output_dt_s: float = 0.01, progress=None) -> list[Trace]:
    """Variants sharing one vehicle run as one batch; others one after another."""
    from agv_mj.analytic import InputArrays, Model, integrate

    traces: list[Trace | None] = [None] * len(specs)
    groups: dict[int, list[int]] = {}
    reps: list[VehicleSpec] = []
    for k, s in enumerate(specs):
        for g, rep in enumerate(reps):
            if rep == s:
                groups[g].append(k)
                break
        else:
            reps.append(s)
            groups[len(reps) - 1] = [k]
    done = 0
    for g, idx in groups.items():
        model = Model(reps[g])
        inputs = InputArrays(model, [schedules[k] for k in idx])
        t, Q = integrate(model, inputs, duration_s, dt_s=dt_s, output_dt_s=output_dt_s)
        for b, k in enumerate(idx):
            traces[k] = Trace.from_states(model, InputArrays(model, [schedules[k]]), t, Q[:, b, :])
        done += len(idx)
        if progress is not None:
            progress(done / len(specs))
    return traces


# ---------------------------------------------------------------- sweeps


@dataclass(frozen=True)
class Sweep:
    path: Path
    model_path: Path
    duration_s: float
    grid: dict
    variants: list[dict]
    specs: list[VehicleSpec]


def _set_path(doc: dict, key: str, value, file: str) -> None:
    parts = key.split(".")
    node = doc
    i = 0
    while i < len(parts) - 1:
        p = parts[i]
        if p == "units" and isinstance(node.get("units"), list):
            name = parts[i + 1]
            match = [u for u in node["units"] if u.get("name") == name]
            if not match:
                raise SpecError([Problem(file, f"grid.{key}", None, f"names no unit {name!r}", choices=tuple(u.get("name") for u in node["units"]))])
            node = match[0]
            i += 2
            continue
        node = node.setdefault(p, {})
        i += 1
    node[parts[-1]] = value


def load_sweep(path: str | Path) -> Sweep:
    path = Path(path)
    file = str(path)
    doc = read_toml(path)
    problems = []
    sw = doc.get("sweep")
    if not isinstance(sw, dict) or "model" not in sw:
        problems.append(Problem(file, "sweep.model", None, "is required: the vehicle file to vary"))
    grid = doc.get("grid") or {}
    if not grid:
        problems.append(Problem(file, "grid", None, "is required: at least one key = [values]"))
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            problems.append(Problem(file, f"grid.{k}", v, "must be a non-empty list of values"))
    for k in doc:
        if k not in ("sweep", "grid"):
            problems.append(Problem(file, k, None, "is not a known table", choices=("sweep", "grid")))
    if problems:
        raise SpecError(problems)
    model_path = (path.parent / sw["model"]).resolve()
    base = read_toml(model_path)
    keys = list(grid)
    variants, specs = [], []
    for combo in itertools.product(*(grid[k] for k in keys)):
        d = copy.deepcopy(base)
        var = dict(zip(keys, combo))
        for k, v in var.items():
            _set_path(d, k, v, file)
        specs.append(parse_spec(d, file=f"{model_path} with {var}"))
        variants.append(var)
    duration = float(sw.get("duration_s") or (specs[0].inputs.duration_s if specs[0].inputs else 5.0))
    return Sweep(path, model_path, duration, grid, variants, specs)


def summarise(trace: Trace) -> dict:
    """Final pose and speed, and the largest slip angle of any unit."""
    slip = max(float(np.max(np.abs(trace[f"{u}.slip_rad"]))) for u in trace.units)
    return {
        "final_X_m": float(trace["X_m"][-1]),
        "final_Y_m": float(trace["Y_m"][-1]),
        "final_yaw_rad": float(trace["yaw_rad"][-1]),
        "final_u_mps": float(trace["u_mps"][-1]),
        "max_abs_r_radps": float(np.max(np.abs(trace["r_radps"]))),
        "max_abs_slip_rad": slip,
    }


def run_sweep(sw: Sweep, *, engines=("analytic", "mujoco"), threads: int = 2, progress=None) -> list[dict]:
    """One result row per variant and engine."""
    schedules = [s.inputs or Schedule() for s in sw.specs]
    rows = []
    for engine in engines:
        if engine == "mujoco":
            traces = mujoco_batch(sw.specs, schedules, sw.duration_s, threads=threads, progress=progress)
        else:
            traces = analytic_batch(sw.specs, schedules, sw.duration_s, progress=progress)
        for var, tr in zip(sw.variants, traces):
            rows.append({"engine": engine, **var, **summarise(tr)})
    return rows


def write_table(rows: list[dict], path: str | Path) -> Path:
    """CSV (``.csv``) of the result rows, written atomically."""
    import csv

    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
    return path
