"""A vehicle prepared once: the spec under its model options, with every derived constant.

Built at the entry point (:func:`prepare`) and handed down to both engines,
the MuJoCo builder, the plants, ``compare``, ``studies`` and ``view``; what
it derives (the per-unit arrays, the mass layout, the static loads and the
load-transfer matrix, the law's constants, the stiffest low-speed rate and
the steps chosen from it) is computed on first use and kept, so nothing
below the entry point rebuilds it. The input check of both engines lives
here too (:meth:`PreparedVehicle.check_schedule`).
"""

from __future__ import annotations

import threading
from functools import cached_property

import numpy as np

from agv_mj.errors import SpecError
from agv_mj.formats.options import ModelOptions
from agv_mj.formats.signals import Schedule
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle import loads, stability
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.load import check_inputs_for


class PreparedVehicle:
    """``spec`` under ``model`` options; every derived quantity lazily computed, then cached.

    Two prepared vehicles of equal spec and options are interchangeable;
    the object itself is never changed after construction. Options built in
    Python are checked where they enter (the API, the MuJoCo engine), not here:
    the analytic engine takes values beyond the declared bounds for limit studies.
    """

    def __init__(self, spec: VehicleSpec, model: ModelOptions = ModelOptions()):
        self.spec, self.model = spec, model
        self._memo: dict = {}
        self._lock = threading.Lock()

    def memo(self, key: str, build):
        """An object an engine derives from this vehicle (its model, say), built by ``build()`` once and kept."""
        with self._lock:
            if key not in self._memo:
                self._memo[key] = build()
            return self._memo[key]

    def __repr__(self) -> str:
        return f"PreparedVehicle({self.spec.name!r}, {self.model!r})"

    @property
    def names(self) -> list[str]:
        return [u.name for u in self.spec.units]

    @property
    def n(self) -> int:
        return len(self.spec.units)

    @cached_property
    def arrays(self) -> VehicleArrays:
        """The per-unit and body constants both engines use (mass layout and static loads included)."""
        return VehicleArrays(self.spec, self.model)

    @property
    def layout(self):
        return self.arrays.layout

    @property
    def dynamic_loads(self) -> bool:
        return self.spec.load.model == "dynamic"

    @cached_property
    def transfer_matrix(self) -> np.ndarray | None:
        """App. C's load-transfer matrix (dynamic loads), else None."""
        return loads.transfer_matrix(self.spec) if self.dynamic_loads else None

    @cached_property
    def law_constants(self) -> dict[str, np.ndarray]:
        """The wheel law's per-unit constants (spec order): cornering stiffness, caster Coulomb coefficient, rolling resistance, static
        loads.
        """
        a = self.arrays
        return {
            "cornering": a.C_alpha,
            "k_cn": a.k_cn,
            "mu": a.mu,
            "mf_c": a.mf_C,
            "mf_e": a.mf_E,
            "c_kappa": a.C_kappa,
            "mf_x": a.mf_x,  # (n, 10): written row by row
            "k1": a.k1,
            "k2": a.k2,
            "fz": a.F_static,
        }

    @cached_property
    def stiffest_rate(self) -> float:
        """Largest decay rate [1/s] of the linearised damping at standstill (:func:`agv_mj.vehicle.stability.stiffest_rate`)."""
        return stability.stiffest_rate(self.arrays, self.model)

    def rate_for(self, schedule) -> float:
        """The stiffest rate with the brakes of ``schedule`` (one, a list, or None): their largest torques damp the spins at rest."""
        schedules = [s for s in (schedule if isinstance(schedule, (list, tuple)) else [schedule]) if s is not None and s.brake_Nm]
        if not schedules:
            return self.stiffest_rate
        peaks = np.array([max((s.brake_Nm[u].peak() for s in schedules if u in s.brake_Nm), default=0.0) for u in self.names])
        return max(self.stiffest_rate, stability.stiffest_rate(self.arrays, self.model, peaks))

    def stable_step(self, limit: float, schedule: Schedule | None = None) -> float:
        """The longest of 0.5 ms, 0.25 ms, ... with ``dt * rate <= limit``."""
        return stability.auto_step(self.rate_for(schedule), limit)

    def step_problem(self, dt_s: float, limit: float, what: str, schedule: Schedule | None = None) -> str | None:
        """The problem with a given step beyond the stability limit (a message with the fix), or None."""
        return stability.check_step(dt_s, self.rate_for(schedule), limit, what)

    def check_schedule(self, schedule: Schedule, *, file: str | None = None, prefix: str = "inputs") -> None:
        """The one input check of both engines: every input names a unit that can take it (a current or
        voltage a driven unit, a steering angle a steered one; voltage needs the motor's data; not both
        current and voltage). Raises :class:`SpecError`, one line per problem."""
        problems = check_inputs_for(self.spec, schedule, file or "schedule", prefix)
        if problems:
            raise SpecError(problems)


def prepare(vehicle, model: ModelOptions | None = None) -> PreparedVehicle:
    """``vehicle`` (a spec or a prepared vehicle) prepared under ``model`` (default: its own, else the defaults).

    A prepared vehicle under the same options is returned as it is (its caches kept).
    """
    if isinstance(vehicle, PreparedVehicle):
        if model is None or model == vehicle.model:
            return vehicle
        return PreparedVehicle(vehicle.spec, model)
    if not isinstance(vehicle, VehicleSpec):
        raise TypeError(f"a VehicleSpec or PreparedVehicle, not {type(vehicle).__name__}")
    return PreparedVehicle(vehicle, model or ModelOptions())
