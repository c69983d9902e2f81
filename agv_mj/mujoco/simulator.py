"""Running a vehicle in MuJoCo: the compiled model, its wheel law, inputs, and the trace.

:class:`Simulator` compiles a prepared vehicle (:mod:`agv_mj.mujoco.build`)
with the wheel law as the native plugin (default; per model, no global state)
or as the Python reference callback (:mod:`agv_mj.mujoco.law`), maps the
input schedule to the actuators, and hands the runner
(:mod:`agv_mj.mujoco.runner`) what it needs as records: the controls, the
ideal forks, the readout of the trace.
"""

from __future__ import annotations

import contextlib

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions, run_problems
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import Trace
from agv_mj.formats.validate import revalidate
from agv_mj.mujoco.build import LAW_INSTANCE, axis_angle_quat, build_spec, check_wheels_touch, resolved, voltage_drive
from agv_mj.mujoco.law import LawConstants, WheelIds, WheelLaw, installed
from agv_mj.mujoco.native_run import quiet_timers
from agv_mj.mujoco.readout import Readout
from agv_mj.mujoco.runner import Controls, Sampling, captured_warnings, check_warnings, run_compiled, run_reference
from agv_mj.mujoco.sensors import HOME
from agv_mj.vehicle import stability
from agv_mj.vehicle.load import run_inputs
from agv_mj.vehicle.mass import wheel_offset_3d
from agv_mj.vehicle.prepared import PreparedVehicle, prepare


class IdealForks:
    """The ideally steered forks of a model: each turned to its commanded angle about its steering axis (quasi-static)."""

    def __init__(self, model: mujoco.MjModel, vehicle: PreparedVehicle):
        arr = vehicle.arrays
        self.names = [u.name for i, u in enumerate(vehicle.spec.units) if arr.is_ideal[i]]
        units = [u for i, u in enumerate(vehicle.spec.units) if arr.is_ideal[i]]
        self.bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{u.name}_fork") for u in units]
        self.axes = [wheel_offset_3d(u)[1] for u in units]

    def __len__(self) -> int:
        return len(self.names)

    def set(self, m: mujoco.MjModel, angles: np.ndarray) -> None:
        """Turn each ideally steered fork of ``m`` to its angle (quasi-static: the steering rate plays no part)."""
        for body, axis, a in zip(self.bodies, self.axes, angles):
            m.body_quat[body] = axis_angle_quat(axis, float(a))


def planar_shortcuts(m: mujoco.MjModel) -> int:
    """The stages of MuJoCo's step a planar scene skips (its disable flags): collision detection, as no geom pair there can
    touch (build: ``conaffinity``), and, where no other constraint row can arise either (no equality, tendon, joint limit or
    friction loss), the assembly of the empty constraint set (``qacc`` is ``qacc_smooth`` either way)."""
    flags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if not (m.neq or m.ntendon or m.jnt_limited.any() or m.dof_frictionloss.any()):
        flags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return flags


