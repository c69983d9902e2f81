"""Sweeps: every combination of a grid of parameter values, run on both engines.

Variants are built from the vehicle file's document (a key is a path into it,
``units.<name>`` selects a unit by name) and each is validated like a vehicle
file; MuJoCo runs them with ``mujoco.rollout`` (:mod:`agv_mj.mujoco.batch`),
the analytic engine as batches (:func:`agv_mj.analytic.run.simulate_batch`).
"""

from __future__ import annotations

import copy
import csv
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agv_mj.analytic.run import simulate_batch as analytic_batch
from agv_mj.formats.validate import parse
from agv_mj.formats.files import atomic_write, read_toml
from agv_mj.formats.signals import Schedule
from agv_mj.formats.sweep import SweepFile
from agv_mj.formats.trace import Trace
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.mujoco.batch import simulate_batch as mujoco_batch
from agv_mj.vehicle.load import parse_spec, set_path


@dataclass(frozen=True)
class Sweep:
    path: Path
    model_path: Path
    duration_s: float
    grid: dict
    variants: list[dict]
    specs: list[VehicleSpec]


def load_sweep(path: str | Path) -> Sweep:
    path = Path(path)
    file = str(path)
    sf = parse(SweepFile, read_toml(path), file)
    model_path = (path.parent / sf.sweep.model).resolve()
    base = read_toml(model_path, what=f"{file}: sweep.model")
    keys = list(sf.grid)
    variants, specs = [], []
    for combo in itertools.product(*(sf.grid[k] for k in keys)):
        d = copy.deepcopy(base)
        var = dict(zip(keys, combo))
        for k, v in var.items():
            set_path(d, k, v, file, f"grid.{k}")
        specs.append(parse_spec(d, file=f"{model_path} with {var}"))
        variants.append(var)
    duration = float(sf.sweep.duration_s or (specs[0].inputs.duration_s if specs[0].inputs else 5.0))
    return Sweep(path, model_path, duration, dict(sf.grid), variants, specs)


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

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    return atomic_write(path, write)
