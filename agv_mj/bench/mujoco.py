"""Cost of the MuJoCo engine: bare step, Python law, native plugin; rollout threads; the comparer's MuJoCo half."""

from __future__ import annotations

import contextlib
import time
from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout

from agv_mj.bench import CASES, MODELS
from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions
from agv_mj.formats.signals import Schedule
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.load import load_spec


def apply_inputs(sim: Simulator, d, schedule: Schedule, t: float) -> None:
    """Hold the inputs of ``schedule`` at time ``t`` (controls, ideal steering angles)."""
    ctrl, ideal = sim.controls(schedule, np.array([t]))
    d.ctrl[:] = ctrl[0]
    sim.set_ideal(sim.model, ideal[0])


def simulators(spec, base: str = "planar") -> tuple[Simulator, Simulator, float]:
    """``(bare, plugin, dt)``: the model without and with the native law at the longest stable of 0.5, 0.25, 0.125 ms."""
    for dt in (5e-4, 2.5e-4, 1.25e-4):
        try:
            opts = MujocoOptions(base=base, timestep_s=dt, load="contact" if base == "free" else "prescribed")
            return Simulator(spec, options=replace(opts, force_law="python")), Simulator(spec, options=opts), dt
        except EngineError:
            continue
    raise EngineError(f"{spec.source}: no MuJoCo step down to 0.125 ms is stable")


def step_costs(spec, bare_sim: Simulator, plug_sim: Simulator, steps: int, rounds: int = 5, extra=None) -> dict:
    """Median seconds per step of the bare model, the Python law and the plugin, interleaved in rounds.

    ``extra``: more ``name -> callable() -> seconds per step`` measured in the same rounds.
    """

    def run(sim, law: bool) -> float:
        d = sim.initial_data()
        apply_inputs(sim, d, spec.inputs or Schedule(), 1.0)
        ctx = sim.stepping() if law else contextlib.nullcontext()
        with ctx:
            t0 = time.perf_counter()
            for _ in range(steps):
                mujoco.mj_step(sim.model, d)
            return (time.perf_counter() - t0) / steps

    run(bare_sim, False)  # warm-up
    # A step is a few microseconds on a shared machine: interleave the
    # variants in rounds and take each one's median.
    fns = {"bare": lambda: run(bare_sim, False), "plugin": lambda: run(plug_sim, True), "python": lambda: run(bare_sim, True), **(extra or {})}
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, f in fns.items():
            times[k].append(f())
    return {k: float(np.median(v)) for k, v in times.items()}


def mujoco_models(*, steps: int = 10000) -> dict:
    """Per-step cost of each shipped thesis model: bare, Python wheel law, native plugin."""
    models = sorted(MODELS.glob("*.toml"))
    out = {}
    print(f"MuJoCo {mujoco.__version__}, {steps} steps per measurement, one run")
    for path, base in [(p, b) for b in ("planar", "free") for p in models]:
        spec = load_spec(path)
        bare_sim, plug_sim, dt = simulators(spec, base)
        c = step_costs(spec, bare_sim, plug_sim, steps)
        bare, py, pl = c["bare"], c["python"], c["plugin"]
        out[(spec.name, base)] = (bare, py, pl)
        print(
            f"  {spec.name:20s} {base:6s} dt {dt:.2g}  bare {bare * 1e6:6.1f} us/step  python law {py * 1e6:6.1f} ({py / bare:5.2f}x)  "
            f"plugin {pl * 1e6:7.1f} ({pl / bare:5.2f}x bare, {py / pl:5.1f}x faster than python)"
        )
    return out


def rollout_threads(*, file: str | None = None, nbatch: int = 64, nstep: int = 2000) -> float:
    """Rollout throughput of the plugin model on 2 threads over 1 thread."""
    path = file or str(MODELS / "concic3.toml")
    spec = load_spec(path)
    sim = Simulator(spec)
    m = sim.model
    d = sim.initial_data()
    sk = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(m, sk))
    mujoco.mj_getState(m, d, x0, sk)
    apply_inputs(sim, d, spec.inputs, 1.0)
    ctrl = np.tile(d.ctrl, (nbatch, nstep, 1))
    x0 = np.tile(x0, (nbatch, 1))
    times = {1: [], 2: []}
    datas = {n: [mujoco.MjData(m) for _ in range(n)] for n in (1, 2)}
    rollout.rollout(m, datas[2], x0, ctrl[:, :50])  # warm-up
    for _ in range(3):  # interleaved, best of three
        for nthread in (1, 2):
            t0 = time.perf_counter()
            rollout.rollout(m, datas[nthread], x0, ctrl)
            times[nthread].append(time.perf_counter() - t0)
    times = {k: min(v) for k, v in times.items()}
    ratio = times[1] / times[2]
    print(f"rollout {spec.name}, plugin law, {nbatch} x {nstep} steps: 1 thread {times[1]:.2f} s, 2 threads {times[2]:.2f} s, throughput ratio {ratio:.2f} (target >= 1.8)")
    return ratio


def comparer() -> dict:
    """Wall time of the comparer's MuJoCo half on the thesis cases, Python callback vs plugin."""
    from agv_mj.compare.case import load_case
    from agv_mj.mujoco.simulator import simulate

    cases = sorted(CASES.glob("concic*.toml"))
    tot = {"python": 0.0, "plugin": 0.0}
    for p in cases:
        c = load_case(p)
        for fl in ("python", "plugin"):
            t0 = time.perf_counter()
            simulate(c.spec, c.schedule, duration_s=c.duration_s, options=replace(c.mujoco, force_law=fl), model_options=c.model_options)
            tot[fl] += time.perf_counter() - t0
    print(f"comparer, MuJoCo half of {len(cases)} thesis cases: python callback {tot['python']:.2f} s, plugin {tot['plugin']:.2f} s ({tot['python'] / tot['plugin']:.1f}x)")
    return tot
