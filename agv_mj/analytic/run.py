"""Runs of the analytic engine: one vehicle from rest to a trace, and batches of variants."""

from __future__ import annotations

import numpy as np

from agv_mj.formats.options import AnalyticOptions, ModelOptions
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import UNIT_COLUMNS, Trace
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.analytic.integrate import InputArrays, integrate, resolved
from agv_mj.analytic.model import IP, IPHI, IR, ITH, IU, IV, IX, IY, Model
from agv_mj.vehicle.load import run_inputs


def trace_from_states(model: Model, inputs: InputArrays, t: np.ndarray, Q: np.ndarray, meta: dict | None = None) -> Trace:
    """Evaluate the wheel quantities of the model at the sampled states ``Q`` (``(k, nstate)``)."""
    body = {"X_m": Q[:, IX], "Y_m": Q[:, IY], "yaw_rad": Q[:, ITH], "roll_rad": Q[:, IPHI], "u_mps": Q[:, IU], "v_mps": Q[:, IV], "p_radps": Q[:, IP], "r_radps": Q[:, IR]}
    per = {c: np.zeros((len(t), model.n)) for c in UNIT_COLUMNS}
    for j, tj in enumerate(t):
        steer, current, volt = inputs.at(float(tj))
        _, w, fo, F_z = model.evaluate(Q[j : j + 1], steer, current, volt)
        per["slip_rad"][j] = fo["alpha"][0]
        per["F_lat_N"][j] = fo["F_n"][0]
        per["F_long_N"][j] = fo["F_ground_long"][0]
        per["F_z_N"][j] = F_z[0]
        per["omega_radps"][j] = fo["omega"][0]
        per["steer_rad"][j] = w["psi"][0]
        per["current_A"][j] = fo["current"][0]
    return Trace.from_arrays(t, body, per, model.names, "analytic", meta)


def simulate(
    spec: VehicleSpec,
    schedule: Schedule | None = None,
    *,
    duration_s: float | None = None,
    options: AnalyticOptions = AnalyticOptions(),
    model_options: ModelOptions = ModelOptions(),
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """Run one vehicle from rest; returns a :class:`~agv_mj.formats.trace.Trace`.

    ``schedule`` defaults to the spec's own ``[inputs]`` (all inputs 0 when it
    has none); ``duration_s`` to the schedule's.
    """
    schedule, duration_s = run_inputs(spec, schedule, duration_s)
    model = Model(spec, options=model_options)
    options = resolved(model, options)
    inputs = InputArrays(model, [schedule])
    t, Q = integrate(model, inputs, duration_s, options=options, output_dt_s=output_dt_s, progress=progress)
    return trace_from_states(model, inputs, t, Q[:, 0, :], {"dt_s": options.dt_s, "method": options.method})


def simulate_batch(specs, schedules, duration_s: float, *, options: AnalyticOptions = AnalyticOptions(), model_options: ModelOptions = ModelOptions(), output_dt_s: float = 0.01, progress=None) -> list[Trace]:
    """Variants sharing one vehicle run as one batch; others one after another."""
    traces: list[Trace | None] = [None] * len(specs)
    groups: dict[int, list[int]] = {}
    reps: list[VehicleSpec] = []
    for k, s in enumerate(specs):
        for g, rep in enumerate(reps):
            if rep == s:
                groups[g].append(k)
                break
        else:
            reps.append(s)
            groups[len(reps) - 1] = [k]
    done = 0
    for g, idx in groups.items():
        model = Model(reps[g], options=model_options)
        inputs = InputArrays(model, [schedules[k] for k in idx])
        t, Q = integrate(model, inputs, duration_s, options=options, output_dt_s=output_dt_s)
        for b, k in enumerate(idx):
            traces[k] = trace_from_states(model, InputArrays(model, [schedules[k]]), t, Q[:, b, :])
        done += len(idx)
        if progress is not None:
            progress(done / len(specs))
    return traces
