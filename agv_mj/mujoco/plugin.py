"""Locate and load the native wheel-law plugin (``agv_mj.wheel_law``) once per process.

The library is built from ``agv_mj/native/wheel_law.c`` by the package's
build backend (scikit-build-core + CMake, ``CMakeLists.txt``) against the
mujoco wheel's headers and ``libmujoco.so.4.0.0`` and installed as
``agv_mj/_native/libagv_mj_wheel_law.so``.
MuJoCo treats a second library registering the same plugin name as a fatal
error, so :func:`load` checks whether the plugin is already registered (by
compiling a one-body model that uses it) before loading anything.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from agv_mj import libraries
from agv_mj.errors import EngineError

PLUGIN_NAME = "agv_mj.wheel_law"
LIBRARY = "libagv_mj_wheel_law.so"
ENV_VAR = "AGV_MJ_PLUGIN"

_loaded: Path | None = None


def library_path() -> Path | None:
    """The built library: ``$AGV_MJ_PLUGIN``, else ``agv_mj/_native/`` in this package or on ``sys.path``."""
    return libraries.library_path(LIBRARY, ENV_VAR)


def registered() -> bool:
    """Whether a plugin named ``agv_mj.wheel_law`` is registered in this process.

    Compiles a one-wheel model with an instance: MuJoCo refuses an unknown plugin.
    """
    s = mujoco.MjSpec()
    b = s.worldbody.add_body(name="w")
    b.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE)
    b.add_geom(size=[0.1, 0, 0])
    s.activate_plugin(PLUGIN_NAME)
    p = s.add_plugin(name="probe", plugin_name=PLUGIN_NAME, active=True)
    p.config = {
        "cornering": "0",
        "k_cn": "0",
        "k1": "0",
        "k2": "0",
        "tau_slip": "1",
        "fz": "0",
        "load": "prescribed",
        "v_eps": "0.05",
        "regularisation": "compact",
    }  # one wheel
    b.plugin.name = "probe"
    b.plugin.active = True
    try:
        s.compile()
        return True
    except Exception:
        return False


def built_for(path: Path) -> str | None:
    """The mujoco version the library was built against (``mujoco_version.txt`` beside it), if recorded."""
    f = path.parent / "mujoco_version.txt"
    return f.read_text().strip() if f.exists() else None


def load() -> Path | None:
    """Load the library if the plugin is not registered yet; returns its path (None if it was already there).

    The library links ``libmujoco.so.<version>`` of the mujoco it was built
    with: another installed mujoco is refused with the fix, not left to the
    dynamic loader.
    """
    global _loaded
    if _loaded is not None or registered():
        return _loaded
    path = library_path()
    if path is None or not path.exists():
        raise EngineError(
            f"the native wheel-law plugin {LIBRARY} is not built: reinstall agv-mj (pip install -e .) so its build backend compiles it, "
            f"or set {ENV_VAR} to the library; meanwhile --force-law python uses the Python callback"
        )
    want = built_for(path)
    if want is not None and want != mujoco.__version__:
        raise EngineError(
            f"{path} was built for mujoco {want}, but mujoco {mujoco.__version__} is installed: install "
            f"mujoco=={want}, or reinstall agv-mj to rebuild it"
        )
    mujoco.mj_loadPluginLibrary(str(path))
    _loaded = path
    return path


def register() -> None:
    """The ``mujoco.plugins`` entry point: called by ``import mujoco`` (mujoco >= 4.0), so generated models open in any MuJoCo tool.

    Quiet when the library is not built (an unbuilt source checkout); a
    version mismatch raises, which mujoco reports as a warning.
    """
    path = library_path()
    if path is None or not path.exists():
        return
    load()
