"""The two engines as plants for a controller: read the state, hold inputs for one control period.

Both give a :class:`~agv_mj.control.tracker.Measurement` in the analytic
model's state layout (pose, body velocities, swivel angles and rates) and the
wheel spins: the analytic engine's pure-rolling ``v_long / R``, MuJoCo's
wheel joints' speeds.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from agv_mj.analytic import compiled
from agv_mj.analytic.integrate import resolved
from agv_mj.analytic.model import IP, IPHI, IR, ITH, IU, IV, IX, IY, NBODY, Model
from agv_mj.control.tracker import Measurement
from agv_mj.errors import EngineError
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.mujoco.runner import captured_warnings, check_warnings
from agv_mj.mujoco.simulator import Simulator

OMEGA_ROW = 4  # compiled outputs: slip, F_lat, F_long, F_z, omega, ...


class AnalyticPlant:
    """The compiled analytic engine, one control period at a time (RK4 at ``dt_s``; ideal steering re-matches the wheels' spin on each change)."""

    name = "analytic"

    def __init__(self, model: Model, options: AnalyticOptions = AnalyticOptions()):
        if not compiled.available():
            raise EngineError("tracking on the analytic engine needs its compiled library")
        self.model = model
        self.cm = compiled.CompiledModel(model)
        self.options = resolved(model, options)  # the step from the model's stability limit where none is given
        self.q = model.initial_state()
        self.steer = np.zeros(model.n)
        self.current = np.zeros(model.n)
        self.t = 0.0

    def measure(self) -> Measurement:
        _, out = compiled.outputs(self.cm, self.q, self.steer, self.current)
        return Measurement(self.q.copy(), out[OMEGA_ROW].copy())

    def advance(self, steer: np.ndarray, current: np.ndarray, T: float) -> None:
        if np.any(steer != self.steer):
            self.q = compiled.steering_jump(self.cm, self.q, self.steer, steer)
        self.steer, self.current = steer.copy(), current.copy()
        names = self.model.names
        sched = Schedule(
            duration_s=T,
            steer_rad={n: Signal.constant(a) for n, a, st in zip(names, steer, self.model.arr.is_steered) if st},
            current_A={n: Signal.constant(c) for n, c, dr in zip(names, current, self.model.arr.is_driven) if dr},
        )
        cs = compiled.CompiledSchedule(self.model, sched)
        _, Q = compiled.integrate(self.cm, cs, T, self.options, T, q0=self.q)
        self.q = Q[-1].copy()
        self.t += T


class MujocoPlant:
    """The MuJoCo model with the wheel-law plugin, ``T / timestep`` steps per control period."""

    name = "mujoco"

    def __init__(self, model: Model, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions()):
        self.model = model
        spec = model.spec
        self.sim = sim = Simulator(spec, options=options, model_options=model_options)
        self.m = m = sim.model
        self.d = sim.initial_data()
        self.t = 0.0
        col = sim.sensor_columns
        self.col = col
        self.spin = [col[f"{u.name}_spin"] for u in spec.units]
        jnt = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s)  # noqa: E731
        self.sw = [(m.jnt_qposadr[jnt(f"{spec.units[i].name}_steer")], m.jnt_dofadr[jnt(f"{spec.units[i].name}_steer")]) for i in model.arr.sw_idx]
        self.ideal_names = list(sim.ideal_fork)
        self.index = {u.name: i for i, u in enumerate(spec.units)}

    def measure(self) -> Measurement:
        d, g = self.d, lambda k: self.d.sensordata[self.col[k]]
        mujoco.mj_forward(self.m, d)
        pos, quat, lin, ang = g("origin_pos"), g("chassis_quat"), g("origin_linvel"), g("origin_angvel")
        w, x, y, z = quat
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        p = 0.0
        if "roll_angle" in self.col:
            roll += float(g("roll_angle")[0])
            p = float(g("roll_rate")[0])
        q = np.zeros(self.model.nstate)
        cy, sy = math.cos(yaw), math.sin(yaw)
        q[IX], q[IY], q[ITH], q[IPHI] = pos[0], pos[1], yaw, roll
        q[IU], q[IV], q[IP], q[IR] = cy * lin[0] + sy * lin[1], -sy * lin[0] + cy * lin[1], p, ang[2]
        nsw = self.model.nsw
        for j, (qa, da) in enumerate(self.sw):
            q[NBODY + j] = d.qpos[qa]
            q[NBODY + nsw + j] = d.qvel[da]
        omega = np.array([float(d.sensordata[s][0]) for s in self.spin])
        return Measurement(q, omega)

    def advance(self, steer: np.ndarray, current: np.ndarray, T: float) -> None:
        sim, m, d = self.sim, self.m, self.d
        for name, a in sim.drive_act.items():
            d.ctrl[a] = current[self.index[name]]
        for name, a in sim.steer_act.items():
            d.ctrl[a] = steer[self.index[name]]
        sim.set_ideal(m, np.array([steer[self.index[n]] for n in self.ideal_names]))
        k = max(1, int(round(T / m.opt.timestep)))
        with captured_warnings(), sim.stepping():
            if sim.force_law == "plugin":
                mujoco.mj_step(m, d, nstep=k)
            else:
                for _ in range(k):
                    sim.step(d)
            check_warnings(d, self.t + T)
        self.t += T
