"""Batches of variants in MuJoCo: one model per variant, stepped together by ``mujoco.rollout``.

The native wheel law is per model, so each variant compiles its own model;
``mujoco.rollout`` steps them all on several threads, one output interval at
a time, and each sample is expanded to the full trace schema.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout

from agv_mj.errors import EngineError
from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.trace import Trace
from agv_mj.mujoco.simulator import Simulator, trace_from_samples


def simulate_batch(specs, schedules, duration_s: float, *, threads: int = 2, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions(), output_dt_s: float = 0.01, progress=None) -> list[Trace]:
    """Run ``specs[k]`` under ``schedules[k]`` in MuJoCo with ``mujoco.rollout`` on ``threads`` threads (the plugin law)."""
    if len(specs) != len(schedules) or not specs:
        raise EngineError(f"{len(specs)} specs and {len(schedules)} schedules: give one schedule per spec")
    options = replace(options, force_law="plugin")
    sims = [Simulator(s, options=options, model_options=model_options) for s in specs]
    models = [s.model for s in sims]
    sig = mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if any(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS) != sig or m.nu != models[0].nu for m in models):
        raise EngineError("the variants' models differ in size: a batch needs the same units in every variant")
    spec_full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((len(sims), sig))
    for k, sim in enumerate(sims):
        d = sim.initial_data()
        mujoco.mj_getState(sim.model, d, state[k], spec_full)
    dt = options.timestep_s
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
