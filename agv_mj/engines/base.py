"""What every engine offers: the small surface the API, the CLI, sweeps, tracking and compare use.

An engine takes a :class:`~agv_mj.vehicle.prepared.PreparedVehicle` (built
once at the entry point) and its own options, and

* ``simulate``: runs a schedule from rest to a :class:`~agv_mj.formats.trace.Trace`
  (the same columns on every engine, :func:`trace_columns`);
* ``simulate_batch``: many ``(vehicle, schedule)`` runs at once;
* ``plant``: a :class:`Plant` a controller steps one control period at a time;
* ``step_s``: the integration step it will use for a vehicle (given, or chosen
  from the vehicle's stability limit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import BODY_COLUMNS, UNIT_COLUMNS, Trace
from agv_mj.vehicle.prepared import PreparedVehicle


@dataclass
class Measurement:
    """What a controller reads from a plant: the state in the analytic model's layout and the wheel spins [rad/s]."""

    q: np.ndarray
    omega: np.ndarray
    F_z: np.ndarray | None = None  # the normal loads [N] the engine's wheel law uses at this state


class Plant(Protocol):
    """An engine held between control periods."""

    name: str
    t: float

    def measure(self) -> Measurement: ...

    def reset(self) -> None:
        """Back to rest at the origin, time 0 (the compiled model kept)."""

    def advance(self, steer: np.ndarray, current: np.ndarray, T: float) -> None:
        """Hold steering angles and currents ``(n,)`` for ``T`` seconds."""

    def configuration(self) -> np.ndarray | None:
        """The engine's own configuration vector (MuJoCo's ``qpos``), or None."""


class Engine(Protocol):
    name: str
    Options: type

    def simulate(
        self,
        vehicle: PreparedVehicle,
        schedule: Schedule | None = None,
        *,
        duration_s: float | None = None,
        options=None,
        output_dt_s: float = 0.01,
        progress=None,
    ) -> Trace: ...

    def simulate_batch(
        self, vehicles, schedules, duration_s: float, *, options=None, output_dt_s: float = 0.01, progress=None, workers: int | None = None
    ) -> list[Trace]: ...

    def plant(self, vehicle: PreparedVehicle, options=None) -> Plant: ...

    def step_s(self, vehicle: PreparedVehicle, options=None, schedule=None) -> float: ...

    def step_note(self, options, trace: Trace) -> str | None:
        """A line for the user on the step a run used (chosen for them), or None."""


def trace_columns(vehicle: PreparedVehicle) -> list[str]:
    """The columns of every engine's trace of ``vehicle``."""
    return list(BODY_COLUMNS) + [f"{u}.{c}" for u in vehicle.names for c in UNIT_COLUMNS]
