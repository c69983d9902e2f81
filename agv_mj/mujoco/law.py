"""The thesis's wheel law inside MuJoCo: the Python reference of the native plugin.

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

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle import stability, wheel_law
from agv_mj.vehicle.arrays import VehicleArrays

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


def law_parameters(vspec: VehicleSpec, timestep_s: float, tau_slip_s: float | None = None) -> dict:
    """Per-wheel constants of the law, arrays ``(n,)`` in spec order (from :class:`VehicleArrays`).

    One source for the Python reference and the native plugin's attributes.
    ``c_slip = (I_B + J N^2) / (R^2 tau_slip)``: the armature is the generator's.
    """
    a = VehicleArrays(vspec)
    tau = tau_slip_s or 2.0 * timestep_s
    return {"radius": a.R, "cornering": a.C_alpha, "k_cn": a.k_cn, "k1": a.k1, "k2": a.k2, "c_slip": a.k_spin / tau, "fz": a.F_static}


class WheelLaw:
    """The wheel force law for one compiled model (arrays over the n units, spec order).

    The Python reference of the native plugin (``agv_mj/plugin/wheel_law.c``):
    same constants (:func:`law_parameters`), same velocity evaluation
    (``mj_objectVelocity`` at the wheel centre), same order of operations.
    """

    def __init__(self, vspec: VehicleSpec, model: mujoco.MjModel, options: MujocoOptions = MujocoOptions(), model_options: ModelOptions = ModelOptions()):
        self.spec, self.model, self.opt, self.v_eps = vspec, model, options, model_options.v_eps_mps
        us = vspec.units
        self.n = len(us)
        name = lambda kind, s: mujoco.mj_name2id(model, kind, s)  # noqa: E731
        self.wheel_body = np.array([name(mujoco.mjtObj.mjOBJ_BODY, f"{u.name}_wheel") for u in us])
        self.geom = np.array([name(mujoco.mjtObj.mjOBJ_GEOM, f"{u.name}_collision") for u in us])
        self.unit_of_geom = {int(g): i for i, g in enumerate(self.geom)}
        self.spin_dof = np.array([model.jnt_dofadr[name(mujoco.mjtObj.mjOBJ_JOINT, f"{u.name}_spin")] for u in us])
        p = law_parameters(vspec, model.opt.timestep, options.tau_slip_s)
        self.R, self.C_alpha, self.k_cn, self.k1, self.k2, self.c_slip = p["radius"], p["cornering"], p["k_cn"], p["k1"], p["k2"], p["c_slip"]
        self.F_static = p["fz"]
        self.F_z = self.F_static.copy()  # cache: loads for the next passive evaluation
        if options.check_step:
            # The same damping as the analytic model near rest (semi-implicit Euler: < 2).
            rate = stability.stiffest_rate(VehicleArrays(vspec), model_options)
            problem = stability.check_step(model.opt.timestep, rate, stability.EULER_LIMIT, "timestep_s")
            if problem:
                raise EngineError(problem)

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
        eps = self.v_eps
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


