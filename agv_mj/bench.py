"""Benchmarks that print ratios measured in one run on one machine."""

from __future__ import annotations

import time

import numpy as np

from agv_mj.analytic import InputArrays, Model, rk4_step
from agv_mj.spec import load_spec


def _time_steps(model, inputs, q, steps, dt=5e-4) -> float:
    t0 = time.perf_counter()
    t = 0.0
    for _ in range(steps):
        q = rk4_step(model, q, t, dt, inputs)
        t += dt
    assert np.all(np.isfinite(q))
    return (time.perf_counter() - t0) / steps


def analytic(file: str, *, batch: int = 1024, steps: int = 200) -> dict:
    """Cost of one RK4 step for 1 vehicle and per vehicle-step in a batch."""
    spec = load_spec(file)
    model = Model(spec)
    sched = spec.inputs
    from agv_mj.inputs import Schedule

    sched = sched or Schedule()
    one = InputArrays(model, [sched])
    many = InputArrays(model, [sched] * batch)
    _time_steps(model, one, model.initial_state(1), 5)  # warm-up
    t1 = _time_steps(model, one, model.initial_state(1), steps)
    tb = _time_steps(model, many, model.initial_state(batch), max(5, steps // 20))
    per = tb / batch
    print(f"model {spec.name} ({file}), RK4, {len(spec.units)} units")
    print(f"  single vehicle:  {t1 * 1e6:10.1f} us per step")
    print(f"  batch of {batch:5d}:  {tb * 1e3:10.2f} ms per step = {per * 1e6:.2f} us per vehicle-step")
    print(f"  ratio single / per-vehicle-in-batch: {t1 / per:.1f}x (target >= 10x)")
    return {"single_s": t1, "batch_per_vehicle_s": per, "ratio": t1 / per}


def mujoco_models(*, steps: int = 2000) -> dict:
    """Per-step cost of each shipped model in MuJoCo with and without the wheel law."""
    from pathlib import Path

    import mujoco

    from agv_mj import mujoco_engine

    models = sorted((Path(__file__).resolve().parent.parent / "models").glob("*.toml"))
    out = {}
    print(f"MuJoCo {mujoco.__version__}, {steps} steps per measurement, Python passive callback")
    for path in models:
        spec = load_spec(path)
        sim = mujoco_engine.Simulator(spec)
        m = sim.model

        def run(with_law: bool) -> float:
            d = sim.initial_data()
            sim.set_inputs(d, spec.inputs, 0.0)
            t0 = time.perf_counter()
            if with_law:
                with mujoco_engine.installed(sim.law):
                    for _ in range(steps):
                        mujoco.mj_step(m, d)
            else:
                for _ in range(steps):
                    mujoco.mj_step(m, d)
            return (time.perf_counter() - t0) / steps

        run(False)  # warm-up
        bare, law = run(False), run(True)
        out[spec.name] = (bare, law)
        print(f"  {spec.name:24s} bare {bare * 1e6:7.1f} us/step   with wheel law {law * 1e6:7.1f} us/step   ratio {law / bare:5.1f}x")
    return out
