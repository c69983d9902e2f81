"""Generate the MuJoCo model of a vehicle spec with ``mujoco.MjSpec``.

Layout (ISO 8855 world, z up; the chassis frame starts at the ground below
the mass centre)::

    world
      floor (plane, condim 1)
      chassis  -- planar: slide x, slide y, hinge z  |  free: free joint
        [sprung]  -- roll hinge about x at the roll-axis height (4 DOF, m_s > 0)
        <unit>_fork -- at joint A (not for driving units); a steering or swivel
                       hinge where the unit's angle is a state (free caster,
                       servo steering), else fixed at its angle
          <unit>_wheel -- spin hinge about its local y at the wheel centre B,
                          referencing the vehicle's wheel-law plugin instance

Masses come from :func:`agv_mj.vehicle.mass.mass_layout`, the layout the
analytic engine uses too. Sites per unit: ``<unit>_A`` (joint A), ``<unit>_B``
(wheel centre), ``<unit>_C`` (contact point below B), all on the non-spinning
fork (or chassis).

Mapping of the thesis's parameters (docs/mujoco.md says where it differs):

* drive motor: a ``motor`` actuator on the spin hinge with ``gear = N K_T``
  (``ctrl`` = current in A); viscous ``D N^2`` as joint damping, rotor inertia
  ``J N^2`` as armature, static friction ``N T_f`` as frictionloss. Voltage
  drive: ``gear = N K_T / R_a`` (``ctrl`` = volts) plus back-EMF damping
  ``K_T k_e N^2 / R_a``; inductance neglected;
* steering ``servo``: a ``position`` actuator on the steering hinge with the
  gains and torque limit of :func:`agv_mj.vehicle.arrays.servo_gains`, the
  law the analytic engine uses; ``ideal``: no hinge, the fork is turned to the
  commanded angle by the runner (``IdealForks.set``) before each step;
* collision: a sphere of the wheel radius (one contact point at any camber)
  at condim 1, and the floor at condim 1, so every in-plane force comes from
  the wheel law. In ``planar`` mode the wheels do not collide: the loads are
  prescribed and the chassis has no vertical freedom.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.mujoco.sensors import add_home, add_sensors
from agv_mj.vehicle import stability
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.mass import wheel_offset_3d
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

FORCE_LAW_NOTE = (
    "This vehicle needs the agv-mj wheel force law (lateral, rolling and "
    "longitudinal-slip forces at each wheel; MuJoCo has no tyre model). Without "
    "it the wheels slide freely on the condim-1 floor. Run it with "
    "'agv-mj simulate FILE --engine mujoco' or from Python with "
    "agv_mj.mujoco.law.WheelLaw; the model itself loads in stock MuJoCo."
)

# MuJoCo needs a mass (and inertia) above 1e-15 on every moving body; where the
# layout has none (lumped: the mass is in the chassis) it gets this, a 1e-12 effect.
NEGLIGIBLE = 1e-12

_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` about the unit ``axis``."""
    h = 0.5 * angle
    return np.array([math.cos(h), *(math.sin(h) * np.asarray(axis, dtype=float))])


def resolved(vehicle: PreparedVehicle, options: MujocoOptions, schedule=None) -> MujocoOptions:
    """``options`` with the time step chosen where none was given: the longest of 0.5 ms, 0.25 ms, ... within the stability limit
    (with ``schedule``'s brakes: they damp the spins at rest)."""
    if options.timestep_s is not None:
        return options
    return replace(options, timestep_s=prepare(vehicle).stable_step(stability.EULER_LIMIT, schedule))


# Default classes (MuJoCo Menagerie's convention): visual geoms in group 2, collision geoms in group 3.
VISUAL, COLLISION = "agv_visual", "agv_collision"
MATERIALS = {
    "agv_chassis": [0.2, 0.4, 0.8, 0.6],
    "agv_sprung": [0.9, 0.5, 0.2, 0.6],
    "agv_wheel": [0.1, 0.1, 0.1, 1.0],
    "agv_column": [0.3, 0.3, 0.3, 1.0],
}


