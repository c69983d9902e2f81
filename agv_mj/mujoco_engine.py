"""The thesis's wheel law inside MuJoCo (Python passive callback) and runs.

Each step, per wheel, from MuJoCo's state: the wheel centre B, the contact
point C straight below it (the lowest point of the collision sphere), the
heading ``h`` (spin axis x up, on the ground) and lateral ``n = z x h``. With
``v_B`` the velocity of B and ``v_C`` that of the wheel's material point at C:

* lateral force ``-C_alpha alpha`` with the analytic engine's regularised
  ``alpha(h.v_B, n.v_B)`` (casters: Coulomb ``-k_cn F_z sat(n.v_B)``);
* rolling resistance ``F_roll = -f_r F_z sat(h.v_B)``, applied as the moment
  ``R F_roll`` about the spin axis (the physical cause: the normal force sits
  ahead of the axle). A force at the contact would do no work on a rolling
  wheel; the moment makes the ground force ``F_slip`` carry it to the vehicle
  as the analytic engine's ``-f_r F_z``;
* longitudinal pure rolling by a stiff slip law ``-c (h.v_C)``: MuJoCo has
  no nonholonomic constraint, so the wheel's spin is tied to the ground by a
  damper on the slip velocity. ``c = k_spin / tau_slip`` with
  ``k_spin = (I_B + armature) / R^2`` and ``tau_slip`` (default 2 time steps,
  explicit-stable) the time in which a slip velocity decays; ``tau_slip -> 0``
  is pure rolling. The reflected inertia then appears by itself through the
  spinning wheel and the motor armature.

The force ``F_slip h + F_lat n`` is applied at C on the wheel body, the
rolling moment about its axle (``mj_applyFT`` into ``qfrc_passive``).

Normal load ``F_z``: ``prescribed`` (the spec's load model, as the analytic
engine) or ``contact`` (MuJoCo's normal contact force on the wheel, read after
the previous step's solver with ``mj_contactForce`` and cached: in the passive
stage ``efc_force`` is stale or uninitialised).

``mujoco.set_mjcb_passive`` is one global: :func:`installed` sets it in a
context manager that always restores the previous callback, and a registry
keyed by model lets several models run (each with at most one law; a model
not registered gets no wheel forces, never twice).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import mujoco
import numpy as np

from agv_mj import loads, wheel_law
from agv_mj.errors import EngineError
from agv_mj.inputs import Schedule
from agv_mj.mujoco_model import PLUGIN_INSTANCE, BuildOptions, add_wheel_law_plugin, build_spec, check_wheels_touch, voltage_drive
from agv_mj.spec import VehicleSpec

_REGISTRY: dict[int, "WheelLaw"] = {}
_PREVIOUS: list = []


def _passive(m, d):
    law = _REGISTRY.get(id(m))
    if law is not None:
        law.apply(m, d)


@contextlib.contextmanager
def installed(law: "WheelLaw"):
    """Install ``law`` for its model for the duration of the ``with`` block."""
    key = id(law.model)
    if key in _REGISTRY:
        raise EngineError("a wheel law is already installed for this model; one law per model (forces would be counted twice)")
    if not _REGISTRY:
        prev = mujoco.get_mjcb_passive()
        if prev is not None and prev is not _passive:
            raise EngineError("another mjcb_passive callback is installed in this process; agv-mj will not replace it")
        _PREVIOUS.append(prev)
        mujoco.set_mjcb_passive(_passive)
    _REGISTRY[key] = law
    try:
        yield law
    finally:
        del _REGISTRY[key]
        if not _REGISTRY:
            mujoco.set_mjcb_passive(_PREVIOUS.pop())


@dataclass(frozen=True)
class LawOptions:
    """``load``: ``prescribed`` or ``contact``; ``tau_slip_s``: slip time constant
    (None: 2 time steps); ``v_eps_mps``: the low-speed regularisation;
    ``check_step``: refuse a time step beyond the stability limit of the
    low-speed tyre damping (off only for motions without lateral dynamics)."""

    load: str = "prescribed"
    tau_slip_s: float | None = None
    v_eps_mps: float = wheel_law.V_EPS_MPS
    check_step: bool = True

    def validate(self, base: str) -> None:
        if self.load not in ("prescribed", "contact"):
            raise EngineError(f"load = {self.load!r} is not a valid choice; valid choices: prescribed, contact")
        if self.load == "contact" and base != "free":
            raise EngineError("load = 'contact' needs base = 'free': the planar base has no vertical freedom, so contacts carry no weight")
        if self.tau_slip_s is not None and not self.tau_slip_s > 0:
            raise EngineError(f"tau_slip_s = {self.tau_slip_s!r} must be > 0")


def law_parameters(vspec: VehicleSpec, timestep_s: float, options: "LawOptions") -> dict:
    """Per-wheel constants of the law, arrays ``(n,)`` in spec order.

    One source for the Python reference and the native plugin's attributes.
    ``c_slip = (I_B + J N^2) / (R^2 tau_slip)``: the armature is the generator's.
    """
    us = vspec.units
    R = np.array([u.radius_m for u in us])
    armature = np.array([u.motor.rotor_inertia_kgm2 * u.motor.gear_ratio**2 if u.motor else 0.0 for u in us])
    k_spin = (np.array([u.spin_inertia_kgm2 for u in us]) + armature) / R**2
    tau = options.tau_slip_s or 2.0 * timestep_s
    return {
        "radius": R,
        "cornering": np.array([u.cornering_stiffness_N_per_rad if u.kind != "caster" else (u.side_friction.cornering_stiffness_N_per_rad or 0.0) for u in us], dtype=float),
        "k_cn": np.array([(u.side_friction.k_cn or 0.0) if u.kind == "caster" else 0.0 for u in us], dtype=float),
        "k1": np.array([u.rolling_resistance.k1 for u in us]),
        "k2": np.array([u.rolling_resistance.k2_s_per_m for u in us]),
        "c_slip": k_spin / tau,
        "fz": loads.static_loads(vspec),
    }


class WheelLaw:
    """The wheel force law for one compiled model (arrays over the n units, spec order).

    The Python reference of the native plugin (``agv_mj/plugin/wheel_law.c``):
    same constants (:func:`law_parameters`), same velocity evaluation
    (``mj_objectVelocity`` at the wheel centre), same order of operations.
    """

    def __init__(self, vspec: VehicleSpec, model: mujoco.MjModel, options: LawOptions = LawOptions()):
        self.spec, self.model, self.opt = vspec, model, options
        us = vspec.units
        self.n = len(us)
        name = lambda kind, s: mujoco.mj_name2id(model, kind, s)  # noqa: E731
        self.wheel_body = np.array([name(mujoco.mjtObj.mjOBJ_BODY, f"{u.name}_wheel") for u in us])
        self.geom = np.array([name(mujoco.mjtObj.mjOBJ_GEOM, f"{u.name}_collision") for u in us])
        self.unit_of_geom = {int(g): i for i, g in enumerate(self.geom)}
        self.spin_dof = np.array([model.jnt_dofadr[name(mujoco.mjtObj.mjOBJ_JOINT, f"{u.name}_spin")] for u in us])
        self.is_caster = np.array([u.kind == "caster" for u in us])
        p = law_parameters(vspec, model.opt.timestep, options)
        self.params = p
        self.R, self.C_alpha, self.k_cn, self.k1, self.k2, self.c_slip = p["radius"], p["cornering"], p["k_cn"], p["k1"], p["k2"], p["c_slip"]
        self.F_static = p["fz"]
        self.F_z = self.F_static.copy()  # cache: loads for the next passive evaluation
        if options.check_step:
            # The same damping as the analytic model near rest (semi-implicit Euler: < 2).
            from agv_mj.analytic import Model, Options

            rate = Model(vspec, options=Options(v_eps_mps=options.v_eps_mps)).stiffest_rate()
            try:
                wheel_law.check_step(model.opt.timestep, rate, 1.5, "timestep_s")
            except ValueError as e:
                raise EngineError(str(e)) from None
        self.last = None

    def kinematics(self, d: mujoco.MjData) -> dict:
        """Contact-point quantities of every wheel, arrays ``(n,)`` / ``(n, 3)``."""
        m = self.model
        b = self.wheel_body
        xpos = d.xpos[b]
        axis = d.xmat[b].reshape(-1, 3, 3)[:, :, 1]  # spin axis, world
        h = np.stack([axis[:, 1], -axis[:, 0], np.zeros(self.n)], axis=1)
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        nvec = np.stack([-h[:, 1], h[:, 0], np.zeros(self.n)], axis=1)
        c = xpos - self.R[:, None] * np.array([0.0, 0.0, 1.0])
        vel = np.zeros((self.n, 6))
        for i in range(self.n):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, int(b[i]), vel[i], 0)
        w, vB = vel[:, :3], vel[:, 3:]
        vC = vB + np.cross(w, c - xpos)
        return dict(
            axis=axis,
            h=h,
            n=nvec,
            c=c,
            v_long=np.einsum("ij,ij->i", h, vB),
            v_lat=np.einsum("ij,ij->i", nvec, vB),
            v_slip=np.einsum("ij,ij->i", h, vC),
            speed=np.hypot(vB[:, 0], vB[:, 1]),
        )

    def forces(self, d: mujoco.MjData) -> dict:
        k = self.kinematics(d)
        eps = self.opt.v_eps_mps
        F_z = self.F_z
        alpha = wheel_law.slip_angle(k["v_long"], k["v_lat"], eps)
        F_lat = wheel_law.lateral_force(alpha, self.C_alpha) + wheel_law.coulomb_side_force(k["v_lat"], F_z, self.k_cn, eps)
        F_roll = wheel_law.rolling_force(k["v_long"], k["speed"], F_z, self.k1, self.k2, eps)
        F_slip = -self.c_slip * k["v_slip"]
        k.update(alpha=alpha, F_lat=F_lat, F_long=F_slip, F_roll=F_roll, F_z=F_z.copy())
        return k

    def apply(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """The passive callback body: add the wheel forces to ``qfrc_passive``."""
        f = self.forces(d)
        F = f["F_long"][:, None] * f["h"] + f["F_lat"][:, None] * f["n"]
        T = (f["F_roll"] * self.R)[:, None] * f["axis"]
        for i in range(self.n):
            mujoco.mj_applyFT(m, d, F[i], T[i], f["c"][i], int(self.wheel_body[i]), d.qfrc_passive)

    def update_loads(self, d: mujoco.MjData) -> None:
        """After a step: cache the normal loads the next step will use."""
        if self.opt.load == "prescribed":
            return
        Fz = np.zeros(self.n)
        f6 = np.zeros(6)
        for ci in range(d.ncon):
            con = d.contact[ci]
            i = self.unit_of_geom.get(int(con.geom1), self.unit_of_geom.get(int(con.geom2)))
            if i is None:
                continue
            mujoco.mj_contactForce(self.model, d, ci, f6)
            Fz[i] += f6[0]
        self.F_z = Fz


FORCE_LAWS = ("plugin", "python")


class Simulator:
    """A spec compiled for MuJoCo, with its wheel law and input mapping.

    ``force_law``: ``plugin`` (the native ``agv_mj.wheel_law``, per model, no
    global callback) or ``python`` (the reference :class:`WheelLaw` as
    ``mjcb_passive``). Both compute the same law; the twin tests hold them equal.
    """

    def __init__(self, vspec: VehicleSpec, *, build: BuildOptions = BuildOptions(), law: LawOptions = LawOptions(), voltage_units=(), force_law: str = "plugin"):
        if force_law not in FORCE_LAWS:
            raise EngineError(f"force_law = {force_law!r} is not a valid choice; valid choices: {', '.join(FORCE_LAWS)}")
        law.validate(build.base)
        mspec = build_spec(vspec, build)
        if voltage_units:
            voltage_drive(mspec, vspec, voltage_units)
        self.force_law = force_law
        if force_law == "plugin":
            from agv_mj import plugin

            plugin.load()
            add_wheel_law_plugin(mspec, vspec, law_parameters(vspec, build.timestep_s, law), load=law.load, v_eps_mps=law.v_eps_mps)
        self.model = mspec.compile()
        check_wheels_touch(self.model, vspec)
        self.spec, self.build = vspec, build
        self.law = WheelLaw(vspec, self.model, law)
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
        """Step from rest for ``duration_s``; returns an :class:`agv_mj.trace.Trace`."""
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


def trace_from_samples(vspec: VehicleSpec, t: np.ndarray, rows: list[dict]):
    """A :class:`agv_mj.trace.Trace` from :meth:`Simulator.sample` rows taken at times ``t``."""
    from agv_mj.trace import BODY_COLUMNS, UNIT_COLUMNS, Trace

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
    build: BuildOptions = BuildOptions(),
    law: LawOptions = LawOptions(),
    output_dt_s: float = 0.01,
    progress=None,
    force_law: str = "plugin",
):
    """Run ``vspec`` in MuJoCo from rest; the same trace schema as :func:`agv_mj.analytic.simulate`."""
    schedule = schedule or vspec.inputs or Schedule()
    duration_s = duration_s if duration_s is not None else schedule.duration_s
    if not duration_s > 0:
        raise EngineError(f"duration_s = {duration_s!r} must be > 0")
    names = {u.name for u in vspec.units}
    for group in ("current_A", "voltage_V", "steer_rad"):
        for n in getattr(schedule, group):
            if n not in names:
                raise EngineError(f"inputs.{group}.{n}: no unit of that name; units: {', '.join(sorted(names))}")
    sim = Simulator(vspec, build=build, law=law, voltage_units=tuple(schedule.voltage_V), force_law=force_law)
    return sim.run(schedule, duration_s, output_dt_s=output_dt_s, progress=progress)
