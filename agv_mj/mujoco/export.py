"""The generated model as MJCF text, for MuJoCo's own tools."""

from __future__ import annotations

from typing import Literal

from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.mujoco import plugin
from agv_mj.mujoco.build import add_wheel_law_plugin, build_spec, resolved
from agv_mj.mujoco.law import law_parameters


def mjcf(vspec: VehicleSpec, options: MujocoOptions = MujocoOptions(), *, force_law: Literal["plugin", "none"] = "plugin", model_options: ModelOptions = ModelOptions()) -> str:
    """MJCF text of the generated model.

    ``force_law = "plugin"`` declares the native wheel-law instance (load the
    plugin library before loading the file); ``"none"`` writes the bare model
    that loads in stock MuJoCo (its comment names the law it needs).
    """
    options = resolved(vspec, options, model_options)
    s = build_spec(vspec, options, model_options)
    if force_law == "plugin":
        plugin.load()
        params = law_parameters(vspec, options.timestep_s, options.tau_slip_s, model_options)
        add_wheel_law_plugin(s, vspec, params, load=options.load, v_eps_mps=model_options.v_eps_mps, regularisation=model_options.regularisation)
    s.compile()
    return s.to_xml()
