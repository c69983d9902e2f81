"""Cost of the MuJoCo engine: bare step, Python law, native plugin; a steered run's loops; rollout threads; the comparer's MuJoCo half."""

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
from agv_mj.vehicle.prepared import prepare


def bench_inputs(spec) -> Schedule:
    """The vehicle file's own inputs; for a file without any (the imported robots) 1 A on every driven unit, so nothing measures a vehicle
    at rest.
    """
    if spec.inputs is not None:
        return spec.inputs
    from agv_mj.formats.signals import Signal

    return Schedule(current_A={u.name: Signal.constant(1.0) for u in spec.units if u.driven})


def apply_inputs(sim: Simulator, d, schedule: Schedule, t: float) -> None:
    """Hold the inputs of ``schedule`` at time ``t`` (controls, ideal steering angles)."""
    c = sim.controls(schedule, np.array([t]))
    d.ctrl[:] = c.ctrl[0]
    sim.forks.set(sim.model, c.ideal[0])


def simulators(spec, base: str = "planar") -> tuple[Simulator, Simulator, float]:
    """``(bare, plugin, dt)``: the model without and with the native law at the longest stable of 0.5, 0.25, 0.125 ms."""
    vehicle = prepare(spec)
    for dt in (5e-4, 2.5e-4, 1.25e-4):
        try:
            opts = MujocoOptions(base=base, timestep_s=dt, load="contact" if base == "free" else "prescribed")
            return Simulator(vehicle, options=replace(opts, force_law="python")), Simulator(vehicle, options=opts), dt
        except EngineError:
            continue
    raise EngineError(f"{spec.source}: no MuJoCo step down to 0.125 ms is stable")


def step_costs(spec, bare_sim: Simulator, plug_sim: Simulator, steps: int, rounds: int = 5, extra=None) -> dict:
    """Median seconds per step of the bare model, the Python law and the plugin, interleaved in rounds.

    ``extra``: more ``name -> callable() -> seconds per step`` measured in the same rounds.
    """

    def run(sim, law: bool) -> float:
        d = sim.initial_data()
        apply_inputs(sim, d, bench_inputs(spec), 1.0)
        ctx = sim.stepping() if law else contextlib.nullcontext()
        with ctx:
            t0 = time.perf_counter()
            for _ in range(steps):
                mujoco.mj_step(sim.model, d)
            return (time.perf_counter() - t0) / steps

    run(bare_sim, False)  # warm-up
    # A step is a few microseconds on a shared machine: interleave the
    # variants in rounds and take each one's median.
    fns = {
        "bare": lambda: run(bare_sim, False),
        "plugin": lambda: run(plug_sim, True),
        "python": lambda: run(bare_sim, True),
        **(extra or {}),
    }
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, f in fns.items():
            times[k].append(f())
    return {k: float(np.median(v)) for k, v in times.items()}


def same_state_costs(spec, bare_sim: Simulator, plug_sim: Simulator, *, nstart: int = 100, nstep: int = 100, rounds: int = 9) -> dict:
    """Median seconds per step of the bare model and the plugin model from the same states.

    A free-running bare model is not the plugin's vehicle: its wheels spin up
    without ground forces, and the constraint solver (motor friction) takes
    another path. So both models step ``nstep`` steps, in compiled rollouts,
    from each of ``nstart`` states recorded along the plugin model's run.
    """
    full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    sims = (bare_sim, plug_sim)
    datas = []
    for sim in sims:
        d = sim.initial_data()
        apply_inputs(sim, d, bench_inputs(spec), 1.0)
        datas.append(d)
    pm, pd = plug_sim.model, datas[1]
    x0 = np.zeros(mujoco.mj_stateSize(pm, full))
    mujoco.mj_getState(pm, pd, x0, full)
    ctrl = np.tile(pd.ctrl, (1, nstart * nstep, 1))
    states, _ = rollout.rollout(pm, pd, x0[None], ctrl)
    starts = {1: states[0, ::nstep].copy()}
    starts[0] = starts[1][:, : mujoco.mj_stateSize(bare_sim.model, full)].copy()  # the bare model has no plugin state
    ctrls = np.tile(pd.ctrl, (nstart, nstep, 1))
    times = {0: [], 1: []}
    for _ in range(rounds):
        for k, sim in enumerate(sims):
            t0 = time.perf_counter()
            rollout.rollout(sim.model, datas[k], starts[k], ctrls)
            times[k].append((time.perf_counter() - t0) / (nstart * nstep))
    return {"bare": float(np.median(times[0])), "plugin": float(np.median(times[1]))}


