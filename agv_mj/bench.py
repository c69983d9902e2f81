"""Benchmarks that print ratios measured in one run on one machine."""

from __future__ import annotations

import time

import numpy as np

from agv_mj.analytic import InputArrays, Model, rk4_step
from agv_mj.inputs import Schedule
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


def mujoco_models(*, steps: int = 10000) -> dict:
    """Per-step cost of each shipped thesis model: bare, Python wheel law, native plugin."""
    from pathlib import Path

    import mujoco

    from agv_mj import mujoco_engine

    from agv_mj.errors import EngineError
    from agv_mj.mujoco_model import BuildOptions

    models = [p for p in sorted((Path(__file__).resolve().parent.parent / "models").glob("*.toml"))]
    out = {}
    print(f"MuJoCo {mujoco.__version__}, {steps} steps per measurement, one run")
    for path, base in [(p, b) for b in ("planar", "free") for p in models]:
        spec = load_spec(path)
        for dt in (5e-4, 2.5e-4, 1.25e-4):  # the longest stable step (see check_step)
            try:
                build = BuildOptions(base=base, timestep_s=dt)
                law = mujoco_engine.LawOptions(load="contact" if base == "free" else "prescribed")
                bare_sim = mujoco_engine.Simulator(spec, build=build, law=law, force_law="python")
                plug_sim = mujoco_engine.Simulator(spec, build=build, law=law, force_law="plugin")
                break
            except EngineError:
                continue

        def run(sim, law: bool) -> float:
            d = sim.initial_data()
            sim.set_inputs(d, spec.inputs or Schedule(), 0.0)
            ctx = sim.stepping() if law else __import__("contextlib").nullcontext()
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
    from pathlib import Path

    import mujoco
    from mujoco import rollout

    from agv_mj import mujoco_engine

    path = file or str(Path(__file__).resolve().parent.parent / "models" / "concic3.toml")
    spec = load_spec(path)
    sim = mujoco_engine.Simulator(spec, force_law="plugin")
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
    from pathlib import Path

    from agv_mj import mujoco_engine
    from agv_mj.case import load_case
    from agv_mj.mujoco_model import BuildOptions

    cases = sorted((Path(__file__).resolve().parent.parent / "compare").glob("concic*.toml"))
    tot = {"python": 0.0, "plugin": 0.0}
    for p in cases:
        c = load_case(p)
        build = BuildOptions(base=c.mujoco["base"], timestep_s=c.mujoco["timestep_s"])
        law = mujoco_engine.LawOptions(load=c.mujoco["load"])
        for fl in ("python", "plugin"):
            t0 = time.perf_counter()
            mujoco_engine.simulate(c.spec, c.schedule, duration_s=c.duration_s, build=build, law=law, force_law=fl)
            tot[fl] += time.perf_counter() - t0
    print(f"comparer, MuJoCo half of {len(cases)} thesis cases: python callback {tot['python']:.2f} s, plugin {tot['plugin']:.2f} s ({tot['python'] / tot['plugin']:.1f}x)")
    return tot