class Simulator:
    """A prepared vehicle compiled for MuJoCo, with its wheel law and input mapping.

    ``force_law`` (of the options): ``plugin`` (the native ``agv_mj.wheel_law``,
    per model, no global callback) or ``python`` (the reference
    :class:`WheelLaw` as ``mjcb_passive``, built only then). Both compute the
    same law; the twin tests hold them equal.
    """

    def __init__(self, vehicle, *, options: MujocoOptions = MujocoOptions(), voltage_units=()):
        revalidate(options)
        self.vehicle = vehicle = prepare(vehicle)
        revalidate(vehicle.model)
        vspec = vehicle.spec
        self.options = options = resolved(vehicle, options)
        if options.check_step:
            # The same damping as the analytic model near rest (semi-implicit Euler: < 2).
            problem = vehicle.step_problem(options.timestep_s, stability.EULER_LIMIT, "timestep_s")
            if problem:
                raise EngineError(problem)
        self.force_law = options.force_law
        mspec = build_spec(vehicle, options, law="plugin" if self.force_law == "plugin" else "none")
        if voltage_units:
            voltage_drive(mspec, vspec, voltage_units)
        self.model = m = mspec.compile()
        check_wheels_touch(m, vspec)
        if options.base != "free":
            m.opt.disableflags |= planar_shortcuts(m)
        self.spec = vspec
        arr = vehicle.arrays
        ids = WheelIds.of(vehicle, m)
        if np.any(np.diff(ids.wheel_body) <= 0):
            raise EngineError("internal: the wheel bodies are not in the units' order; the plugin's per-wheel attributes would not match")
        self.constants = constants = LawConstants.of(vehicle, m, options, ids.wheel_body, ids.geom)
        self.law = WheelLaw(vehicle, m, options, ids=ids, constants=constants) if self.force_law == "python" else None
        plugin_state = None
        if self.force_law == "plugin":
            k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, LAW_INSTANCE)
            plugin_state = m.plugin_stateadr[k] + np.arange(vehicle.n)
        act = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, s)  # noqa: E731
        self.drive_act = {u.name: act(f"{u.name}_drive") for u in vspec.units if u.driven}
        self.steer_act = {u.name: act(f"{u.name}_steer") for i, u in enumerate(vspec.units) if u.steered and arr.has_state[i]}
        self.brake_act = {u.name: act(f"{u.name}_brake") for u in vspec.units}
        self.forks = IdealForks(m, vehicle)
        self._index = {u.name: i for i, u in enumerate(vspec.units)}  # unit name -> its place in per-unit arrays
        jnt = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s)  # noqa: E731
        self.swivel_qpos = {
            u.name: m.jnt_qposadr[jnt(f"{u.name}_steer")] for i, u in enumerate(vspec.units) if u.kind == "caster" and arr.has_state[i]
        }
        self.voltage_units = tuple(voltage_units)
        self.home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, HOME)
        full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.readout = Readout(
            names=tuple(vehicle.names),
            sensor_columns={
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, k): slice(m.sensor_adr[k], m.sensor_adr[k] + m.sensor_dim[k])
                for k in range(m.nsensor)
            },
            constants=constants,
            plugin_state=plugin_state,
            plugin_offset=mujoco.mj_stateSize(m, full & (int(mujoco.mjtState.mjSTATE_PLUGIN) - 1)),
            drive_column=np.array([self.drive_act.get(u.name, -1) for u in vspec.units], dtype=int),
            voltage_driven=np.array([u.name in self.voltage_units for u in vspec.units]),
            back_emf=np.array(
                [u.motor.back_emf_Vs_per_rad * u.motor.gear_ratio if u.name in self.voltage_units else 0.0 for u in vspec.units]
            ),
            resistance=np.array([u.motor.resistance_ohm if u.name in self.voltage_units else 1.0 for u in vspec.units]),
            meta={
                "dt_s": options.timestep_s,
                "tau_slip_s": constants.tau_slip_s,
                "base": options.base,
                "load": options.load,
                "force_law": options.force_law,
            },
        )

    @property
    def sensor_columns(self) -> dict:
        return self.readout.sensor_columns

    def initial_data(self) -> mujoco.MjData:
        try:
            d = mujoco.MjData(self.model)
        except ValueError as e:  # a plugin instance refused its configuration
            raise EngineError(f"{self.spec.source}: the MuJoCo model cannot be initialised: {e}") from None
        mujoco.mj_resetDataKeyframe(self.model, d, self.home)  # the casters at their initial angles
        mujoco.mj_forward(self.model, d)
        return d

    def controls(self, schedule: Schedule, t: np.ndarray) -> Controls:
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
        for name, a in self.brake_act.items():
            sig = schedule.brake_Nm.get(name)
            if sig is not None:
                ctrl[:, a] = sig(t)
        ideal = np.zeros((len(t), len(self.forks)))
        for i, name in enumerate(self.forks.names):
            sig = schedule.steer_rad.get(name)
            if sig is not None:
                ideal[:, i] = sig(t)
        return Controls(ctrl=ctrl, ideal=ideal)

    def hold(self, d: mujoco.MjData, steer: np.ndarray, current: np.ndarray) -> None:
        """Set the controls for the next steps from per-unit arrays ``(n,)`` (spec order): currents, steering angles."""
        index = self._index
        for name, a in self.drive_act.items():
            d.ctrl[a] = current[index[name]]
        for name, a in self.steer_act.items():
            d.ctrl[a] = steer[index[name]]
        self.forks.set(self.model, np.array([steer[index[n]] for n in self.forks.names]))

    def loads(self, d: mujoco.MjData) -> np.ndarray:
        """The normal loads [N] the law uses at this state: the plugin's cache, or the Python law's."""
        return self.readout.loads(d, self.law)

    def stepping(self):
        """Context for :meth:`step`: the Python law installed as MuJoCo's passive callback, or nothing for the plugin."""
        return installed(self.law) if self.law is not None else contextlib.nullcontext()

    def step(self, d: mujoco.MjData) -> None:
        """One ``mj_step`` (inside :meth:`stepping`); the Python law then caches the loads of the next step."""
        mujoco.mj_step(self.model, d)
        if self.law is not None:
            self.law.update_loads(d)

    def advance(self, d: mujoco.MjData, nstep: int, t_end: float) -> None:
        """``nstep`` steps under the held controls; MuJoCo's warnings stop it with an error naming ``t_end``."""
        with captured_warnings(), self.stepping(), quiet_timers():
            if self.law is None:
                mujoco.mj_step(self.model, d, nstep=nstep)
            else:
                for _ in range(nstep):
                    self.step(d)
            check_warnings(d, t_end)

    def run(self, schedule: Schedule, duration_s: float, *, output_dt_s: float = 0.01, progress=None, reference: bool = False) -> Trace:
        """Step from rest for ``duration_s``: in compiled chunks (the plugin law), else (or ``reference``) one step at a time.

        MuJoCo's warnings are caught (not written to ``MUJOCO_LOG.TXT``); one
        that makes the run meaningless stops it with an error.
        """
        dt = self.model.opt.timestep
        if self.options.check_step and schedule.brake_Nm:  # brakes damp the spins at rest: the step for their torques
            problem = self.vehicle.step_problem(dt, stability.EULER_LIMIT, "timestep_s", schedule)
            if problem:
                raise EngineError(problem)
        sampling = Sampling(dt=dt, n_out=int(round(duration_s / output_dt_s)), per_out=max(1, int(round(output_dt_s / dt))))
        controls = self.controls(schedule, np.arange(sampling.n_out * sampling.per_out + 1) * dt)
        d = self.initial_data()
        with captured_warnings():
            if self.law is None and not reference:
                return run_compiled(self.model, d, controls, sampling, self.readout, self.forks, progress=progress)
            return run_reference(self.model, d, controls, sampling, self.readout, self.forks, law=self.law, progress=progress)


def simulate(
    vehicle,
    schedule: Schedule | None = None,
    *,
    duration_s: float | None = None,
    options: MujocoOptions = MujocoOptions(),
    output_dt_s: float = 0.01,
    progress=None,
) -> Trace:
    """Run a prepared vehicle in MuJoCo from rest; the same trace schema as :func:`agv_mj.analytic.run.simulate`."""
    vehicle = prepare(vehicle)
    schedule, duration_s = run_inputs(vehicle.spec, schedule, duration_s)
    vehicle.check_schedule(schedule)  # the one input check of both engines
    options = resolved(vehicle, options, schedule)
    step = options.timestep_s
    problems = run_problems(duration_s, output_dt_s, step, step_divides=True)
    if problems:
        raise EngineError("; ".join(problems))
    sim = Simulator(vehicle, options=options, voltage_units=tuple(schedule.voltage_V))
    return sim.run(schedule, duration_s, output_dt_s=output_dt_s, progress=progress)
