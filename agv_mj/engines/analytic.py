"""The analytic engine behind the engine interface: runs, batches and a plant on the compiled model."""

from __future__ import annotations

import numpy as np

from agv_mj.analytic import compiled, point
from agv_mj.analytic import run as analytic_run
from agv_mj.analytic.integrate import resolved
from agv_mj.engines.base import Measurement
from agv_mj.errors import EngineError
from agv_mj.formats.options import AnalyticOptions
from agv_mj.vehicle.prepared import PreparedVehicle

FZ_ROW, OMEGA_ROW = 3, 4  # compiled outputs: slip, F_lat, F_long, F_z, omega, ...


class AnalyticPlant:
    """The compiled analytic engine, one control period at a time.

    RK4 at ``dt_s``; ideal steering re-matches the wheels' spin on each change.

    The model, its C structure and one held input schedule are built once;
    each period only sets the held values and integrates.
    """

    name = "analytic"

    def __init__(self, vehicle: PreparedVehicle, options: AnalyticOptions = AnalyticOptions()):
        if not compiled.available():
            raise EngineError("tracking on the analytic engine needs its compiled library")
        self.model = model = analytic_run.model_of(vehicle)
        self.cm = model.compiled
        self.held = compiled.HeldSchedule(model)
        self.options = resolved(model, options)  # the step from the model's stability limit where none is given
        self.reset()

    def reset(self) -> None:
        self.q = self.model.initial_state()
        self.steer = np.zeros(self.model.n)
        self.current = np.zeros(self.model.n)
        self.t = 0.0

    def measure(self) -> Measurement:
        _, out = point.outputs(self.cm, self.q, self.steer, self.current)
        return Measurement(self.q.copy(), out[OMEGA_ROW].copy(), out[FZ_ROW].copy())

    def advance(self, steer: np.ndarray, current: np.ndarray, T: float) -> None:
        if np.any(steer != self.steer):
            self.q = point.steering_jump(self.cm, self.q, self.steer, steer)
        self.steer, self.current = steer.copy(), current.copy()
        self.held.hold(self.steer, self.current)
        _, Q = compiled.integrate(self.cm, self.held, T, self.options, T, q0=self.q)
        self.q = Q[-1].copy()
        self.t += T

    def configuration(self) -> None:
        return None


class AnalyticEngine:
    name = "analytic"
    Options = AnalyticOptions

    def simulate(self, vehicle, schedule=None, *, duration_s=None, options=None, output_dt_s=0.01, progress=None):
        return analytic_run.simulate(
            vehicle, schedule, duration_s=duration_s, options=options or AnalyticOptions(), output_dt_s=output_dt_s, progress=progress
        )

    def simulate_batch(self, vehicles, schedules, duration_s, *, options=None, output_dt_s=0.01, progress=None, workers=None):
        return analytic_run.simulate_batch(
            vehicles,
            schedules,
            duration_s,
            options=options or AnalyticOptions(),
            output_dt_s=output_dt_s,
            progress=progress,
            workers=workers,
        )

    def plant(self, vehicle, options=None) -> AnalyticPlant:
        return AnalyticPlant(vehicle, options or AnalyticOptions())

    def step_s(self, vehicle, options=None, schedule=None) -> float:
        return resolved(analytic_run.model_of(vehicle), options or AnalyticOptions(), schedule).dt_s

    def step_note(self, options, trace) -> None:
        """RK4's chosen step needs no note: it is as accurate as the model (the MuJoCo step is not)."""
        return None
