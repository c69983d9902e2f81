"""Cost of the analytic engine: one RK4 step of one vehicle, and per vehicle-step in a batch."""

from __future__ import annotations

import time

import numpy as np

from agv_mj.analytic.integrate import InputArrays, rk4_step
from agv_mj.analytic.model import Model
from agv_mj.formats.signals import Schedule
from agv_mj.vehicle.load import load_spec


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
    sched = spec.inputs or Schedule()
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
