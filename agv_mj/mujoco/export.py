"""The generated model as MJCF files for MuJoCo's own tools, in MuJoCo Menagerie's layout.

``<name>.xml`` is the vehicle (default classes, materials, sensors, actuators,
the ``home`` keyframe, the wheel-law instance); ``scene.xml`` includes it and
adds the floor and a light, after the vehicle, as the engine's in-memory model
has them. Numbers are written at full precision (17 digits), so loading
``scene.xml`` gives the engine's model exactly (a test steps both, bit for bit).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
from typing import Literal

import mujoco

from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco.build import add_scene, resolved, robot_spec
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

SCENE = "scene.xml"


@contextlib.contextmanager
def full_precision():
    """MuJoCo's XML writer at 17 significant digits instead of 6 (its own tests do the same), restored after."""
    lib = ctypes.CDLL(os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
    get, put = getattr(lib, "_mjPRIVATE__get_xml_precision", None), getattr(lib, "_mjPRIVATE__set_xml_precision", None)
    if get is None or put is None:
        yield False
        return
    before = get()
    put(17)
    try:
        yield True
    finally:
        put(before)


def _xml(spec: mujoco.MjSpec) -> str:
    spec.compile()
    with full_precision():
        return spec.to_xml()


def mjcf_files(
    vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions(), *, force_law: Literal["plugin", "none"] = "plugin"
) -> dict[str, str]:
    """``{"<name>.xml": vehicle, "scene.xml": scene}``.

    ``force_law = "plugin"`` declares the native wheel-law instance (with
    agv-mj installed, ``import mujoco`` registers the plugin); ``"none"``
    writes the bare model that loads in stock MuJoCo (its comment names the
    law it needs).
    """
    vehicle = prepare(vehicle)
    options = resolved(vehicle, options)
    robot = robot_spec(vehicle, options, law=force_law)
    name = f"{robot.modelname}.xml"
    scene = mujoco.MjSpec()
    scene.modelname = f"{robot.modelname}_scene"
    scene.compiler.degree = False
    add_scene(scene, options)
    text = _xml(scene)
    # The vehicle file carries the compiler and option settings; the scene includes it first.
    text = re.sub(r"\n\s*<compiler [^>]*/>", "", text, count=1)
    text = text.replace(f'<mujoco model="{scene.modelname}">', f'<mujoco model="{scene.modelname}">\n  <include file="{name}"/>', 1)
    return {name: _xml(robot), SCENE: text}


def mjcf(vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions(), *, force_law: Literal["plugin", "none"] = "plugin") -> str:
    """The vehicle file's MJCF text (see :func:`mjcf_files` for the scene)."""
    files = mjcf_files(vehicle, options, force_law=force_law)
    return next(text for name, text in files.items() if name != SCENE)
