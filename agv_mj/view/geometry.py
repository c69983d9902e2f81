"""The vehicle's drawing from the generated MuJoCo model: its visual geoms, and every body's pose over a run.

Both engines are drawn by this one code: MuJoCo's configuration is the
``qpos`` the runner recorded; the analytic engine's is built from its trace
(:func:`analytic_states`) and set into the same model, whose kinematics then
place every body. So the two drawings can differ only in the state.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from agv_mj.vehicle.mass import wheel_offset_3d

VISUAL_GROUP = 2  # agv_mj.mujoco.build: the visual default class


@dataclass(frozen=True)
class Geom:
    """One visual geom in its body's frame."""

    body: str
    name: str
    kind: str  # box, cylinder, capsule, sphere
    size: tuple[float, ...]  # MuJoCo's geom_size
    pos: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


_KINDS = {
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
}


def visual_geoms(m: mujoco.MjModel) -> list[Geom]:
    """The model's visual geoms (group 2) that can be drawn."""
    out = []
    for g in range(m.ngeom):
        kind = _KINDS.get(int(m.geom_type[g]))
        if kind is None or m.geom_group[g] != VISUAL_GROUP:
            continue
        w, x, y, z = m.geom_quat[g]
        rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
        out.append(
            Geom(
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])),
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                kind,
                tuple(map(float, m.geom_size[g])),
                tuple(map(float, m.geom_pos[g])),
                (float(x), float(y), float(z), float(w)),
                tuple(map(float, rgba)),
            )
        )
    return out


def drawn_bodies(m: mujoco.MjModel) -> list[str]:
    """Bodies that carry a visual geom, in body order."""
    names = {g.body for g in visual_geoms(m)}
    return [
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        for b in range(1, m.nbody)
        if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) in names
    ]


def body_poses(sim, states: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World pose of every drawn body at each sample: ``name -> (pos (k, 3), quat xyzw (k, 4))``.

    ``states``: ``qpos`` (k, nq) and the ideal forks' angles ``ideal``
    (k, n_ideal), as a trace's :attr:`~agv_mj.formats.trace.Trace.states`.
    """
    m = copy.copy(sim.model)  # set_ideal turns forks in the model: leave the engine's alone
    d = mujoco.MjData(m)
    names = drawn_bodies(m)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
    qpos, ideal = states["qpos"], states["ideal"]
    k = len(qpos)
    pos, quat = np.zeros((len(ids), k, 3)), np.zeros((len(ids), k, 4))
    for j in range(k):
        d.qpos[:] = qpos[j]
        sim.forks.set(m, ideal[j])
        mujoco.mj_kinematics(m, d)
        pos[:, j] = d.xpos[ids]
        quat[:, j] = d.xquat[ids][:, [1, 2, 3, 0]]
    return {n: (pos[i], quat[i]) for i, n in enumerate(names)}


def analytic_states(sim, trace, schedule) -> dict:
    """The analytic trace as a configuration of the MuJoCo model (``qpos``, ideal fork angles) at its samples.

    Base pose from X, Y, yaw (free base: on the model's initial height, level);
    the sprung mass's roll; free casters' and servo-steered units' joint angles
    from their headings (Type B: the column angle ``atan(tan(psi) / cos(lambda))``);
    spin angles from the integrated wheel speeds; ideal forks at the commanded angles.
    """
    m = sim.model
    t = trace["time_s"]
    k = len(t)
    qpos = np.tile(m.key_qpos[sim.home] if m.nkey else m.qpos0, (k, 1))
    jnt = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
    adr = lambda name: m.jnt_qposadr[jnt(name)]  # noqa: E731
    if jnt("base") >= 0:  # free joint: position, then the quaternion (w, x, y, z) of the yaw
        a = adr("base")
        qpos[:, a] = trace["X_m"]
        qpos[:, a + 1] = trace["Y_m"]
        h = 0.5 * trace["yaw_rad"]
        qpos[:, a + 3 : a + 7] = np.stack([np.cos(h), 0 * h, 0 * h, np.sin(h)], axis=1)
    else:
        qpos[:, adr("base_x")], qpos[:, adr("base_y")], qpos[:, adr("base_yaw")] = trace["X_m"], trace["Y_m"], trace["yaw_rad"]
    if jnt("roll") >= 0:
        qpos[:, adr("roll")] = trace["roll_rad"]
    for u in sim.spec.units:
        if jnt(f"{u.name}_steer") >= 0:
            psi = trace[f"{u.name}.steer_rad"]
            lam = u.steering.inclination_rad if (u.steering is not None and u.steering.type == "B") else 0.0
            qpos[:, adr(f"{u.name}_steer")] = np.arctan2(np.sin(psi), np.cos(psi) * np.cos(lam)) if lam else psi
        w = trace[f"{u.name}.omega_radps"]
        qpos[:, adr(f"{u.name}_spin")] = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    return {"qpos": qpos, "ideal": sim.controls(schedule, t).ideal}


def axle_lines(spec, steer: dict[str, float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each wheel's contact point and axle direction on the ground (body frame) at the given steering angles (0 where not given)."""
    out = []
    for u in spec.units:
        psi = steer.get(u.name, u.caster.initial_angle_rad if u.kind == "caster" else 0.0)
        c, s = np.cos(psi), np.sin(psi)
        if u.kind == "driving":
            p = np.array(u.position_m, dtype=float)
        else:
            off = wheel_offset_3d(u)[0]
            # The offset turns with the unit about its (near-vertical) steering axis.
            p = np.array(u.position_m, dtype=float) + np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])
        out.append((p, np.array([-s, c])))
    return out


def centre_of_rotation(lines) -> tuple[np.ndarray | None, float]:
    """The point nearest to every axle line (least squares) and the largest distance from it to a line; ``None`` when the axles are
    parallel.
    """
    A, b = np.zeros((2, 2)), np.zeros(2)
    for p, d in lines:
        P = np.eye(2) - np.outer(d, d)  # projector across the line
        A += P
        b += P @ p
    if np.linalg.cond(A) > 1e8:
        return None, float("inf")
    x = np.linalg.solve(A, b)
    miss = max(float(np.linalg.norm((np.eye(2) - np.outer(d, d)) @ (x - p))) for p, d in lines)
    return x, miss
