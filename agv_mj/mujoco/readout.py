"""The trace of a compiled run from what MuJoCo gives: the sensor rows, the controls and the law's loads at the output steps.

:class:`Readout` is what the trace is made of (named from the model once, by
:class:`~agv_mj.mujoco.simulator.Simulator`); :func:`trace_from_sensors` turns
the rows of a run into the trace, with the force columns the law's.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from agv_mj.formats.trace import Trace
from agv_mj.mujoco.law import LawConstants, WheelLaw
from agv_mj.vehicle import wheel_law


@dataclass(frozen=True, kw_only=True)
class Readout:
    """What the trace of a compiled model is made of: sensor columns, the law's constants, where the loads are, how currents follow from
    controls.
    """

    names: tuple
    sensor_columns: dict  # sensor name -> slice of sensordata
    constants: LawConstants
    plugin_state: np.ndarray | None  # the loads' places in plugin_state (native law), else None
    plugin_offset: int  # where plugin_state starts in a full physics state vector
    drive_column: np.ndarray  # (n,) each unit's drive actuator, -1 for none
    voltage_driven: np.ndarray  # (n,) bool: the control is a voltage
    back_emf: np.ndarray  # (n,) k_e N of the voltage-driven units [V s/rad]
    resistance: np.ndarray  # (n,) R_a of the voltage-driven units [ohm]
    meta: dict

    def currents(self, ctrl: np.ndarray, spin: np.ndarray) -> np.ndarray:
        """Motor currents ``(k, n)`` from controls ``(k, nu)`` and wheel spins ``(k, n)`` (voltage drive: ``(V - k_e N omega) / R_a``)."""
        cur = np.zeros(spin.shape)
        for i, a in enumerate(self.drive_column):
            if a >= 0:
                c = ctrl[:, a]
                if self.voltage_driven[i]:
                    c = (c - self.back_emf[i] * spin[:, i]) / self.resistance[i]
                cur[:, i] = c
        return cur

    def loads(self, d: mujoco.MjData, law: WheelLaw | None) -> np.ndarray:
        """The normal loads [N] the law uses at data ``d``: the Python law's cache, else the plugin's state."""
        return law.F_z.copy() if law is not None else d.plugin_state[self.plugin_state].copy()

    def state_loads(self, state: np.ndarray) -> np.ndarray:
        """The cached normal loads (the plugin's state) inside full physics state vectors."""
        return state[..., self.plugin_offset + self.plugin_state]


def _unwrapped(a: np.ndarray) -> np.ndarray:
    return np.unwrap(a, axis=0)


def trace_from_sensors(
    readout: Readout, sens: np.ndarray, ctrl: np.ndarray, F_z: np.ndarray, t: np.ndarray, states: dict | None = None
) -> Trace:
    """The trace from the sensor rows ``sens`` (``(k, nsensordata)``), controls ``(k, nu)`` and loads ``(k, n)`` at the output times ``t``.

    The force columns are the law's (:mod:`agv_mj.vehicle.wheel_law`) at the
    sensed wheel velocities and the given loads: ``tests/test_mujoco.py``
    holds them to the Python law's forces at the same states.
    """
    col = readout.sensor_columns
    g = lambda name: sens[:, col[name]]  # noqa: E731
    pos, quat, lin, ang = g("origin_pos"), g("chassis_quat"), g("origin_velocity"), g("origin_rate")
    w, x, y, z = quat.T
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    p = np.zeros(len(t))
    if "roll_angle" in col:
        roll = roll + g("roll_angle")[:, 0]
        p = g("roll_rate")[:, 0]
    cy, sy = np.cos(yaw), np.sin(yaw)
    body = {
        "X_m": pos[:, 0],
        "Y_m": pos[:, 1],
        "yaw_rad": yaw,
        "roll_rad": roll,
        "u_mps": cy * lin[:, 0] + sy * lin[:, 1],
        "v_mps": -sy * lin[:, 0] + cy * lin[:, 1],
        "p_radps": p,
        "r_radps": ang[:, 2],
    }
    names = list(readout.names)
    axis = np.stack([g(f"{u}_axis") for u in names], axis=1)  # (k, n, 3)
    vB = np.stack([g(f"{u}_linvel") for u in names], axis=1)
    om = np.stack([g(f"{u}_angvel") for u in names], axis=1)
    spin = np.stack([g(f"{u}_spin")[:, 0] for u in names], axis=1)
    hn = np.hypot(axis[..., 0], axis[..., 1])
    hx, hy = axis[..., 1] / hn, -axis[..., 0] / hn
    c = readout.constants
    R = c.R
    # Contact point (the law's): the rim's lowest point, B + (R a_z n, -R cos(gamma)); the fork's point there
    # moves with the wheel's rotation less its spin, the wheel's material point with all of it.
    az = axis[..., 2]
    offx, offy, offz = R * az * -hy, R * az * hx, -R * np.sqrt(1 - az * az)
    wf = om - spin[..., None] * axis
    vPx, vPy = vB[..., 0] + (wf[..., 1] * offz - wf[..., 2] * offy), vB[..., 1] + (wf[..., 2] * offx - wf[..., 0] * offz)
    vCx, vCy = vB[..., 0] + (om[..., 1] * offz - om[..., 2] * offy), vB[..., 1] + (om[..., 2] * offx - om[..., 0] * offz)
    v_long, v_lat = hx * vPx + hy * vPy, -hy * vPx + hx * vPy
    law, eps = c.law, c.v_eps
    alpha = wheel_law.slip_angle(v_long, v_lat, eps, law)
    mu = c.mu
    if len(c.patches):  # the floor's friction at the contact points (the wheel centres' positions plus the law's offset)
        pos = np.stack([g(f"{u}_pos") for u in names], axis=1)
        mu = wheel_law.floor_mu(pos[..., 0] + offx, pos[..., 1] + offy, c.mu, c.patches)
    F_lat = wheel_law.lateral_force(alpha, c.C_alpha, F_z, mu, c.mf_C, c.mf_E, c.F_static) + wheel_law.coulomb_side_force(
        v_lat, F_z, c.k_cn, eps, law
    )
    heading = np.arctan2(hy, hx) - yaw[:, None]
    v_slip = hx * vCx + hy * vCy
    F_long = -c.c_slip * v_slip
    if np.any(c.C_kappa > 0):  # a slipping wheel's force is its tyre's (the law's)
        kappa = wheel_law.contact_slip_ratio(v_slip, v_long, eps, law)
        Fx, Fy = wheel_law.slipping_forces(kappa, v_lat, alpha, c.slip_tyre, F_z, mu, c.k_cn, eps, law)
        F_long, F_lat = np.where(c.C_kappa > 0, Fx, F_long), np.where(c.C_kappa > 0, Fy, F_lat)
    per = {
        "slip_rad": alpha,
        "F_lat_N": F_lat,
        "F_long_N": F_long,
        "F_z_N": F_z,
        "omega_radps": spin,
        "steer_rad": _unwrapped(np.arctan2(np.sin(heading), np.cos(heading))),
        "current_A": readout.currents(ctrl, spin),
    }
    body["yaw_rad"] = _unwrapped(body["yaw_rad"])
    return Trace.from_arrays(t, body, per, names, "mujoco", readout.meta, states)
