"""Runs of the analytic engine: one vehicle from rest to a trace, and batches of variants."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np

from agv_mj.analytic import compiled
from agv_mj.analytic.integrate import InputArrays, integrate, resolved
from agv_mj.analytic.model import IP, IPHI, IR, ITH, IU, IV, IX, IY, Model
from agv_mj.errors import EngineError
from agv_mj.formats.options import AnalyticOptions, run_problems
from agv_mj.formats.signals import Schedule
from agv_mj.formats.threads import threads
from agv_mj.formats.trace import UNIT_COLUMNS, Trace
from agv_mj.vehicle.load import run_inputs
from agv_mj.vehicle.prepared import prepare


def _trace(model: Model, t, Q, per: dict, meta) -> Trace:
    body = {
        "X_m": Q[:, IX],
        "Y_m": Q[:, IY],
        "yaw_rad": Q[:, ITH],
        "roll_rad": Q[:, IPHI],
        "u_mps": Q[:, IU],
        "v_mps": Q[:, IV],
        "p_radps": Q[:, IP],
        "r_radps": Q[:, IR],
    }
    return Trace.from_arrays(t, body, per, model.names, "analytic", meta)


# The compiled engine's per-unit outputs, in its order (analytic.h, AGV_NOUT).
COMPILED_OUTPUTS = ("slip_rad", "F_lat_N", "F_long_N", "F_z_N", "omega_radps", "steer_rad", "current_A")


def compiled_run(model: Model, schedule: Schedule, duration_s: float, options: AnalyticOptions, output_dt_s: float, progress=None) -> Trace:
    """One run on the compiled engine (:mod:`agv_mj.analytic.compiled`)."""
    cm, cs = model.compiled, compiled.CompiledSchedule(model, schedule)
    t, Q = compiled.integrate(cm, cs, duration_s, options, output_dt_s, progress=progress)
    out = compiled.trace_outputs(cm, cs, t, Q)
    per = {c: out[:, k, :] for k, c in enumerate(COMPILED_OUTPUTS)}
    return _trace(model, t, Q, per, {"dt_s": options.dt_s, "method": options.method, "engine": "compiled"})


def trace_from_states(model: Model, inputs: InputArrays, t: np.ndarray, Q: np.ndarray, meta: dict | None = None) -> Trace:
    """Evaluate the wheel quantities of the model at the sampled states ``Q`` (``(k, nstate)``)."""
    per = {c: np.zeros((len(t), model.n)) for c in UNIT_COLUMNS}
    for j, tj in enumerate(t):
        steer, current, volt, rate, brake = inputs.at(float(tj))
        _, w, fo, F_z = model.evaluate(Q[j : j + 1], steer, current, volt, rate, brake)
        per["slip_rad"][j] = fo["alpha"][0]
        per["F_lat_N"][j] = fo["F_n"][0]
        per["F_long_N"][j] = fo["F_ground_long"][0]
        per["F_z_N"][j] = F_z[0]
        per["omega_radps"][j] = fo["omega"][0]
        per["steer_rad"][j] = w["psi"][0]
        per["current_A"][j] = fo["current"][0]
    return _trace(model, t, Q, per, meta)


def model_of(vehicle) -> Model:
    """The analytic model of a prepared vehicle (built once per vehicle, kept with it)."""
    vehicle = prepare(vehicle)
    return vehicle.memo("analytic.model", lambda: Model(vehicle))


def simulate(
    vehicle,
    schedule: Schedule | None = None,
    *,
    duration_s: float | None = None,
    options: AnalyticOptions = AnalyticOptions(),
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """Run a prepared vehicle from rest; returns a :class:`~agv_mj.formats.trace.Trace`.

    ``schedule`` defaults to the spec's own ``[inputs]`` (all inputs 0 when it
    has none); ``duration_s`` to the schedule's.
    """
    model = model_of(vehicle)
    schedule, duration_s = run_inputs(model.spec, schedule, duration_s)
    model.vehicle.check_schedule(schedule)  # the one input check of both engines
    options = resolved(model, options, schedule)
    problems = run_problems(duration_s, output_dt_s, options.dt_s if options.method == "rk4" else None)
    if problems:
        raise EngineError("; ".join(problems))
    if options.engine == "compiled":
        return compiled_run(model, schedule, duration_s, options, output_dt_s, progress)
    inputs = InputArrays(model, [schedule])
    t, Q = integrate(model, inputs, duration_s, options=options, output_dt_s=output_dt_s, progress=progress)
    return trace_from_states(model, inputs, t, Q[:, 0, :], {"dt_s": options.dt_s, "method": options.method, "engine": "numpy"})


def simulate_batch(
    vehicles,
    schedules,
    duration_s: float,
    *,
    options: AnalyticOptions = AnalyticOptions(),
    output_dt_s: float = 0.01,
    progress=None,
    workers: int | None = None,
) -> list[Trace]:
    """One trace per prepared ``(vehicle, schedule)``.

    Compiled: each run is one call into C, on ``workers`` threads (default:
    ``AGV_MJ_THREADS``, else the cores this process may use,
    :func:`agv_mj.formats.threads.threads`; ctypes releases the GIL). numpy: variants sharing one
    vehicle run as one vectorised batch, others one after another.
    """
    traces: list[Trace | None] = [None] * len(vehicles)
    groups: dict[int, list[int]] = {}
    reps: list = []
    for k, v in enumerate(prepare(v) for v in vehicles):
        for g, rep in enumerate(reps):
            if rep.spec == v.spec and rep.model == v.model:
                groups[g].append(k)
                break
        else:
            reps.append(v)
            groups[len(reps) - 1] = [k]
    models = {g: model_of(reps[g]) for g in groups}
    for g, idx in groups.items():
        for k in idx:
            models[g].vehicle.check_schedule(schedules[k])  # name checks before any run starts
    if options.engine == "compiled":
        jobs = [(models[g], resolved(models[g], options, schedules[k]), k) for g, idx in groups.items() for k in idx]
        for m in models.values():
            m.compiled  # noqa: B018 - built once, before the threads share it
        done = 0
        with ThreadPoolExecutor(max_workers=workers or threads()) as pool:
            futures = {pool.submit(compiled_run, m, schedules[k], duration_s, o, output_dt_s): k for m, o, k in jobs}
            for fut in as_completed(futures):
                traces[futures[fut]] = fut.result()
                done += 1
                if progress is not None:
                    progress(done / len(vehicles))
        return traces
    done = 0
    for g, idx in groups.items():
        model = models[g]
        inputs = InputArrays(model, [schedules[k] for k in idx])
        t, Q = integrate(model, inputs, duration_s, options=options, output_dt_s=output_dt_s)
        for b, k in enumerate(idx):
            traces[k] = trace_from_states(model, InputArrays(model, [schedules[k]]), t, Q[:, b, :])
        done += len(idx)
        if progress is not None:
            progress(done / len(vehicles))
    return traces
