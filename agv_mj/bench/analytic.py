"""Cost of the analytic engine against MuJoCo, measured in one run (``agv-mj bench analytic``).

Per vehicle (CONCIC-3 and the six-wheel AGV by default), at one time step:

* one vehicle: a compiled RK4 step (the whole run in C, divided by its steps)
  against a MuJoCo step with the native wheel-law plugin, and the numpy
  reference's step;
* a batch: per vehicle-step of ``batch`` compiled runs on threads (``AGV_MJ_THREADS``, else one per core)
  against the bare MuJoCo step;
* first use: a fresh process that imports agv-mj and runs one 5 s case
  (library load included; the C code is compiled when the package is
  installed, never at run time), and a second one.

Every measurement is interleaved with the others in rounds and reported as the
median, because the machine is shared.
"""

from __future__ import annotations

import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

from agv_mj.analytic import compiled
from agv_mj.analytic.integrate import InputArrays, rk4_step
from agv_mj.analytic.model import Model
from agv_mj.bench import MODELS
from agv_mj.bench.mujoco import simulators, step_costs
from agv_mj.formats.options import AnalyticOptions
from agv_mj.formats.signals import Schedule
from agv_mj.formats.threads import threads
from agv_mj.vehicle.load import load_spec

TARGET_SINGLE = 1.0  # compiled RK4 step / MuJoCo-with-plugin step
TARGET_BATCH = 0.25  # compiled per vehicle-step in a batch / bare MuJoCo step
# CONCIC-3, the six-wheel AGV, and the limits cases' vehicle (wheel-spin states, friction-limited tyres; docs/limits.md).
DEFAULT_FILES = (str(MODELS / "concic3.toml"), str(MODELS / "six_wheel_agv.toml"), str(MODELS / "limits" / "four_ds_slip.toml"))

_FIRST_RUN = """
import time; t0 = time.perf_counter()
from agv_mj.analytic.run import simulate
from agv_mj.vehicle.load import load_spec
spec = load_spec({file!r})
simulate(spec, None, duration_s=5.0)
print(time.perf_counter() - t0)
"""


def _compiled_step(cm, cs, dt: float, duration_s: float) -> float:
    opts = AnalyticOptions(dt_s=dt, check_step=False)
    t0 = time.perf_counter()
    compiled.integrate(cm, cs, duration_s, opts, 0.01)
    return (time.perf_counter() - t0) / round(duration_s / dt)


def _batch_step(cm, cs, dt: float, duration_s: float, batch: int, workers: int) -> float:
    opts = AnalyticOptions(dt_s=dt, check_step=False)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda _: compiled.integrate(cm, cs, duration_s, opts, 0.01), range(batch)))
    return (time.perf_counter() - t0) / (batch * round(duration_s / dt))


def _numpy_step(model, sched, dt: float, steps: int) -> float:
    inputs = InputArrays(model, [sched])
    q = model.initial_state(1)
    t0 = time.perf_counter()
    for k in range(steps):
        q = rk4_step(model, q, k * dt, dt, inputs)
    return (time.perf_counter() - t0) / steps


def first_runs(file: str) -> tuple[float, float]:
    """Seconds of a first and a second fresh process importing agv-mj and running a 5 s case (imports included)."""
    out = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", _FIRST_RUN.format(file=file)], capture_output=True, text=True, check=True)
        out.append(float(r.stdout.strip().splitlines()[-1]))
    return out[0], out[1]


def analytic(files=DEFAULT_FILES, *, batch: int = 1024, steps: int = 200, rounds: int = 5) -> dict:
    """Print and return the ratios of the compiled analytic engine to MuJoCo for each vehicle file."""
    workers = threads()  # AGV_MJ_THREADS, else the cores here
    results = {}
    print(f"analytic engine against MuJoCo, one run, {rounds} interleaved rounds (medians), {workers} threads")
    for file in files:
        spec = load_spec(file)
        sched = spec.inputs or Schedule()
        bare_sim, plug_sim, dt = simulators(spec)
        model = Model(bare_sim.vehicle)
        cm, cs = model.compiled, compiled.CompiledSchedule(model, sched)
        mj_steps = steps * 50
        run_s = mj_steps * dt  # the compiled single run covers as many steps as MuJoCo's measurement
        batch_s = max(steps * dt, 0.2)  # each vehicle of the batch: at least 0.2 s, as a sweep runs whole manoeuvres
        extra = {
            "compiled": lambda: _compiled_step(cm, cs, dt, run_s),
            "batch": lambda: _batch_step(cm, cs, dt, batch_s, batch, workers),
            "numpy": lambda: _numpy_step(model, sched, dt, max(10, steps // 4)),
        }
        c = step_costs(spec, bare_sim, plug_sim, mj_steps, rounds, extra)
        single, per, plug, bare, ref = c["compiled"], c["batch"], c["plugin"], c["bare"], c["numpy"]
        print(f"model {spec.name} ({len(spec.units)} units), dt {dt:g} s, RK4")
        print(f"  MuJoCo step:          bare {bare * 1e6:7.2f} us, with the wheel-law plugin {plug * 1e6:7.2f} us")
        print(f"  analytic, compiled:   {single * 1e6:7.2f} us per step; numpy reference {ref * 1e6:8.1f} us ({ref / single:.0f}x slower)")
        print(f"  batch of {batch}, {workers} threads: {per * 1e6:7.3f} us per vehicle-step")
        print(f"  ratio compiled step / MuJoCo-with-plugin step:  {single / plug:5.2f}  (target <= {TARGET_SINGLE})")
        print(f"  ratio batch per vehicle-step / bare MuJoCo step: {per / bare:5.2f}  (target <= {TARGET_BATCH})")
        results[spec.name] = {
            "single_s": single,
            "batch_per_vehicle_s": per,
            "mujoco_plugin_s": plug,
            "mujoco_bare_s": bare,
            "numpy_s": ref,
            "single_ratio": single / plug,
            "batch_ratio": per / bare,
        }
    first, second = first_runs(files[0])
    print(
        f"first use: a fresh process importing agv-mj and running a 5 s CONCIC-3 run: {first:.2f} s; the next one "
        f"{second:.2f} s (target < 2 s; nothing compiles at run time)"
    )
    results["first_run_s"], results["second_run_s"] = first, second
    return results