def build_spec(vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions(), *, law: str = "none") -> mujoco.MjSpec:
    """The MjSpec the engine runs: the vehicle (:func:`robot_spec`, with the wheel-law plugin for ``law = "plugin"``) on the floor of
    :func:`add_scene`.
    """
    vehicle = prepare(vehicle)
    options = resolved(vehicle, options)
    s = robot_spec(vehicle, options, law=law)
    add_scene(s, options)
    return s


def add_scene(s: mujoco.MjSpec, options: MujocoOptions) -> None:
    """The floor (condim 1: every in-plane force comes from the wheel law), its material and a light, after the vehicle."""
    tex = s.add_texture(
        name="agv_grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.85, 0.85, 0.85],
        rgb2=[0.7, 0.7, 0.7],
        width=512,
        height=512,
    )
    s.add_material(name="agv_floor", textures=["", tex.name], texrepeat=[2, 2], texuniform=True, reflectance=0.1)
    s.worldbody.add_light(name="agv_sun", pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    s.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        condim=1,
        contype=1,
        conaffinity=0,
        material="agv_floor",
        solref=[options.contact_timeconst_s, 1.0],
    )


def robot_spec(vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions(), *, law: str = "none") -> mujoco.MjSpec:
    """The vehicle alone (no floor), in MuJoCo Menagerie's style: default classes, materials, sensors, a ``home`` keyframe;
    with ``law = "plugin"`` the vehicle's wheel-law instance (:func:`add_wheel_law_plugin`)."""
    vehicle = prepare(vehicle)
    options = resolved(vehicle, options)
    vspec, arr = vehicle.spec, vehicle.arrays
    lay = arr.layout
    b = vspec.body
    s = mujoco.MjSpec()
    s.modelname = vspec.name.replace(" ", "_")
    s.comment = FORCE_LAW_NOTE
    s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    s.compiler.degree = False  # every angle here is in radians (MjSpec defaults to degrees)
    s.option.timestep = options.timestep_s
    s.option.integrator = _INTEGRATORS[options.integrator]
    free = options.base == "free"
    visual = s.add_default(VISUAL, s.default)
    visual.geom.group, visual.geom.contype, visual.geom.conaffinity = 2, 0, 0
    collision = s.add_default(COLLISION, s.default)
    collision.geom.group, collision.geom.condim, collision.geom.contype = 3, 1, 0
    collision.geom.rgba = [0, 0, 0, 0]
    for name, rgba in MATERIALS.items():
        s.add_material(name=name, rgba=rgba)

    chassis = s.worldbody.add_body(name="chassis", pos=[0, 0, 0])
    if free:
        chassis.add_freejoint(name="base")
    else:
        chassis.add_joint(name="base_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        chassis.add_joint(name="base_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
        chassis.add_joint(name="base_yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    chassis.add_site(name="origin", pos=[0, 0, 0])
    chassis.explicitinertial = True
    chassis.mass = lay.chassis_mass_kg
    chassis.ipos = list(lay.chassis_com_m)
    chassis.inertia = list(lay.chassis_inertia_kgm2)
    chassis.add_geom(
        name="chassis_box",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=_chassis_half_size(vspec),
        pos=list(lay.chassis_com_m),
        default=visual,
        material="agv_chassis",
    )
    if lay.sprung_mass_kg > 0:
        sp = chassis.add_body(name="sprung", pos=[0, 0, b.roll_axis_height_m])
        sp.add_joint(
            name="roll",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[1, 0, 0],
            stiffness=[b.roll_stiffness_Nm_per_rad, 0, 0],
            damping=[b.roll_damping_Nms_per_rad, 0, 0],
        )
        sp.explicitinertial = True
        sp.mass = lay.sprung_mass_kg
        sp.ipos = [0, 0, b.sprung_cg_above_roll_axis_m]
        ix, iy, iz = lay.sprung_inertia_kgm2(b.roll_inertia_kgm2, b.sprung_cg_above_roll_axis_m)
        # MuJoCo's full inertia holds the tensor entry -sum(x z dm) = -I_xz.
        sp.fullinertia = [max(ix, 1e-9), iy + 1e-9, iz + 1e-9, 0.0, -b.roll_yaw_product_kgm2, 0.0]
        sp.add_geom(
            name="sprung_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.15, 0.1, 0.05],
            pos=[0, 0, b.sprung_cg_above_roll_axis_m],
            default=visual,
            material="agv_sprung",
        )

    for i, u in enumerate(vspec.units):
        _add_unit(s, chassis, u, i, arr, free, options.contact_timeconst_s, visual, collision)
    add_sensors(s, vspec, roll=lay.sprung_mass_kg > 0)
    add_home(s, vspec)
    if law == "plugin":
        add_wheel_law_plugin(s, vehicle, options)
    elif law != "none":
        raise ValueError(f"law = {law!r}: valid choices: plugin, none")
    return s


def _chassis_half_size(vspec) -> list[float]:
    xs = [u.position_m[0] for u in vspec.units]
    ys = [u.position_m[1] for u in vspec.units]
    return [max(0.05, (max(xs) - min(xs)) / 2), max(0.05, (max(ys) - min(ys)) / 2), 0.03]


def _add_unit(s: mujoco.MjSpec, chassis, u, i: int, arr: VehicleArrays, free: bool, timeconst: float, visual, collision) -> None:
    ub = arr.layout.units[i]
    R = u.radius_m
    if u.kind == "driving":
        parent, centre = chassis, np.array(ub.wheel_centre_m)
        parent.add_site(name=f"{u.name}_A", pos=centre.tolist())
    else:
        off, axis = wheel_offset_3d(u)
        parent = chassis.add_body(name=f"{u.name}_fork", pos=list(ub.joint_a_m))
        parent.explicitinertial = True
        parent.mass = ub.fork_mass_kg if ub.fork_mass_kg > 0 else NEGLIGIBLE
        parent.ipos = [0, 0, 0]
        fi = ub.fork_inertia_kgm2 if ub.fork_inertia_kgm2 > 0 else NEGLIGIBLE
        parent.inertia = [fi, fi, fi]
        if arr.has_state[i]:
            j = parent.add_joint(name=f"{u.name}_steer", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis.tolist())
            if u.steered:
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                j.range = list(u.steer_limits_rad)
        elif u.kind == "caster":
            parent.quat = axis_angle_quat(axis, u.caster.initial_angle_rad).tolist()  # held at its angle
        parent.add_site(name=f"{u.name}_A", pos=[0, 0, 0])
        centre = off
        if np.linalg.norm(off) > 1e-6:
            parent.add_geom(
                name=f"{u.name}_column",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0, 0, 0, *off.tolist()],
                size=[0.008, 0, 0],
                default=visual,
                material="agv_column",
            )
    wheel = parent.add_body(name=f"{u.name}_wheel", pos=list(map(float, centre)))
    wheel.explicitinertial = True
    wheel.mass = ub.wheel_mass_kg if ub.wheel_mass_kg > 0 else NEGLIGIBLE
    wheel.ipos = [0, 0, 0]  # centre of mass on the spin axis (else gravity spins the wheel)
    wheel.inertia = list(ub.wheel_inertia_kgm2)
    spin = wheel.add_joint(name=f"{u.name}_spin", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    if u.motor is not None:
        mot = u.motor
        N = mot.gear_ratio
        spin.armature = mot.rotor_inertia_kgm2 * N * N
        spin.damping = [mot.viscous_damping_Nms_per_rad * N * N, 0, 0]
        spin.frictionloss = mot.static_friction_Nm * N
    wheel.add_geom(
        name=f"{u.name}_collision",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[R, 0, 0],
        default=collision,
        conaffinity=1 if free else 0,
        solref=[timeconst, 1.0],
    )
    wheel.add_geom(
        name=f"{u.name}_visual",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[R, 0.02, 0],
        quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0],
        default=visual,
        material="agv_wheel",
    )
    c = np.asarray(centre, dtype=float)
    parent.add_site(name=f"{u.name}_B", pos=c.tolist())
    parent.add_site(name=f"{u.name}_C", pos=(c - np.array([0, 0, R])).tolist())

    if u.motor is not None:
        act = s.add_actuator(name=f"{u.name}_drive", target=f"{u.name}_spin", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = [u.motor.gear_ratio * u.motor.torque_constant_Nm_per_A, 0, 0, 0, 0, 0]
    # Its brake: a zero-gear actuator on the spin joint (it applies nothing itself) whose control, the torque in N m, the wheel law
    # applies as -|T_b| sat(omega).
    act = s.add_actuator(name=f"{u.name}_brake", target=f"{u.name}_spin", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_motor()
    act.gear = [0.0, 0, 0, 0, 0, 0]
    if u.steered and arr.has_state[i]:
        act = s.add_actuator(name=f"{u.name}_steer", target=f"{u.name}_steer", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=float(arr.kp[i]), kv=float(arr.kv[i]))
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(u.steer_limits_rad)
        if math.isfinite(arr.tau_max[i]):
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-float(arr.tau_max[i]), float(arr.tau_max[i])]


def voltage_drive(mspec: mujoco.MjSpec, vspec: VehicleSpec, names) -> None:
    """Switch the drive actuators of ``names`` to voltage input with back-EMF damping."""
    for name in names:
        u = vspec.unit(name)
        mot = u.motor
        N = mot.gear_ratio
        act = mspec.actuator(f"{name}_drive")
        act.gear = [N * mot.torque_constant_Nm_per_A / mot.resistance_ohm, 0, 0, 0, 0, 0]
        j = mspec.joint(f"{name}_spin")
        j.damping = [
            (mot.viscous_damping_Nms_per_rad + mot.torque_constant_Nm_per_A * mot.back_emf_Vs_per_rad / mot.resistance_ohm) * N * N,
            0,
            0,
        ]


def compile_model(vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions()) -> mujoco.MjModel:
    """Compile (without the wheel law) and check that every wheel touches the floor at the initial pose."""
    vehicle = prepare(vehicle)
    m = build_spec(vehicle, options).compile()
    check_wheels_touch(m, vehicle.spec)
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


LAW_INSTANCE = "wheel_law"  # the vehicle's one agv_mj.wheel_law instance


def tau_slip(options: MujocoOptions) -> float:
    """The slip time constant of the longitudinal law: given, else 2 time steps (explicit-stable)."""
    return options.tau_slip_s or 2.0 * options.timestep_s


def add_wheel_law_plugin(mspec: mujoco.MjSpec, vehicle: PreparedVehicle, options: MujocoOptions) -> None:
    """One native ``agv_mj.wheel_law`` instance for the vehicle, referenced by every wheel body (the library is loaded here).

    Per-wheel constants (:attr:`PreparedVehicle.law_constants`) are lists in
    the order the wheel bodies appear in the model, which is the spec's unit
    order (``Simulator`` checks it).
    """
    from agv_mj.mujoco import plugin

    plugin.load()
    vehicle = prepare(vehicle)
    options = resolved(vehicle, options)
    vspec, params, model = vehicle.spec, vehicle.law_constants, vehicle.model
    mspec.activate_plugin(plugin.PLUGIN_NAME)
    p = mspec.add_plugin(name=LAW_INSTANCE, plugin_name=plugin.PLUGIN_NAME, active=True)
    p.config = {
        **{
            k: " ".join(repr(float(x)) for x in params[k]) for k in ("cornering", "k_cn", "mu", "mf_c", "mf_e", "c_kappa", "k1", "k2", "fz")
        },
        "tau_slip": repr(float(tau_slip(options))),
        "omega_eps": repr(float(model.omega_eps_radps)),
        "patches": " ".join(repr(float(x)) for x in vehicle.arrays.patches.reshape(-1)),
        "abs_slip": " ".join(repr(float(x)) for x in vehicle.arrays.abs_slip),
        "mf_x": " ".join(repr(float(x)) for x in params["mf_x"].reshape(-1)),
        "load": options.load,
        "v_eps": repr(float(model.v_eps_mps)),
        "regularisation": model.regularisation,
    }
    for u in vspec.units:
        body = mspec.body(f"{u.name}_wheel")
        body.plugin.name = LAW_INSTANCE
        body.plugin.active = True
    mspec.comment = (
        "This vehicle uses the native agv-mj wheel law, plugin agv_mj.wheel_law (libagv_mj_wheel_law.so, "
        "built by 'pip install agv-mj' into agv_mj/_native/). Load it before this file: put it in the mujoco_plugin/ "
        "folder next to MuJoCo's simulate executable, or call agv_mj.mujoco.plugin.load() or mujoco.mj_loadPluginLibrary(path) in Python."
    )
