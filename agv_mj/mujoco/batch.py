"""Batches of variants in MuJoCo: one model per variant, each run compiled, on several threads.

The native wheel law is per model, so each variant compiles its own model and
runs compiled (:func:`agv_mj.mujoco.runner.run_compiled`: a C loop, or
``mujoco.rollout`` chunks), which release the GIL: ``threads`` variants step at once. Each variant's
trace is bit for bit its single run.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions
from agv_mj.formats.trace import Trace
from agv_mj.mujoco.build import resolved
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.load import run_inputs
from agv_mj.vehicle.prepared import prepare


def simulate_batch(
    vehicles,
    schedules,
    duration_s: float,
    *,
    options: MujocoOptions = MujocoOptions(),
    output_dt_s: float = 0.01,
    progress=None,
    workers: int = 2,
) -> list[Trace]:
    """Run prepared ``vehicles[k]`` under ``schedules[k]`` in MuJoCo (the plugin law), ``workers`` variants at a time."""
    if len(vehicles) != len(schedules) or not vehicles:
        raise EngineError(f"{len(vehicles)} vehicles and {len(schedules)} schedules: give one schedule per vehicle")
    options = replace(options, force_law="plugin")
    vehicles = [prepare(v) for v in vehicles]
    runs = [run_inputs(v.spec, s, duration_s) for v, s in zip(vehicles, schedules)]
    for v, (s, _) in zip(vehicles, runs):
        v.check_schedule(s)  # before any model is built
    sims = [Simulator(v, options=resolved(v, options, s)) for v, (s, _) in zip(vehicles, runs)]
    done = [0]

    def one(k: int) -> Trace:
        schedule, duration = runs[k]
        tr = sims[k].run(schedule, duration, output_dt_s=output_dt_s)
        done[0] += 1
        if progress is not None:
            progress(done[0] / len(sims))
        return tr

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        return list(pool.map(one, range(len(sims))))
