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


def mujoco_models(*, steps: int = 10000) -> dict:
    """Per-step cost of each shipped thesis model: bare, Python wheel law, native plugin."""
    models = sorted(MODELS.glob("*.toml"))
    out = {}
    print(f"MuJoCo {mujoco.__version__}, {steps} steps per measurement, one run")
    for path, base in [(p, b) for b in ("planar", "free") for p in models]:
        spec = load_spec(path)
        for dt in (5e-4, 2.5e-4, 1.25e-4):  # the longest stable step (see check_step)
            try:
                opts = MujocoOptions(base=base, timestep_s=dt, load="contact" if base == "free" else "prescribed")
                bare_sim = Simulator(spec, options=replace(opts, force_law="python"))
                plug_sim = Simulator(spec, options=opts)
                break
            except EngineError:
                continue

        def run(sim, law: bool) -> float:
            d = sim.initial_data()
            sim.set_inputs(d, spec.inputs or Schedule(), 0.0)
            ctx = sim.stepping() if law else contextlib.nullcontext()
            with ctx:
                t0 = time.perf_counter()
                for _ in range(steps):
                    mujoco.mj_step(sim.model, d)
                return (time.perf_counter() - t0) / steps

        run(bare_sim, False)  # warm-up
        # A step is a few microseconds on a shared machine: interleave the
        # variants in rounds and take each one's median.
        rounds = {"bare": [], "python": [], "plugin": []}
        for _ in range(5):
            rounds["bare"].append(run(bare_sim, False))
            rounds["plugin"].append(run(plug_sim, True))
            rounds["python"].append(run(bare_sim, True))
        bare, py, pl = (float(np.median(rounds[k])) for k in ("bare", "python", "plugin"))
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
    sim.set_inputs(d, spec.inputs, 1.0)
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
