"""Running a vehicle in MuJoCo: the compiled model, its wheel law, inputs, and the trace.

:class:`Simulator` compiles the spec (:mod:`agv_mj.mujoco.build`) with the
wheel law as the native plugin (default; per model, no global state) or as
the Python reference callback (:mod:`agv_mj.mujoco.law`), maps the input
schedule to the actuators, steps, and samples the same trace columns as the
analytic engine.
"""

from __future__ import annotations

import contextlib

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.validate import revalidate
from agv_mj.formats.options import ModelOptions, MujocoOptions, run_problems
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import Trace
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.mujoco import plugin
from agv_mj.mujoco.build import HOME, LAW_INSTANCE, add_wheel_law_plugin, axis_angle_quat, build_spec, check_wheels_touch, resolved, voltage_drive
from agv_mj.mujoco.law import WheelLaw, installed, law_parameters
from agv_mj.mujoco.runner import captured_warnings, run_compiled, run_reference
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.load import run_inputs
from agv_mj.vehicle.mass import wheel_offset_3d


class Simulator:
    """A spec compiled for MuJoCo, with its wheel law and input mapping.

    ``force_law``: ``plugin`` (the native ``agv_mj.wheel_law``, per model, no
    global callback) or ``python`` (the reference :class:`WheelLaw` as
    ``mjcb_passive``). Both compute the same law; the twin tests hold them equal.
    """

    def __init__(self, vspec: VehicleSpec, *, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions(), voltage_units=()):
        revalidate(options)
        revalidate(model_options)
        options = resolved(vspec, options, model_options)
        mspec = build_spec(vspec, options, model_options)
        if voltage_units:
            voltage_drive(mspec, vspec, voltage_units)
        self.force_law = force_law = options.force_law
        if force_law == "plugin":
            plugin.load()
            params = law_parameters(vspec, options.timestep_s, options.tau_slip_s, model_options)
            add_wheel_law_plugin(mspec, vspec, params, load=options.load, v_eps_mps=model_options.v_eps_mps, regularisation=model_options.regularisation)
        self.model = m = mspec.compile()
        check_wheels_touch(m, vspec)
        self.spec, self.options, self.model_options = vspec, options, model_options
        self.arr = arr = VehicleArrays(vspec, model_options)
        self.law = WheelLaw(vspec, m, options, model_options)
        self.plugin_state = None
        if np.any(np.diff(self.law.wheel_body) <= 0):
            raise EngineError("internal: the wheel bodies are not in the units' order; the plugin's per-wheel attributes would not match")
        if force_law == "plugin":
            k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, LAW_INSTANCE)
            self.plugin_state = m.plugin_stateadr[k] + np.arange(len(vspec.units))
        act = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, s)  # noqa: E731
        self.drive_act = {u.name: act(f"{u.name}_drive") for u in vspec.units if u.driven}
        self.steer_act = {u.name: act(f"{u.name}_steer") for i, u in enumerate(vspec.units) if u.steered and arr.has_state[i]}
        # Ideal steering: the fork is turned to the commanded angle about its steering axis.
        self.ideal_fork = {
            u.name: (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{u.name}_fork"), wheel_offset_3d(u)[1]) for i, u in enumerate(vspec.units) if arr.is_ideal[i]
        }
        jnt = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s)  # noqa: E731
        self.swivel_qpos = {u.name: m.jnt_qposadr[jnt(f"{u.name}_steer")] for i, u in enumerate(vspec.units) if u.kind == "caster" and arr.has_state[i]}
        self.voltage_units = tuple(voltage_units)
        self.home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, HOME)
        self.sensor_columns = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, k): slice(m.sensor_adr[k], m.sensor_adr[k] + m.sensor_dim[k]) for k in range(m.nsensor)}
        full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.plugin_offset = mujoco.mj_stateSize(m, full & (int(mujoco.mjtState.mjSTATE_PLUGIN) - 1))
        self.meta = {"dt_s": options.timestep_s, "tau_slip_s": self.law.tau_slip_s, "base": options.base, "load": options.load, "force_law": options.force_law}

    def initial_data(self) -> mujoco.MjData:
        try:
            d = mujoco.MjData(self.model)
        except ValueError as e:  # a plugin instance refused its configuration
            raise EngineError(f"{self.spec.source}: the MuJoCo model cannot be initialised: {e}") from None
        mujoco.mj_resetDataKeyframe(self.model, d, self.home)  # the casters at their initial angles
        mujoco.mj_forward(self.model, d)
        return d

    def controls(self, schedule: Schedule, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every control at the times ``t`` (``(K,)``): actuator controls ``(K, nu)`` and ideal steering angles ``(K, n_ideal)``."""
        ctrl = np.zeros((len(t), self.model.nu))
        for name, a in self.drive_act.items():
            sig = schedule.voltage_V.get(name) if name in self.voltage_units else schedule.current_A.get(name)
            if sig is not None:
                ctrl[:, a] = sig(t)
        for name, a in self.steer_act.items():
            sig = schedule.steer_rad.get(name)
            if sig is not None:
                ctrl[:, a] = sig(t)
        ideal = np.zeros((len(t), len(self.ideal_fork)))
        for i, name in enumerate(self.ideal_fork):
            sig = schedule.steer_rad.get(name)
            if sig is not None:
                ideal[:, i] = sig(t)
        return ctrl, ideal

    def set_ideal(self, m: mujoco.MjModel, angles: np.ndarray) -> None:
        """Turn each ideally steered fork of ``m`` to its angle (quasi-static: the steering rate plays no part)."""
        for (body, axis), a in zip(self.ideal_fork.values(), angles):
            m.body_quat[body] = axis_angle_quat(axis, float(a))

    def currents(self, ctrl: np.ndarray, spin: np.ndarray) -> np.ndarray:
        """Motor currents ``(k, n)`` from controls ``(k, nu)`` and wheel spins ``(k, n)`` (voltage drive: ``(V - k_e N omega) / R_a``)."""
        cur = np.zeros(spin.shape)
        for i, u in enumerate(self.spec.units):
            if u.driven:
                c = ctrl[:, self.drive_act[u.name]]
                if u.name in self.voltage_units:
                    mot = u.motor
                    c = (c - mot.back_emf_Vs_per_rad * mot.gear_ratio * spin[:, i]) / mot.resistance_ohm
                cur[:, i] = c
        return cur

    def loads(self, d: mujoco.MjData) -> np.ndarray:
        """The normal loads the law uses at this state (the plugin's cache, or the Python law's)."""
        return d.plugin_state[self.plugin_state].copy() if self.plugin_state is not None else self.law.F_z.copy()

    def stepping(self):
        """Context for stepping: the Python callback installed, or nothing for the plugin."""
        return installed(self.law) if self.force_law == "python" else contextlib.nullcontext()

    def step(self, d: mujoco.MjData) -> None:
        mujoco.mj_step(self.model, d)
        if self.force_law == "python":
            self.law.update_loads(d)

    def run(self, schedule: Schedule, duration_s: float, *, output_dt_s: float = 0.01, progress=None, reference: bool = False) -> Trace:
        """Step from rest for ``duration_s``: in compiled chunks (the plugin law), else (or ``reference``) one step at a time.

        MuJoCo's warnings are caught (not written to ``MUJOCO_LOG.TXT``); one
        that makes the run meaningless stops it with an error.
        """
        with captured_warnings():
            if self.force_law == "plugin" and not reference:
                return run_compiled(self, schedule, duration_s, output_dt_s=output_dt_s, progress=progress)
            return run_reference(self, schedule, duration_s, output_dt_s=output_dt_s, progress=progress)


def simulate(
    vspec: VehicleSpec,
    schedule: Schedule | None = None,
    *,
    duration_s: float | None = None,
    options: MujocoOptions = MujocoOptions(),
    model_options: ModelOptions = ModelOptions(),
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """Run ``vspec`` in MuJoCo from rest; the same trace schema as :func:`agv_mj.analytic.run.simulate`."""
    schedule, duration_s = run_inputs(vspec, schedule, duration_s)
    names = {u.name for u in vspec.units}
    for group in ("current_A", "voltage_V", "steer_rad"):
        for n in getattr(schedule, group):
            if n not in names:
                raise EngineError(f"inputs.{group}.{n}: no unit of that name; units: {', '.join(sorted(names))}")
    step = resolved(vspec, options, model_options).timestep_s
    problems = run_problems(duration_s, output_dt_s, step, step_divides=True)
    if problems:
        raise EngineError("; ".join(problems))
    sim = Simulator(vspec, options=options, model_options=model_options, voltage_units=tuple(schedule.voltage_V))
    return sim.run(schedule, duration_s, output_dt_s=output_dt_s, progress=progress)
