"""``agv-mj bench track``: what the closed loop costs against the open loop, and a closed-loop batch's throughput.

For each vehicle and engine, in one run: the wall time of ``agv-mj track``'s
loop per simulated second (the compiled loop, the controller in C:
:mod:`agv_mj.control.native`), over the wall time per simulated second of
the same engine running the same vehicle open loop for the same time, the
run's median inputs held (one ``simulate`` call). The issue's target is a
ratio of at most 1.5. The Python loop (the tracker at every tick, the
compiled loop's readable twin) is timed beside it. Then a batch of
closed-loop runs (speeds spread around the cruise speed) on a thread pool,
per engine: runs and simulated seconds per wall second.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from agv_mj.formats.threads import threads

DEFAULT_CASES = (("concic3", "circle_2m", 0.1), ("six_wheel_agv", "circle_2m", 0.1))


def _open_loop_schedule(run, spec):
    """The run's median inputs, held: the engine's own cost over the same simulated time (a table of 10^4 points would
    cost MuJoCo's Python-side input sampling more than the controller)."""
    from agv_mj.formats.signals import Schedule, Signal

    steer = {u.name: Signal.constant(float(np.median(run.steer[:, i]))) for i, u in enumerate(spec.units) if u.steered}
    cur = {u.name: Signal.constant(float(np.median(run.current[:, i]))) for i, u in enumerate(spec.units) if u.driven}
    return Schedule(duration_s=float(run.time_s[-1]), steer_rad=steer, current_A=cur)


def closed_over_open(cases=DEFAULT_CASES, engines=("analytic", "mujoco")) -> dict:
    from agv_mj import engines as eng
    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import track
    from agv_mj.formats.shipped import resolve

    out = {}
    print(
        f"{'vehicle':16s} {'path':12s} {'engine':9s} {'sim s':>7s} {'closed s':>9s} {'open s':>8s} {'ratio':>7s}  (target <= 1.5)"
        f"  {'python loop s':>13s} {'its ratio':>9s}"
    )
    for veh, path, speed in cases:
        v = _vehicle(veh)
        ref = reference_of(load_path(resolve(path, "paths")), speed)
        for engine in engines:
            t0 = time.perf_counter()
            run = track(v, ref, engine, loop="compiled")
            closed = time.perf_counter() - t0
            sched = _open_loop_schedule(run, v.spec)
            t0 = time.perf_counter()
            eng.simulate(v, sched, engine=engine, output_dt_s=0.01)
            opened = time.perf_counter() - t0
            t0 = time.perf_counter()
            track(v, ref, engine, loop="python")
            python = time.perf_counter() - t0
            sim = float(run.time_s[-1])
            out[(veh, engine)] = closed / opened
            print(
                f"{veh:16s} {path:12s} {engine:9s} {sim:7.1f} {closed:9.2f} {opened:8.2f} {closed / opened:7.2f}"
                f"{'':17s}{python:13.2f} {python / opened:9.2f}"
            )
    return out


def _vehicle(name: str):
    from agv_mj.formats.shipped import resolve
    from agv_mj.vehicle.load import load_spec
    from agv_mj.vehicle.prepared import prepare

    return prepare(load_spec(resolve(name, "models")))


def batch_throughput(runs: int = 256, vehicle: str = "concic3", path: str = "lane_change", engine: str = "analytic") -> dict:
    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import track
    from agv_mj.formats.shipped import resolve

    v = _vehicle(vehicle)
    p = load_path(resolve(path, "paths"))
    speeds = np.linspace(0.3, 0.7, runs)
    workers = threads()  # AGV_MJ_THREADS, else the cores here

    def one(s):
        r = track(v, reference_of(p, float(s)), engine)
        return float(r.time_s[-1])

    t0 = time.perf_counter()
    with ThreadPoolExecutor(workers) as pool:  # both engines' compiled loops release the GIL
        sims = list(pool.map(one, speeds))
    wall = time.perf_counter() - t0
    print(
        f"closed-loop batch: {runs} runs of {vehicle} on {path} ({engine}, speeds 0.3-0.7 m/s, {workers} threads): "
        f"{wall:.1f} s, {runs / wall:.2f} runs/s, {sum(sims) / wall:.0f} simulated s per s"
    )
    return {"runs_per_s": runs / wall, "sim_s_per_s": sum(sims) / wall}
