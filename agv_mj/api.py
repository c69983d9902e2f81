"""The Python API: what the command line does, as functions (``docs/api.md``).

Every function takes a path, a shipped name (``agv-mj models``) or an
already loaded object; bad input raises :class:`agv_mj.errors.SpecError`
(``.problems``: one per field) or :class:`agv_mj.errors.EngineError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from agv_mj import engines
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.formats.shipped import resolve
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import Trace
from agv_mj.formats.validate import revalidate
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle.prepared import PreparedVehicle
from agv_mj.vehicle.prepared import prepare as _prepare


def load_vehicle(path: str | Path) -> VehicleSpec:
    """A vehicle file (or a shipped vehicle's name), validated and converted to ISO 8855."""
    from agv_mj.vehicle.load import load_spec

    return load_spec(resolve(str(path), "models"))


def load_case(path: str | Path):
    """A comparison case file (or a shipped case's name)."""
    from agv_mj.compare.case import load_case as _load

    return _load(resolve(str(path), "compare"))


def prepare(vehicle, *, model: ModelOptions | None = None) -> PreparedVehicle:
    """A vehicle (path, shipped name, spec or prepared vehicle) prepared once under ``model``: hand it to every later call."""
    if model is not None:
        revalidate(model)
    if isinstance(vehicle, PreparedVehicle):
        return _prepare(vehicle, model)
    return _prepare(vehicle if isinstance(vehicle, VehicleSpec) else load_vehicle(vehicle), model)


def simulate(
    vehicle,
    schedule: Schedule | None = None,
    *,
    engine: str = "analytic",
    duration_s: float | None = None,
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """Run a vehicle from rest on one engine (``agv_mj.engines.NAMES``); ``schedule`` defaults to the vehicle file's ``[inputs]``.

    ``progress``: called with the fraction done as the run goes.
    """
    return engines.simulate(
        prepare(vehicle, model=model),
        schedule,
        engine=engine,
        analytic=analytic,
        mujoco=mujoco,
        duration_s=duration_s,
        output_dt_s=output_dt_s,
        progress=progress,
    )


def compare(case):
    """Run a comparison case on both engines: a ``Result`` with ``.ok``, ``.failures()``, ``.to_dict()``, both traces."""
    from agv_mj.compare.run import compare as run

    return run(case if not isinstance(case, (str, Path)) else load_case(case))


def build_mujoco(vehicle, *, mujoco: MujocoOptions | None = None, model: ModelOptions | None = None):
    """The vehicle's ``mujoco.MjModel`` with the native wheel law (as the MuJoCo engine runs it)."""
    from agv_mj.mujoco.simulator import Simulator

    return Simulator(prepare(vehicle, model=model), options=mujoco or MujocoOptions()).model


def mjcf(
    vehicle, *, mujoco: MujocoOptions | None = None, model: ModelOptions | None = None, force_law: Literal["plugin", "none"] = "plugin"
) -> dict[str, str]:
    """The vehicle as MJCF files, Menagerie-style: ``{"<name>.xml": robot, "scene.xml": scene}``."""
    from agv_mj.mujoco.export import mjcf_files

    return mjcf_files(prepare(vehicle, model=model), mujoco or MujocoOptions(), force_law=force_law)


def derive_equations(vehicle, *, model: ModelOptions | None = None):
    """The vehicle's equations of motion derived symbolically (``agv-mj equations``; ``docs/equations.md``).

    Returns a :class:`agv_mj.equations.records.Derivation`: ``.steps`` (the
    thesis's chapter-4 steps, each equation with its label), ``.A``, ``.B``,
    ``.D`` (``A a_Q = B + D``), ``.values`` (the parameters' numbers),
    ``.tally`` (Table 4.2). :class:`agv_mj.equations.generate.GeneratedModel`
    turns it into code, :mod:`agv_mj.equations.render` prints it.
    """
    from agv_mj.equations.derive import derive

    return derive(prepare(vehicle, model=model))
