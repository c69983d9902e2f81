"""Batches of variants in MuJoCo: one model per variant, each run compiled, on several threads.

The native wheel law is per model, so each variant compiles its own model and
runs in ``mujoco.rollout`` chunks (:func:`agv_mj.mujoco.runner.run_compiled`),
which release the GIL: ``threads`` variants step at once. Each variant's
trace is bit for bit its single run.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

from agv_mj.errors import EngineError
from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.trace import Trace
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.load import run_inputs


def simulate_batch(specs, schedules, duration_s: float, *, threads: int = 2, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions(), output_dt_s: float = 0.01, progress=None) -> list[Trace]:
    """Run ``specs[k]`` under ``schedules[k]`` in MuJoCo (the plugin law), ``threads`` variants at a time."""
    if len(specs) != len(schedules) or not specs:
        raise EngineError(f"{len(specs)} specs and {len(schedules)} schedules: give one schedule per spec")
    options = replace(options, force_law="plugin")
    sims = [Simulator(s, options=options, model_options=model_options) for s in specs]
    done = [0]

    def one(k: int) -> Trace:
        schedule, duration = run_inputs(specs[k], schedules[k], duration_s)
        tr = sims[k].run(schedule, duration, output_dt_s=output_dt_s)
        done[0] += 1
        if progress is not None:
            progress(done[0] / len(sims))
        return tr

    with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
        return list(pool.map(one, range(len(sims))))
