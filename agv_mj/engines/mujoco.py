"""The MuJoCo engine behind the engine interface: runs, batches and a plant on one compiled model."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from agv_mj.analytic.model import IP, IPHI, IR, ITH, IU, IV, IX, IY, NBODY
from agv_mj.engines.base import Measurement
from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco import batch, build
from agv_mj.mujoco import simulator as mujoco_run
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.prepared import PreparedVehicle


class MujocoPlant:
    """The MuJoCo model with its wheel law, ``T / timestep`` steps per control period (the model compiled once)."""

    name = "mujoco"

    def __init__(self, vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions()):
        self.sim = sim = Simulator(vehicle, options=options)
        self.m = m = sim.model
        self.reset()
        arr = vehicle.arrays
        self.nstate, self.nsw = NBODY + 2 * arr.nsw, arr.nsw
        col = self.col = sim.sensor_columns
        units = vehicle.spec.units
        self.spin = [col[f"{u.name}_spin"] for u in units]
        jnt = lambda s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s)  # noqa: E731
        self.sw = [(m.jnt_qposadr[jnt(f"{units[i].name}_steer")], m.jnt_dofadr[jnt(f"{units[i].name}_steer")]) for i in arr.sw_idx]

    def reset(self) -> None:
        self.d = self.sim.initial_data()
        if self.sim.law is not None:  # the Python law's cached loads start from the static ones, as a run does
            self.sim.law.F_z = self.sim.law.F_static.copy()
        self.t = 0.0

    def measure(self) -> Measurement:
        d, g = self.d, lambda k: self.d.sensordata[self.col[k]]
        mujoco.mj_forward(self.m, d)
        pos, quat, lin, ang = g("origin_pos"), g("chassis_quat"), g("origin_velocity"), g("origin_rate")
        w, x, y, z = quat
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        p = 0.0
        if "roll_angle" in self.col:
            roll += float(g("roll_angle")[0])
            p = float(g("roll_rate")[0])
        q = np.zeros(self.nstate)
        cy, sy = math.cos(yaw), math.sin(yaw)
        q[IX], q[IY], q[ITH], q[IPHI] = pos[0], pos[1], yaw, roll
        q[IU], q[IV], q[IP], q[IR] = cy * lin[0] + sy * lin[1], -sy * lin[0] + cy * lin[1], p, ang[2]
        for j, (qa, da) in enumerate(self.sw):
            q[NBODY + j] = d.qpos[qa]
            q[NBODY + self.nsw + j] = d.qvel[da]
        omega = np.array([float(d.sensordata[s][0]) for s in self.spin])
        return Measurement(q, omega, self.sim.loads(d))

    def advance(self, steer: np.ndarray, current: np.ndarray, T: float) -> None:
        self.sim.hold(self.d, steer, current)
        self.sim.advance(self.d, max(1, int(round(T / self.m.opt.timestep))), self.t + T)
        self.t += T

    def configuration(self) -> np.ndarray:
        return self.d.qpos.copy()


class MujocoEngine:
    name = "mujoco"
    Options = MujocoOptions

    def simulate(self, vehicle, schedule=None, *, duration_s=None, options=None, output_dt_s=0.01, progress=None):
        return mujoco_run.simulate(
            vehicle, schedule, duration_s=duration_s, options=options or MujocoOptions(), output_dt_s=output_dt_s, progress=progress
        )

    def simulate_batch(self, vehicles, schedules, duration_s, *, options=None, output_dt_s=0.01, progress=None, workers=None):
        return batch.simulate_batch(
            vehicles,
            schedules,
            duration_s,
            options=options or MujocoOptions(),
            output_dt_s=output_dt_s,
            progress=progress,
            workers=workers or 2,
        )

    def plant(self, vehicle, options=None) -> MujocoPlant:
        return MujocoPlant(vehicle, options or MujocoOptions())

    def step_s(self, vehicle, options=None, schedule=None) -> float:
        return build.resolved(vehicle, options or MujocoOptions(), schedule).timestep_s

    def step_note(self, options, trace) -> str | None:
        """What a user should know of the step a run used: MuJoCo's, where it was chosen for them."""
        if (options or MujocoOptions()).timestep_s is not None:
            return None
        return (
            f"note: MuJoCo time step {trace.meta['dt_s'] * 1e3:g} ms, the longest of 0.5 ms, 0.25 ms, ... "
            "within the model's stability limit (--timestep to set it)"
        )
