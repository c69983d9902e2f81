"""The Python API: what the command line does, as functions (``docs/api.md``).

Every function takes a path, a shipped name (``agv-mj models``) or an
already loaded object; bad input raises :class:`agv_mj.errors.SpecError`
(``.problems``: one per field) or :class:`agv_mj.errors.EngineError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.formats.shipped import resolve
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import Trace
from agv_mj.formats.vehicle import VehicleSpec


def load_vehicle(path: str | Path) -> VehicleSpec:
    """A vehicle file (or a shipped vehicle's name), validated and converted to ISO 8855."""
    from agv_mj.vehicle.load import load_spec

    return load_spec(resolve(str(path), "models"))


def load_case(path: str | Path):
    """A comparison case file (or a shipped case's name)."""
    from agv_mj.compare.case import load_case as _load

    return _load(resolve(str(path), "compare"))


def _spec(vehicle) -> VehicleSpec:
    return vehicle if isinstance(vehicle, VehicleSpec) else load_vehicle(vehicle)


def simulate(
    vehicle,
    schedule: Schedule | None = None,
    *,
    engine: Literal["analytic", "mujoco"] = "analytic",
    duration_s: float | None = None,
    model: ModelOptions = ModelOptions(),
    analytic: AnalyticOptions = AnalyticOptions(),
    mujoco: MujocoOptions = MujocoOptions(),
    output_dt_s: float = 0.01,
) -> Trace:
    """Run a vehicle from rest on one engine; ``schedule`` defaults to the vehicle file's ``[inputs]``."""
    spec = _spec(vehicle)
    if engine == "analytic":
        from agv_mj.analytic.run import simulate as run

        return run(spec, schedule, duration_s=duration_s, options=analytic, model_options=model, output_dt_s=output_dt_s)
    if engine == "mujoco":
        from agv_mj.mujoco.simulator import simulate as run

        return run(spec, schedule, duration_s=duration_s, options=mujoco, model_options=model, output_dt_s=output_dt_s)
    raise ValueError(f"engine = {engine!r}: valid choices: analytic, mujoco")


def compare(case):
    """Run a comparison case on both engines: a ``Result`` with ``.ok``, ``.failures()``, ``.to_dict()``, both traces."""
    from agv_mj.compare.run import compare as run

    return run(case if not isinstance(case, (str, Path)) else load_case(case))


def build_mujoco(vehicle, *, mujoco: MujocoOptions = MujocoOptions(), model: ModelOptions = ModelOptions()):
    """The vehicle's ``mujoco.MjModel`` with the native wheel law (as the MuJoCo engine runs it)."""
    from agv_mj.mujoco.simulator import Simulator

    return Simulator(_spec(vehicle), options=mujoco, model_options=model).model


def mjcf(vehicle, *, mujoco: MujocoOptions = MujocoOptions(), model: ModelOptions = ModelOptions()) -> dict[str, str]:
    """The vehicle as MJCF files, Menagerie-style: ``{"<name>.xml": robot, "scene.xml": scene}``."""
    from agv_mj.mujoco.export import mjcf_files

    return mjcf_files(_spec(vehicle), mujoco, model_options=model)
