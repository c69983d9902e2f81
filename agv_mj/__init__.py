"""agv-mj: the analytic AGV dynamics of a 1996 thesis, and the same vehicle in MuJoCo.

Importing the package has no side effects: the functions below import what
they need when called (``docs/api.md``)::

    import agv_mj
    spec = agv_mj.load_vehicle("concic3")              # a path or a shipped name
    trace = agv_mj.simulate(spec, engine="mujoco")     # Trace: trace["u_mps"], .to_pandas()
    result = agv_mj.compare("concic3_4A")              # result.ok, result.to_dict()
"""

from agv_mj.version import __version__

_API = ("load_vehicle", "load_case", "prepare", "simulate", "compare", "build_mujoco", "mjcf", "derive_equations")
_TYPES = {
    "Schedule": "agv_mj.formats.signals",
    "Signal": "agv_mj.formats.signals",
    "Trace": "agv_mj.formats.trace",
    "VehicleSpec": "agv_mj.formats.vehicle",
    "ModelOptions": "agv_mj.formats.options",
    "AnalyticOptions": "agv_mj.formats.options",
    "MujocoOptions": "agv_mj.formats.options",
    "PreparedVehicle": "agv_mj.vehicle.prepared",
    "SpecError": "agv_mj.errors",
    "EngineError": "agv_mj.errors",
}

__all__ = ["__version__", *_API, *_TYPES]


def __getattr__(name: str):
    import importlib

    if name == "compare":  # the subpackage itself, callable (see agv_mj/compare/__init__.py)
        return importlib.import_module("agv_mj.compare")
    if name in _API:
        return getattr(importlib.import_module("agv_mj.api"), name)
    if name in _TYPES:
        return getattr(importlib.import_module(_TYPES[name]), name)
    raise AttributeError(f"module 'agv_mj' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