def mujoco_models(*, steps: int = 10000, models=None) -> dict:
    """Per-step cost of each shipped model: bare, Python wheel law, native plugin.

    The plugin's target (at most 1.10 times the bare step) is judged from the
    same states (:func:`same_state_costs`); the free-running columns show what
    each model costs on its own trajectory.
    """
    # The shipped models and the limits cases' (friction-limited tyres that slip, brakes: docs/limits.md).
    models = models or [*sorted(MODELS.glob("*.toml")), *sorted((MODELS / "limits").glob("*.toml"))]
    out = {}
    print(f"MuJoCo {mujoco.__version__}, {steps} steps per free-running measurement, one run (medians of interleaved rounds)")
    print(
        f"  {'model':22s} {'base':6s} {'dt':>8s} | free-running: {'bare':>6s} {'python':>7s} {'plugin':>7s} | same "
        f"states: {'bare':>6s} {'plugin':>7s} {'ratio':>6s} (target <= 1.10)"
    )
    for path, base in [(p, b) for b in ("planar", "free") for p in models]:
        spec = load_spec(path)
        bare_sim, plug_sim, dt = simulators(spec, base)
        c = step_costs(spec, bare_sim, plug_sim, steps)
        s = same_state_costs(spec, bare_sim, plug_sim)
        out[(spec.name, base)] = {**c, "same_bare": s["bare"], "same_plugin": s["plugin"], "ratio": s["plugin"] / s["bare"]}
        us = lambda x: f"{x * 1e6:6.2f}"  # noqa: E731
        print(
            f"  {spec.name:22s} {base:6s} {dt:8.2g} |               {us(c['bare'])} {c['python'] * 1e6:7.1f} "
            f"{us(c['plugin'])} |              {us(s['bare'])} {us(s['plugin'])} {s['plugin'] / s['bare']:6.3f}"
        )
    worst = max(v["ratio"] for v in out.values())
    print(f"  largest plugin / bare from the same states: {worst:.3f} (target <= 1.10)")
    return out


def runner_costs(*, long_s: float = 10.0, short_s: float = 0.5, rounds: int = 3) -> dict:
    """Wall per step of whole ``simulate`` runs (compiled chunks, trace from sensors) over the plugin step.

    Two run lengths separate the fixed start-up (model build, plugin load,
    trace assembly) from the cost per step: per step = (T_long - T_short) /
    (steps_long - steps_short). Target: at most 1.3 times the plugin step.
    """
    from agv_mj.mujoco.simulator import simulate

    out = {}
    print(f"runner: whole simulate runs of {long_s:g} s and {short_s:g} s (medians of {rounds}), per step against the plugin step")
    for path in sorted(MODELS.glob("*.toml")):
        spec = load_spec(path)
        bare_sim, plug_sim, dt = simulators(spec)
        sched = bench_inputs(spec)
        opts = plug_sim.options
        walls = {long_s: [], short_s: []}
        plug = []
        for _ in range(rounds):
            for length in (long_s, short_s):
                t0 = time.perf_counter()
                simulate(spec, sched, duration_s=length, options=opts)
                walls[length].append(time.perf_counter() - t0)
            plug.append(step_costs(spec, bare_sim, plug_sim, 5000, 1)["plugin"])
        T_long, T_short = (float(np.median(walls[x])) for x in (long_s, short_s))
        per = (T_long - T_short) / (round(long_s / dt) - round(short_s / dt))
        step = float(np.median(plug))
        start = T_short - per * round(short_s / dt)
        out[spec.name] = {"per_step_s": per, "plugin_step_s": step, "startup_s": start, "ratio": per / step}
        print(
            f"  {spec.name:22s} dt {dt:8.2g}: {per * 1e6:6.2f} us per step in the runner, plugin step "
            f"{step * 1e6:6.2f} us, ratio {per / step:5.2f} (target <= 1.3); start-up {start * 1e3:5.0f} ms"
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
    apply_inputs(sim, d, bench_inputs(spec), 1.0)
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
    print(
        f"rollout {spec.name}, plugin law, {nbatch} x {nstep} steps: 1 thread {times[1]:.2f} s, 2 threads "
        f"{times[2]:.2f} s, throughput ratio {ratio:.2f} (target >= 1.8)"
    )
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
            simulate(c.vehicle, c.schedule, duration_s=c.duration_s, options=replace(c.mujoco, force_law=fl))
            tot[fl] += time.perf_counter() - t0
    print(
        f"comparer, MuJoCo half of {len(cases)} thesis cases: python callback {tot['python']:.2f} s, plugin "
        f"{tot['plugin']:.2f} s ({tot['python'] / tot['plugin']:.1f}x)"
    )
    return tot


def steered_loops(*, case: str = "limits_lane_change", rounds: int = 3) -> float:
    """Wall of one steered run (its steering moves at every step) in the C loop and in ``mujoco.rollout`` chunks, same run."""
    from agv_mj.compare.case import load_case
    from agv_mj.mujoco.build import resolved
    from agv_mj.mujoco.runner import Sampling, captured_warnings, run_compiled

    c = load_case(CASES / f"{case}.toml")
    vehicle = prepare(c.vehicle)
    sim = Simulator(vehicle, options=resolved(vehicle, c.mujoco, c.schedule))
    dt = sim.model.opt.timestep
    sampling = Sampling(dt=dt, n_out=int(round(c.duration_s / 0.01)), per_out=max(1, int(round(0.01 / dt))))
    controls = sim.controls(c.schedule, np.arange(sampling.steps + 1) * dt)
    walls = {True: [], False: []}
    with captured_warnings():
        for _ in range(rounds):  # interleaved, best of
            for native in (True, False):
                t0 = time.perf_counter()
                run_compiled(sim.model, sim.initial_data(), controls, sampling, sim.readout, sim.forks, native=native)
                walls[native].append(time.perf_counter() - t0)
    c_loop, chunks = min(walls[True]), min(walls[False])
    print(
        f"steered run ({case}, {sampling.steps} steps of {dt:g} s): C loop {c_loop:.2f} s "
        f"({c_loop / sampling.steps * 1e6:.1f} us per step), rollout chunks {chunks:.2f} s: {chunks / c_loop:.1f}x"
    )
    return chunks / c_loop
