"""The engines by name: the one place an engine is selected (:func:`get`), and the calls every caller makes.

Options travel under one keyword scheme everywhere: ``model=`` (the physics
shared by both engines, :class:`~agv_mj.formats.options.ModelOptions`, which
prepares the vehicle), ``analytic=`` and ``mujoco=`` (each engine's own); a
call hands the engine it selects its own options and nothing else.
"""

from __future__ import annotations

from agv_mj.engines.analytic import AnalyticEngine
from agv_mj.engines.base import Engine, Measurement, Plant, trace_columns
from agv_mj.engines.mujoco import MujocoEngine
from agv_mj.errors import EngineError
from agv_mj.formats.options import ENGINE_NAMES, AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.formats.trace import Trace
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

REGISTRY: dict[str, Engine] = {e.name: e for e in (AnalyticEngine(), MujocoEngine())}
NAMES = ENGINE_NAMES
assert tuple(REGISTRY) == NAMES, "formats.options.ENGINE_NAMES names the registered engines"

__all__ = [
    "NAMES",
    "REGISTRY",
    "Engine",
    "Measurement",
    "Plant",
    "get",
    "options_of",
    "plant",
    "prepare",
    "simulate",
    "simulate_batch",
    "step_s",
    "trace_columns",
]


def get(name: str) -> Engine:
    """The engine called ``name`` (:data:`NAMES`)."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise EngineError(f"engine = {name!r}: valid choices: {', '.join(NAMES)}") from None


def options_of(engine: Engine, *, analytic: AnalyticOptions | None = None, mujoco: MujocoOptions | None = None):
    """The options ``engine`` takes out of the keyword scheme (its own, by its name)."""
    given = {"analytic": analytic, "mujoco": mujoco}[engine.name]
    return given if given is not None else engine.Options()


def simulate(
    vehicle,
    schedule=None,
    *,
    engine: str = "analytic",
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
    duration_s: float | None = None,
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """One run from rest on the engine called ``engine``."""
    e = get(engine)
    return e.simulate(
        prepare(vehicle, model),
        schedule,
        duration_s=duration_s,
        options=options_of(e, analytic=analytic, mujoco=mujoco),
        output_dt_s=output_dt_s,
        progress=progress,
    )


def simulate_batch(
    vehicles,
    schedules,
    duration_s: float,
    *,
    engine: str = "analytic",
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
    output_dt_s: float = 0.01,
    progress=None,
    workers: int | None = None,
) -> list[Trace]:
    """One trace per ``(vehicle, schedule)`` on the engine called ``engine``."""
    e = get(engine)
    vs = [prepare(v, model) for v in vehicles]
    return e.simulate_batch(
        vs,
        schedules,
        duration_s,
        options=options_of(e, analytic=analytic, mujoco=mujoco),
        output_dt_s=output_dt_s,
        progress=progress,
        workers=workers,
    )


def plant(
    vehicle,
    *,
    engine: str = "analytic",
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
) -> Plant:
    """The engine called ``engine`` as a plant for a controller."""
    e = get(engine)
    return e.plant(prepare(vehicle, model), options_of(e, analytic=analytic, mujoco=mujoco))


def step_s(
    vehicle,
    *,
    engine: str,
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
    schedule=None,
) -> float:
    """The step the engine called ``engine`` integrates ``vehicle`` at (under ``schedule``: one or a list; its brakes count)."""
    e = get(engine)
    return e.step_s(prepare(vehicle, model), options_of(e, analytic=analytic, mujoco=mujoco), schedule)


def is_prepared(vehicle) -> bool:
    return isinstance(vehicle, PreparedVehicle)
