"""Generate the MuJoCo model of a vehicle spec with ``mujoco.MjSpec``.

Layout (ISO 8855 world, z up; the chassis frame starts at the ground below
the mass centre)::

    world
      floor (plane, condim 1)
      chassis  -- planar: slide x, slide y, hinge z  |  free: free joint
        [sprung]  -- roll hinge about x at the roll-axis height (4 DOF, m_s > 0)
        <unit>_fork -- steering / swivel hinge at joint A (absent for driving units)
          <unit>_wheel -- spin hinge about its local y at the wheel centre B

Sites per unit: ``<unit>_A`` (joint A), ``<unit>_B`` (wheel centre),
``<unit>_C`` (contact point below B), all on the non-spinning fork (or chassis).

Mapping of the thesis's parameters (docs/mujoco.md says where it differs):

* drive motor: a ``motor`` actuator on the spin hinge with ``gear = N K_T``
  (``ctrl`` = current in A); viscous ``D N^2`` as joint damping, rotor inertia
  ``J N^2`` as armature, static friction ``N T_f`` as frictionloss. Voltage
  drive: ``gear = N K_T / R_a`` (``ctrl`` = volts) plus back-EMF damping
  ``K_T k_e N^2 / R_a``; inductance neglected;
* steering: a position servo on the steering hinge (``ctrl`` = angle),
  ``kp`` from the steering motor's stall torque over 0.05 rad, or by default a
  stiff servo of 25 Hz on the steered inertia; critically damped;
* collision: a sphere of the wheel radius (one contact point at any camber)
  at condim 1, and the floor at condim 1, so every in-plane force comes from
  the wheel law. In ``planar`` mode the wheels do not collide: the loads are
  prescribed and the chassis has no vertical freedom.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions
from agv_mj.formats.vehicle import VehicleSpec

FORCE_LAW_NOTE = (
    "This vehicle needs the agv-mj wheel force law (lateral, rolling and "
    "longitudinal-slip forces at each wheel; MuJoCo has no tyre model). Without "
    "it the wheels slide freely on the condim-1 floor. Run it with "
    "'agv-mj simulate FILE --engine mujoco' or from Python with "
    "agv_mj.mujoco.law.WheelLaw; the model itself loads in stock MuJoCo."
)

STEER_DEFAULT_HZ = 25.0
STEER_STALL_ANGLE_RAD = 0.05
MIN_MASS_KG = 1e-3


def _wheel_offset(u) -> tuple[np.ndarray, np.ndarray]:
    """(B - A) at zero steering, and the steering axis (unit, pointing up)."""
    if u.kind == "caster":
        return np.array([-u.caster.trail_m, 0.0, -u.caster.column_length_m]), np.array([0.0, 0.0, 1.0])
    st = u.steering
    if st.type == "A":
        side = math.copysign(1.0, u.position_m[1])
        return np.array([0.0, side * st.offset_m, -st.column_length_m]), np.array([0.0, 0.0, 1.0])
    lam, L, d = st.inclination_rad, st.column_length_m, st.offset_m
    col = L * np.array([math.sin(lam), 0.0, -math.cos(lam)]) + d * np.array([math.cos(lam), 0.0, math.sin(lam)])
    return col, np.array([-math.sin(lam), 0.0, math.cos(lam)])


def build_spec(vspec: VehicleSpec, options: MujocoOptions = MujocoOptions()) -> mujoco.MjSpec:
    """The MjSpec of ``vspec`` (see module docstring for the layout)."""
    b = vspec.body
    s = mujoco.MjSpec()
    s.modelname = vspec.name.replace(" ", "_")
    s.comment = FORCE_LAW_NOTE
    s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    s.compiler.degree = False  # every angle here is in radians (MjSpec defaults to degrees)
    s.option.timestep = options.timestep_s
    s.option.integrator = {
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    }[options.integrator]
    free = options.base == "free"
    s.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], condim=1, contype=1, conaffinity=0, rgba=[0.8, 0.8, 0.8, 1], solref=[options.contact_timeconst_s, 1.0])

    chassis = s.worldbody.add_body(name="chassis", pos=[0, 0, 0])
    if free:
        chassis.add_freejoint(name="base")
    else:
        chassis.add_joint(name="base_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        chassis.add_joint(name="base_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
        chassis.add_joint(name="base_yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    chassis.add_site(name="origin", pos=[0, 0, 0])

    # Mass bookkeeping: units lumped at their wheel centres, sprung mass on its hinge.
    roll = vspec.dof == 4 and b.sprung_mass_kg > 0
    ms = b.sprung_mass_kg if roll else 0.0
    m_units = sum(u.mass_kg for u in vspec.units)
    m_ch = b.mass_kg - m_units - ms
    z_s = b.roll_axis_height_m + b.sprung_cg_above_roll_axis_m
    # The chassis's own centre is placed so that the whole vehicle's centre is
    # at (0, 0, h_g) in the body frame, as the spec defines.
    centres = [np.array([*u.wheel_centre_xy(0.0), u.radius_m]) for u in vspec.units]
    first = sum(u.mass_kg * c for u, c in zip(vspec.units, centres)) + ms * np.array([0.0, 0.0, z_s])
    r_ch = (np.array([0.0, 0.0, b.mass_kg * b.cg_height_m]) - first) / m_ch
    x_ch, y_ch, z_ch = (float(v) for v in r_ch)
    if z_ch < 0:
        raise EngineError(
            f"{vspec.source}: body.cg_height_m = {b.cg_height_m}: the main body's own centre would lie {z_ch:.3f} m below the ground "
            "once the units and the sprung mass are placed; raise cg_height_m"
        )
    # Yaw inertia left for the main body once the units (and sprung mass) are accounted.
    unit_izz = [u.mass_kg * (c[0] ** 2 + c[1] ** 2) + _wheel_inertia(u)[2] for u, c in zip(vspec.units, centres)]
    izz_s = 0.5 * b.roll_inertia_kgm2 if roll else 0.0
    izz_ch = b.yaw_inertia_kgm2 - sum(unit_izz) - izz_s - m_ch * (x_ch**2 + y_ch**2)
    if izz_ch <= 0:
        raise EngineError(
            f"{vspec.source}: body.yaw_inertia_kgm2 = {b.yaw_inertia_kgm2}: the wheel units alone have {sum(unit_izz):.4g} kg m^2 "
            "about the mass centre; the whole vehicle's yaw inertia must exceed it"
        )
    # Roll and pitch inertias of the main body are not in the spec (3 DOF): the
    # spec's I_x if given, else 0.6 I_z; pitch then satisfies the triangle
    # inequality with margin (MJCF output rounds to 6 digits).
    ixx_ch = b.roll_inertia_kgm2 if (b.roll_inertia_kgm2 > 0 and not roll) else 0.6 * izz_ch
    iyy_ch = max(0.6 * izz_ch, 1.05 * abs(izz_ch - ixx_ch), 0.05 * (ixx_ch + izz_ch))
    chassis.explicitinertial = True
    chassis.mass = m_ch
    chassis.ipos = [x_ch, y_ch, z_ch]
    chassis.inertia = [ixx_ch, iyy_ch, izz_ch]
    chassis.add_geom(
        name="chassis_visual", type=mujoco.mjtGeom.mjGEOM_BOX, size=_chassis_half_size(vspec), pos=[x_ch, y_ch, z_ch], contype=0, conaffinity=0, rgba=[0.2, 0.4, 0.8, 0.6]
    )

    if roll:
        sp = chassis.add_body(name="sprung", pos=[0, 0, b.roll_axis_height_m])
        sp.add_joint(
            name="roll", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0], stiffness=[b.roll_stiffness_Nm_per_rad, 0, 0], damping=[b.roll_damping_Nms_per_rad, 0, 0]
        )
        sp.explicitinertial = True
        sp.mass = ms
        sp.ipos = [0, 0, b.sprung_cg_above_roll_axis_m]
        ix = b.roll_inertia_kgm2 - ms * b.sprung_cg_above_roll_axis_m**2
        # MuJoCo's full inertia holds the tensor entry -sum(x z dm) = -I_xz.
        sp.fullinertia = [max(ix, 1e-9), ix + izz_s + 1e-9, izz_s + 1e-9, 0.0, -b.roll_yaw_product_kgm2, 0.0]
        sp.add_geom(name="sprung_visual", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.15, 0.1, 0.05], pos=[0, 0, b.sprung_cg_above_roll_axis_m], contype=0, conaffinity=0, rgba=[0.9, 0.5, 0.2, 0.6])

    for u in vspec.units:
        _add_unit(s, chassis, u, free, options.contact_timeconst_s)
    return s


def _chassis_half_size(vspec) -> list[float]:
    xs = [u.position_m[0] for u in vspec.units]
    ys = [u.position_m[1] for u in vspec.units]
    return [max(0.05, (max(xs) - min(xs)) / 2), max(0.05, (max(ys) - min(ys)) / 2), 0.03]


def _wheel_inertia(u) -> tuple[float, float, float]:
    """Wheel body inertia (about its centre): spin I_B about y; about z what the
    steering/swivel inertia leaves after the parallel axis; x like z. Raised to
    I_B / 2 where needed for a physical (triangle-inequality) inertia."""
    ib = u.spin_inertia_kgm2
    izz = ib / 2
    if u.steer_inertia_kgm2 is not None:
        izz = max(u.steer_inertia_kgm2 - u.mass_kg * u.offset_m**2, ib / 2)
    return (izz, ib, izz)


def _add_unit(s: mujoco.MjSpec, chassis, u, free: bool, timeconst: float) -> None:
    ax, ay = u.position_m
    R = u.radius_m
    if u.kind == "driving":
        parent, centre = chassis, np.array([ax, ay, R])
        parent.add_site(name=f"{u.name}_A", pos=centre.tolist())
    else:
        a_pos = np.array([ax, ay, u.joint_a_height_m])
        parent = chassis.add_body(name=f"{u.name}_fork", pos=a_pos.tolist())
        off, axis = _wheel_offset(u)
        parent.explicitinertial = True
        parent.mass = MIN_MASS_KG
        parent.ipos = [0, 0, 0]
        parent.inertia = [1e-6, 1e-6, 1e-6]
        jtype = mujoco.mjtJoint.mjJNT_HINGE
        j = parent.add_joint(name=f"{u.name}_steer", type=jtype, axis=axis.tolist())
        if u.kind == "caster":
            j.ref = 0.0
        else:
            lo, hi = u.steer_limits_rad
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.range = [lo, hi]
        parent.add_site(name=f"{u.name}_A", pos=[0, 0, 0])
        centre = off
        if np.linalg.norm(off) > 1e-6:
            parent.add_geom(name=f"{u.name}_column", type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *off.tolist()], size=[0.008, 0, 0], contype=0, conaffinity=0, rgba=[0.3, 0.3, 0.3, 1])
    wheel = parent.add_body(name=f"{u.name}_wheel", pos=list(map(float, centre)))
    wheel.explicitinertial = True
    wheel.mass = max(u.mass_kg - (0 if u.kind == "driving" else MIN_MASS_KG), MIN_MASS_KG)
    wheel.ipos = [0, 0, 0]  # centre of mass on the spin axis (else gravity spins the wheel)
    wheel.inertia = list(_wheel_inertia(u))
    spin = wheel.add_joint(name=f"{u.name}_spin", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    if u.motor is not None:
        mot = u.motor
        N = mot.gear_ratio
        spin.armature = mot.rotor_inertia_kgm2 * N * N
        spin.damping = [mot.viscous_damping_Nms_per_rad * N * N, 0, 0]
        spin.frictionloss = mot.static_friction_Nm * N
    wheel.add_geom(
        name=f"{u.name}_collision", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[R, 0, 0], condim=1,
        contype=0, conaffinity=1 if free else 0, group=3, rgba=[0, 0, 0, 0], solref=[timeconst, 1.0],
    )
    wheel.add_geom(
        name=f"{u.name}_visual", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[R, 0.02, 0], quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0],
        contype=0, conaffinity=0, rgba=[0.1, 0.1, 0.1, 1],
    )
    site_parent = parent
    c = np.asarray(centre, dtype=float)
    site_parent.add_site(name=f"{u.name}_B", pos=c.tolist())
    site_parent.add_site(name=f"{u.name}_C", pos=(c - np.array([0, 0, R])).tolist())

    if u.motor is not None:
        act = s.add_actuator(name=f"{u.name}_drive", target=f"{u.name}_spin", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = [u.motor.gear_ratio * u.motor.torque_constant_Nm_per_A, 0, 0, 0, 0, 0]
    if u.steered:
        act = s.add_actuator(name=f"{u.name}_steer", target=f"{u.name}_steer", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        inertia = u.steer_inertia_kgm2
        if u.steer_motor is not None:
            kp = u.steer_motor.stall_torque_Nm / STEER_STALL_ANGLE_RAD
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-u.steer_motor.stall_torque_Nm, u.steer_motor.stall_torque_Nm]
        else:
            kp = inertia * (2 * math.pi * STEER_DEFAULT_HZ) ** 2
        act.set_to_position(kp=kp, dampratio=1.0)


def voltage_drive(mspec: mujoco.MjSpec, vspec: VehicleSpec, names) -> None:
    """Switch the drive actuators of ``names`` to voltage input with back-EMF damping."""
    for name in names:
        u = vspec.unit(name)
        mot = u.motor
        N = mot.gear_ratio
        act = mspec.actuator(f"{name}_drive")
        act.gear = [N * mot.torque_constant_Nm_per_A / mot.resistance_ohm, 0, 0, 0, 0, 0]
        j = mspec.joint(f"{name}_spin")
        j.damping = [(mot.viscous_damping_Nms_per_rad + mot.torque_constant_Nm_per_A * mot.back_emf_Vs_per_rad / mot.resistance_ohm) * N * N, 0, 0]


def compile_model(vspec: VehicleSpec, options: MujocoOptions = MujocoOptions()) -> mujoco.MjModel:
    """Compile and check that every wheel touches the floor at the initial pose."""
    m = build_spec(vspec, options).compile()
    check_wheels_touch(m, vspec)
    return m


def check_wheels_touch(m: mujoco.MjModel, vspec: VehicleSpec, tol_m: float = 1e-6) -> None:
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for u in vspec.units:
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{u.name}_collision")
        bottom = d.geom_xpos[gid][2] - m.geom_size[gid][0]
        if abs(bottom) > tol_m:
            raise EngineError(
                f"{vspec.source}: unit {u.name!r}: its wheel's lowest point is at z = {bottom:.4g} m, not on the floor; "
                "check radius_m and the steering/caster column lengths"
            )


PLUGIN_INSTANCE = "wheel_law"


def add_wheel_law_plugin(mspec: mujoco.MjSpec, vspec: VehicleSpec, params: dict, *, load: str, v_eps_mps: float) -> None:
    """Declare the native ``agv_mj.wheel_law`` instance (the library must be loaded: :func:`agv_mj.mujoco.plugin.load`)."""
    from agv_mj.mujoco.plugin import PLUGIN_NAME

    def fmt(a):
        return " ".join(repr(float(x)) for x in a)

    mspec.activate_plugin(PLUGIN_NAME)
    p = mspec.add_plugin(name=PLUGIN_INSTANCE, plugin_name=PLUGIN_NAME, active=True)
    p.config = {
        "wheels": " ".join(f"{u.name}_wheel" for u in vspec.units),
        **{k: fmt(params[k]) for k in ("radius", "cornering", "k_cn", "k1", "k2", "c_slip", "fz")},
        "load": load,
        "v_eps": repr(float(v_eps_mps)),
    }
    mspec.comment = (
        "This vehicle uses the native agv-mj wheel law, plugin agv_mj.wheel_law (libagv_mj_wheel_law.so, "
        "built by 'pip install agv-mj' into agv_mj/_native/). Load it before this file: put it in the mujoco_plugin/ "
        "folder next to MuJoCo's simulate executable, or call agv_mj.mujoco.plugin.load() or mujoco.mj_loadPluginLibrary(path) in Python."
    )
