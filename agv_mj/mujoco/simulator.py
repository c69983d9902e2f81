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
from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import BODY_COLUMNS, UNIT_COLUMNS, Trace
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.mujoco import plugin
from agv_mj.mujoco.build import PLUGIN_INSTANCE, add_wheel_law_plugin, build_spec, check_wheels_touch, voltage_drive
from agv_mj.mujoco.law import WheelLaw, installed, law_parameters
from agv_mj.vehicle.load import run_inputs


class Simulator:
    """A spec compiled for MuJoCo, with its wheel law and input mapping.

    ``force_law``: ``plugin`` (the native ``agv_mj.wheel_law``, per model, no
    global callback) or ``python`` (the reference :class:`WheelLaw` as
    ``mjcb_passive``). Both compute the same law; the twin tests hold them equal.
    """

    def __init__(self, vspec: VehicleSpec, *, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions(), voltage_units=()):
        revalidate(options)
        revalidate(model_options)
        mspec = build_spec(vspec, options)
        if voltage_units:
            voltage_drive(mspec, vspec, voltage_units)
        self.force_law = force_law = options.force_law
        if force_law == "plugin":
            plugin.load()
            add_wheel_law_plugin(mspec, vspec, law_parameters(vspec, options.timestep_s, options.tau_slip_s), load=options.load, v_eps_mps=model_options.v_eps_mps)
        self.model = mspec.compile()
        check_wheels_touch(self.model, vspec)
        self.spec, self.options = vspec, options
        self.law = WheelLaw(vspec, self.model, options, model_options)
        self.plugin_state = None
        if force_law == "plugin":
            pid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PLUGIN, PLUGIN_INSTANCE)
            adr = self.model.plugin_stateadr[pid]
            self.plugin_state = slice(adr, adr + self.law.n)
        m = self.model
        act = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, s)  # noqa: E731
        self.drive_act = {u.name: act(f"{u.name}_drive") for u in vspec.units if u.driven}
        self.steer_act = {u.name: act(f"{u.name}_steer") for u in vspec.units if u.steered}
        jnt = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s)  # noqa: E731
        self.swivel_qpos = {u.name: m.jnt_qposadr[jnt(f"{u.name}_steer")] for u in vspec.units if u.kind != "driving"}
        self.chassis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "chassis")
        self.origin = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "origin")
        rid = jnt("roll")
        self.roll_q = m.jnt_qposadr[rid] if rid >= 0 else None
        self.roll_v = m.jnt_dofadr[rid] if rid >= 0 else None
        self.voltage_units = tuple(voltage_units)

    def initial_data(self) -> mujoco.MjData:
        d = mujoco.MjData(self.model)
        for u in self.spec.units:
            if u.kind == "caster":
                d.qpos[self.swivel_qpos[u.name]] = u.caster.initial_angle_rad
        mujoco.mj_forward(self.model, d)
        return d

    def set_inputs(self, d: mujoco.MjData, schedule: Schedule, t: float) -> None:
        for name, a in self.drive_act.items():
            sig = schedule.voltage_V.get(name) if name in self.voltage_units else schedule.current_A.get(name)
            d.ctrl[a] = float(sig(t)) if sig is not None else 0.0
        for name, a in self.steer_act.items():
            sig = schedule.steer_rad.get(name)
            d.ctrl[a] = float(sig(t)) if sig is not None else 0.0

    def stepping(self):
        """Context for stepping: the Python callback installed, or nothing for the plugin."""
        return installed(self.law) if self.force_law == "python" else contextlib.nullcontext()

    def step(self, d: mujoco.MjData) -> None:
        mujoco.mj_step(self.model, d)
        if self.force_law == "python":
            self.law.update_loads(d)

    def sample(self, d: mujoco.MjData) -> dict:
        """Trace quantities at the current state (same names and units as the analytic trace)."""
        if self.plugin_state is not None:
            self.law.F_z = d.plugin_state[self.plugin_state].copy()
        f = self.law.forces(d)
        R = d.xmat[self.chassis].reshape(3, 3)
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_SITE, self.origin, vel, 0)
        cy, sy = np.cos(yaw), np.sin(yaw)
        vx, vy = vel[3], vel[4]
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        p = 0.0
        if self.roll_q is not None:
            roll += float(d.qpos[self.roll_q])
            p = float(d.qvel[self.roll_v])
        heading = np.arctan2(f["h"][:, 1], f["h"][:, 0]) - yaw
        cur = np.zeros(self.law.n)
        for i, u in enumerate(self.spec.units):
            if u.driven:
                a = self.drive_act[u.name]
                if u.name in self.voltage_units:
                    mot = u.motor
                    omega_m = mot.gear_ratio * d.qvel[self.law.spin_dof[i]]
                    cur[i] = (d.ctrl[a] - mot.back_emf_Vs_per_rad * omega_m) / mot.resistance_ohm
                else:
                    cur[i] = d.ctrl[a]
        return {
            "X_m": float(d.site_xpos[self.origin][0]),
            "Y_m": float(d.site_xpos[self.origin][1]),
            "yaw_rad": yaw,
            "roll_rad": roll,
            "u_mps": cy * vx + sy * vy,
            "v_mps": -sy * vx + cy * vy,
            "p_radps": p,
            "r_radps": float(vel[2]),
            "slip_rad": f["alpha"],
            "F_lat_N": f["F_lat"],
            "F_long_N": f["F_long"],
            "F_z_N": f["F_z"],
            "omega_radps": d.qvel[self.law.spin_dof].copy(),
            "steer_rad": np.arctan2(np.sin(heading), np.cos(heading)),
            "current_A": cur,
        }

    def run(self, schedule: Schedule, duration_s: float, *, output_dt_s: float = 0.01, progress=None):
        """Step from rest for ``duration_s``; returns a :class:`~agv_mj.formats.trace.Trace`."""
        m = self.model
        d = self.initial_data()
        n_out = int(round(duration_s / output_dt_s))
        per_out = max(1, int(round(output_dt_s / m.opt.timestep)))
        rows = []
        with self.stepping():
            self.law.F_z = self.law.F_static.copy()
            self.set_inputs(d, schedule, 0.0)
            mujoco.mj_forward(m, d)
            rows.append(self.sample(d))
            for j in range(1, n_out + 1):
                for _ in range(per_out):
                    self.set_inputs(d, schedule, d.time)
                    self.step(d)
                self.set_inputs(d, schedule, d.time)
                mujoco.mj_forward(m, d)
                rows.append(self.sample(d))
                if not np.all(np.isfinite(d.qpos)) or not np.all(np.isfinite(d.qvel)):
                    raise EngineError(f"the MuJoCo state became non-finite at t = {d.time:.4g} s")
                if progress is not None and (j % 50 == 0 or j == n_out):
                    progress(j / n_out)
        return trace_from_samples(self.spec, np.arange(n_out + 1) * per_out * m.opt.timestep, rows)


def trace_from_samples(vspec: VehicleSpec, t: np.ndarray, rows: list[dict]) -> Trace:
    """A :class:`~agv_mj.formats.trace.Trace` from :meth:`Simulator.sample` rows taken at times ``t``."""
    cols = {"time_s": t}
    for c in BODY_COLUMNS[1:]:
        cols[c] = np.array([r[c] for r in rows])
    for i, u in enumerate(vspec.units):
        for c in UNIT_COLUMNS:
            cols[f"{u.name}.{c}"] = np.array([r[c][i] for r in rows])
    # Angles continuous in time, like the analytic engine's integrated states.
    for c in ["yaw_rad"] + [f"{u.name}.steer_rad" for u in vspec.units]:
        cols[c] = np.unwrap(cols[c])
    return Trace(cols, tuple(u.name for u in vspec.units), engine="mujoco")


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
    sim = Simulator(vspec, options=options, model_options=model_options, voltage_units=tuple(schedule.voltage_V))
    return sim.run(schedule, duration_s, output_dt_s=output_dt_s, progress=progress)
