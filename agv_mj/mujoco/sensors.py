"""The sensors a trace is made from, and the ``home`` keyframe the runs start from (parts of the generated model)."""

from __future__ import annotations

import mujoco

from agv_mj.formats.vehicle import VehicleSpec

HOME = "home"


def add_home(s: mujoco.MjSpec, vspec: VehicleSpec) -> None:
    """The ``home`` keyframe: the model's reference pose with each free caster at its initial angle (the runs start from it)."""
    m = s.copy().compile()
    qpos = m.qpos0.copy()
    for u in vspec.units:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{u.name}_steer")
        if j >= 0 and u.kind == "caster":
            qpos[m.jnt_qposadr[j]] = u.caster.initial_angle_rad
    s.add_key(name=HOME, qpos=qpos.tolist(), time=0.0)


def add_sensors(s: mujoco.MjSpec, vspec: VehicleSpec, *, roll: bool) -> None:
    """The sensors the trace is made from (position and velocity stage only: they do not depend on the solver).

    ``origin_pos``, ``origin_velocity``, ``origin_rate`` (the body-frame origin,
    world axes), ``chassis_quat``; per unit ``<unit>_linvel``, ``<unit>_angvel``,
    ``<unit>_axis`` (the wheel body's frame: its centre, its spin axle) and
    ``<unit>_spin`` (the spin joint's rate); ``roll_angle``, ``roll_rate`` at 4 DOF; on a floor with patches ``<unit>_pos``
    (the wheel centre: the contact point's world position, for the floor's friction there).
    """
    T, O = mujoco.mjtSensor, mujoco.mjtObj
    add = lambda name, typ, objtype, obj: s.add_sensor(name=name, type=typ, objtype=objtype, objname=obj)  # noqa: E731
    add("origin_pos", T.mjSENS_FRAMEPOS, O.mjOBJ_SITE, "origin")
    add("chassis_quat", T.mjSENS_FRAMEQUAT, O.mjOBJ_XBODY, "chassis")
    add("origin_velocity", T.mjSENS_FRAMELINVEL, O.mjOBJ_SITE, "origin")
    add("origin_rate", T.mjSENS_FRAMEANGVEL, O.mjOBJ_SITE, "origin")
    for u in vspec.units:
        add(f"{u.name}_linvel", T.mjSENS_FRAMELINVEL, O.mjOBJ_XBODY, f"{u.name}_wheel")
        add(f"{u.name}_angvel", T.mjSENS_FRAMEANGVEL, O.mjOBJ_XBODY, f"{u.name}_wheel")
        add(f"{u.name}_axis", T.mjSENS_FRAMEYAXIS, O.mjOBJ_XBODY, f"{u.name}_wheel")
        add(f"{u.name}_spin", T.mjSENS_JOINTVEL, O.mjOBJ_JOINT, f"{u.name}_spin")
        if vspec.floor.patches:
            add(f"{u.name}_pos", T.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, f"{u.name}_wheel")
    if roll:
        add("roll_angle", T.mjSENS_JOINTPOS, O.mjOBJ_JOINT, "roll")
        add("roll_rate", T.mjSENS_JOINTVEL, O.mjOBJ_JOINT, "roll")
